// A tiny end-to-end fit on procedurally made voxel shapes rendered in the
// test: the loss falls, validation pose error is far below chance (126.5 deg
// for random rotations), a resumed run gives the same bits as an
// uninterrupted one, and the wall-clock budget stops after a checkpoint.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <random>

#include "fit.h"
#include "fit_fixture.h"

// libtorch pulls in glog, whose CHECK would shadow Catch's.
#undef CHECK
#include <catch2/catch.hpp>

using namespace hbeo;
using namespace hbeo::learn;

namespace {

using namespace fit_fixture;

NetConfig net_config(const Subspace& sub, const FitOptions& o, int input, int classes) {
  NetConfig cfg;
  cfg.channels = o.channels;
  cfg.fc = o.fc;
  cfg.input = input;
  cfg.shape_dim = sub.dim;
  cfg.num_classes = classes;
  cfg.head = o.head;
  return cfg;
}

// Parameters first (net->parameters() order), then buffers.
std::vector<torch::Tensor> checkpoint_tensors(const std::string& dir, const Subspace& sub, const FitOptions& o,
                                              int input, int classes) {
  HbeoNet net(net_config(sub, o, input, classes));
  torch::serialize::InputArchive a;
  a.load_from(dir + "/checkpoint.pt");
  net->load(a);
  std::vector<torch::Tensor> out;
  for (const auto& p : net->parameters()) out.push_back(p.detach().clone());
  for (const auto& b : net->buffers()) out.push_back(b.detach().clone());
  return out;
}

// Whether two run directories hold the same weights and buffers, bit for bit.
bool same_weights(const std::string& a, const std::string& b, const Subspace& sub, const FitOptions& o) {
  const auto ta = checkpoint_tensors(a, sub, o, kCrop, 2), tb = checkpoint_tensors(b, sub, o, kCrop, 2);
  if (ta.size() != tb.size()) return false;
  for (size_t i = 0; i < ta.size(); ++i)
    if (!torch::equal(ta[i], tb[i])) return false;
  return true;
}

// Trains o into `split`, stopped by the budget after its first epoch, then
// resumed to the end: the bits must be those of the uninterrupted run in `full`.
void require_resume_matches(const data::Dataset& ds, const Subspace& sub, const FitOptions& o,
                            const std::string& full, const std::string& split) {
  std::string err;
  FitResult r;
  FitOptions o1 = o;
  o1.minutes = 1e-6;
  REQUIRE(fit(ds, sub, o1, split, &r, &err));
  REQUIRE(r.epochs_done == 1);
  FitOptions o2 = o;
  o2.resume = true;
  REQUIRE(fit(ds, sub, o2, split, &r, &err));
  REQUIRE(r.epochs_done == o.epochs);
  REQUIRE(same_weights(full, split, sub, o));
}

}  // namespace

TEST_CASE("tiny end-to-end fit: loss falls, pose error far below chance", "[fit]") {
  const data::Dataset ds = make_dataset(12, 3, 160, 40);
  const Subspace sub = make_subspace(ds);
  for (Head head : {Head::kMdn, Head::kRegression}) {
    FitOptions o = small_options();
    o.head = head;
    o.epochs = head == Head::kMdn ? 14 : 6;
    const std::string dir = tmpdir(head_name(head));
    FitResult r;
    std::string err;
    REQUIRE(fit(ds, sub, o, dir, &r, &err));
    REQUIRE(r.epochs_done == o.epochs);
    const auto& first = r.history.front();
    const auto& last = r.history.back();
    INFO(head_name(head) << ": loss " << first.loss << " -> " << last.loss << ", val pose mean "
                         << last.val_mean_deg << " median " << last.val_median_deg << ", acc "
                         << last.val_acc << ", IoU " << last.val_iou << ", " << r.img_per_s << " img/s");
    CHECK(last.loss < first.loss);
    CHECK(last.val_acc > 0.9);
    if (head == Head::kMdn) {
      CHECK(last.val_mean_deg < 0.6 * 126.5);  // chance: 126.5
      CHECK(last.val_median_deg < 45.0);
    } else {
      CHECK(last.val_mean_deg < 0.8 * 126.5);  // regression is the weaker baseline
    }
    // The run directory exports to a file the loader accepts.
    REQUIRE(export_run(dir, sub, dir + "/model.hbw", &err));
    HbwFile f;
    REQUIRE(hbeo::codegen::read_weights(dir + "/model.hbw", &f, &err));
    REQUIRE(f.get("train.seed"));
    CHECK(*f.get("train.seed") == "5");
    REQUIRE(f.get("shape_threshold"));
    CHECK(*f.get("shape_threshold") == "0.5");
    // The verifier's occupancy threshold is an export choice, written as given.
    REQUIRE(export_run(dir, sub, dir + "/t.hbw", &err, 0.3f));
    HbwFile t;
    REQUIRE(hbeo::codegen::read_weights(dir + "/t.hbw", &t, &err));
    REQUIRE(t.get("shape_threshold"));
    CHECK(*t.get("shape_threshold") == "0.3");
    std::filesystem::remove_all(dir);
  }
}

TEST_CASE("resume gives the same bits as an uninterrupted run", "[fit]") {
  const data::Dataset ds = make_dataset(4, 1, 40, 10);
  const Subspace sub = make_subspace(ds);
  FitOptions o = small_options();
  o.views_per_epoch = 96;
  o.epochs = 3;
  std::string err;
  const std::string a = tmpdir("a"), b = tmpdir("b");
  FitResult ra, rb;
  REQUIRE(fit(ds, sub, o, a, &ra, &err));
  FitOptions o1 = o;
  o1.epochs = 1;
  REQUIRE(fit(ds, sub, o1, b, &rb, &err));
  FitOptions o2 = o;
  o2.resume = true;
  REQUIRE(fit(ds, sub, o2, b, &rb, &err));
  REQUIRE(rb.epochs_done == 3);
  const auto ta = checkpoint_tensors(a, sub, o, kCrop, 2), tb = checkpoint_tensors(b, sub, o, kCrop, 2);
  REQUIRE(ta.size() == tb.size());
  for (size_t i = 0; i < ta.size(); ++i) REQUIRE(torch::equal(ta[i], tb[i]));
  CHECK(ra.history.back().loss == rb.history.back().loss);
  CHECK(ra.history.back().val_mean_deg == rb.history.back().val_mean_deg);
  // A mismatched resume is refused.
  FitOptions o3 = o2;
  o3.seed = 6;
  CHECK_FALSE(fit(ds, sub, o3, b, &rb, &err));
  std::filesystem::remove_all(a);
  std::filesystem::remove_all(b);
}

TEST_CASE("wall-clock budget stops after a checkpoint", "[fit]") {
  const data::Dataset ds = make_dataset(3, 1, 30, 10);
  const Subspace sub = make_subspace(ds);
  FitOptions o = small_options();
  o.epochs = 50;
  o.minutes = 1e-6;
  const std::string d = tmpdir("budget");
  FitResult r;
  std::string err;
  REQUIRE(fit(ds, sub, o, d, &r, &err));
  CHECK(r.stopped_by_budget);
  CHECK(r.epochs_done == 1);
  CHECK(std::filesystem::exists(d + "/checkpoint.pt"));
  CHECK(std::filesystem::exists(d + "/state.txt"));
  std::filesystem::remove_all(d);
}

TEST_CASE("warm start: --init-from begins at the other run's weights", "[fit]") {
  const data::Dataset ds = make_dataset(4, 1, 40, 10);
  const Subspace sub = make_subspace(ds);
  FitOptions o = small_options();
  o.views_per_epoch = 96;
  o.epochs = 2;
  std::string err;
  const std::string base = tmpdir("base"), warm = tmpdir("warm"), cold = tmpdir("cold");
  FitResult rb, rw, rc;
  REQUIRE(fit(ds, sub, o, base, &rb, &err));
  // lambda = 0 everywhere: the optimiser sees zero gradients, so the weights stay
  // exactly where they started (Adam's step is 0 for a zero gradient).
  FitOptions z = o;
  z.epochs = 1;
  z.lambda_p = z.lambda_s = z.lambda_c = 0;
  z.init_from = base;
  REQUIRE(fit(ds, sub, z, warm, &rw, &err));
  const auto tb = checkpoint_tensors(base, sub, o, kCrop, 2), tw = checkpoint_tensors(warm, sub, o, kCrop, 2);
  REQUIRE(tb.size() == tw.size());
  const size_t params = HbeoNet(net_config(sub, o, kCrop, 2))->parameters().size();
  for (size_t i = 0; i < params; ++i) REQUIRE(torch::equal(tb[i], tw[i]));
  // Without the warm start the same zero-loss run keeps its fresh random weights.
  FitOptions zc = z;
  zc.init_from.clear();
  zc.seed = 77;
  REQUIRE(fit(ds, sub, zc, cold, &rc, &err));
  const auto tc = checkpoint_tensors(cold, sub, o, kCrop, 2);
  bool differs = false;
  for (size_t i = 0; i < params; ++i) differs = differs || !torch::equal(tb[i], tc[i]);
  CHECK(differs);
  // The warm run's validation starts where the base run ended (same weights;
  // BatchNorm statistics move with the forward passes, so compare loosely).
  CHECK(std::abs(rw.history.back().val_mean_deg - rb.history.back().val_mean_deg) < 20.0);
  // A run of another network cannot warm-start from it.
  FitOptions bad = o;
  bad.init_from = base;
  bad.fc = 32;
  CHECK_FALSE(fit(ds, sub, bad, tmpdir("bad"), &rc, &err));
  CHECK(err.find("--init-from") != std::string::npos);
  std::filesystem::remove_all(base);
  std::filesystem::remove_all(warm);
  std::filesystem::remove_all(cold);
  std::filesystem::remove_all(tmpdir("bad"));
}

// fit --classes: a run on some of the classes warm-starts from a run of all
// of them; its class logits are the other run's rows for its classes, every
// other weight the other run's own.
TEST_CASE("warm start onto a selection of the classes keeps their rows", "[fit][classes]") {
  const data::Dataset ds = make_dataset(4, 1, 40, 10);
  const Subspace sub = make_subspace(ds);
  FitOptions o = small_options();
  o.views_per_epoch = 96;
  o.epochs = 1;
  std::string err;
  const std::string base = tmpdir("cls_base"), warm = tmpdir("cls_warm");
  FitResult rb, rw;
  REQUIRE(fit(ds, sub, o, base, &rb, &err));
  data::Dataset chairs = ds;
  REQUIRE(data::select_classes(&chairs, {"chair"}, &err));
  REQUIRE(chairs.classes == std::vector<std::string>{"chair"});
  FitOptions z = o;
  z.lambda_p = z.lambda_s = z.lambda_c = 0;
  z.init_from = base;
  REQUIRE(fit(chairs, sub, z, warm, &rw, &err));
  const auto tb = checkpoint_tensors(base, sub, o, kCrop, 2), tw = checkpoint_tensors(warm, sub, o, kCrop, 1);
  HbeoNet probe(net_config(sub, o, kCrop, 1));
  const auto named = probe->named_parameters();
  REQUIRE(named.size() <= tw.size());
  std::vector<int64_t> rows;
  for (int64_t i = 0; i < sub.dim; ++i) rows.push_back(i);
  rows.push_back(sub.dim + 1);  // chair, the second class of the base run
  for (int64_t i = 0; i < 35; ++i) rows.push_back(sub.dim + 2 + i);
  const torch::Tensor idx = torch::tensor(rows, torch::kLong);
  for (size_t i = 0; i < named.size(); ++i) {
    const bool head = named[i].key().rfind("fc2.", 0) == 0;
    INFO(named[i].key());
    REQUIRE(torch::equal(tw[i], head ? tb[i].index_select(0, idx) : tb[i]));
  }
  // A run of fewer classes cannot start a run of more.
  FitOptions back = o;
  back.init_from = warm;
  CHECK_FALSE(fit(ds, sub, back, tmpdir("cls_bad"), &rw, &err));
  CHECK(err.find("class 'car'") != std::string::npos);
  std::filesystem::remove_all(base);
  std::filesystem::remove_all(warm);
  std::filesystem::remove_all(tmpdir("cls_bad"));
}

TEST_CASE("validate_run: a run's checkpoint per class and kind on the val views", "[fit][validate]") {
  const data::Dataset ds = make_dataset(4, 2, 40, 10);
  const Subspace sub = make_subspace(ds);
  FitOptions o = small_options();
  o.views_per_epoch = 96;
  o.epochs = 1;
  std::string err;
  const std::string dir = tmpdir("validate");
  FitResult r;
  REQUIRE(fit(ds, sub, o, dir, &r, &err));
  std::vector<ValidationRow> rows;
  REQUIRE(validate_run(dir, ds, sub, 1000, &rows, &err));
  // The fixture's objects are all real: car, chair and all, each real and all.
  REQUIRE(rows.size() == 6);
  size_t per_class = 0;
  for (const auto& row : rows) {
    CHECK(row.kind != "procedural");
    CHECK((row.s.val_acc >= 0 && row.s.val_acc <= 1));
    CHECK((row.s.val_iou >= 0 && row.s.val_iou <= 1));
    if (row.cls != "all" && row.kind == "all") per_class += row.views;
  }
  CHECK(rows.back().cls == "all");
  CHECK(rows.back().views == 2 * 2 * 10);
  CHECK(per_class == rows.back().views);
  // The fit's own last validation is the same network on the same views.
  CHECK(rows.back().s.val_iou == Approx(r.history.back().val_iou).margin(1e-9));
  CHECK(rows.back().s.val_mean_deg == Approx(r.history.back().val_mean_deg).margin(1e-6));
  // At most max_views per row.
  rows.clear();
  REQUIRE(validate_run(dir, ds, sub, 7, &rows, &err));
  for (const auto& row : rows) CHECK(row.views <= 7);
  // Another dataset's classes are refused.
  data::Dataset chairs = ds;
  REQUIRE(data::select_classes(&chairs, {"chair"}, &err));
  CHECK_FALSE(validate_run(dir, chairs, sub, 1000, &rows, &err));
  CHECK(err.find("classes") != std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("loss weights, voxel shape loss and lr schedule: trained, resumable, checked", "[fit]") {
  const data::Dataset ds = make_dataset(4, 1, 40, 10);
  const Subspace sub = make_subspace(ds);
  FitOptions o = small_options();
  o.views_per_epoch = 96;
  o.epochs = 3;
  o.shape_loss = "voxel";
  o.lambda_s = 3;
  o.lr_final = 1e-4;
  std::string err;
  const std::string a = tmpdir("sa"), b = tmpdir("sb");
  FitResult ra, rb;
  REQUIRE(fit(ds, sub, o, a, &ra, &err));
  REQUIRE(ra.epochs_done == 3);
  for (const auto& h : ra.history) {
    CHECK(std::isfinite(h.loss));
    CHECK(h.shape >= 0);
  }
  // Same bits when resumed half way (the schedule depends on the epoch only).
  require_resume_matches(ds, sub, o, a, b);
  // A resume with another loss or schedule is refused.
  FitOptions o2 = o;
  o2.resume = true;
  FitOptions o3 = o2;
  o3.lambda_s = 1;
  CHECK_FALSE(fit(ds, sub, o3, b, &rb, &err));
  FitOptions o4 = o2;
  o4.shape_loss = "standardised";
  CHECK_FALSE(fit(ds, sub, o4, b, &rb, &err));
  // Bad options.
  FitOptions o5 = o;
  o5.shape_loss = "l1";
  CHECK_FALSE(fit(ds, sub, o5, tmpdir("sc"), &rb, &err));
  FitOptions o6 = o;
  o6.lambda_p = -1;
  CHECK_FALSE(fit(ds, sub, o6, tmpdir("sc"), &rb, &err));
  std::filesystem::remove_all(a);
  std::filesystem::remove_all(b);
  std::filesystem::remove_all(tmpdir("sc"));
}

TEST_CASE("mirror augmentation: changes the fit, resumable, checked", "[fit][mirror]") {
  const data::Dataset ds = make_dataset(4, 1, 40, 10);
  const Subspace sub = make_subspace(ds);
  FitOptions o = small_options();
  o.views_per_epoch = 96;
  o.epochs = 2;
  o.mirror = 0.5;
  std::string err;
  const std::string a = tmpdir("ma"), b = tmpdir("mb"), c = tmpdir("mc");
  FitResult ra, rb, rc;
  REQUIRE(fit(ds, sub, o, a, &ra, &err));
  for (const auto& h : ra.history) CHECK(std::isfinite(h.loss));
  // Same bits when resumed (the flips depend on seed, epoch and position only).
  require_resume_matches(ds, sub, o, a, b);
  // The same run without mirroring trains to other weights.
  FitOptions o0 = o;
  o0.mirror = 0;
  REQUIRE(fit(ds, sub, o0, c, &rc, &err));
  CHECK_FALSE(same_weights(a, c, sub, o));
  // A resume with another mirror share, or a share outside [0, 1], is refused.
  FitOptions o3 = o;
  o3.resume = true;
  o3.mirror = 0.25;
  CHECK_FALSE(fit(ds, sub, o3, b, &rb, &err));
  for (double bad : {-0.1, 1.5, std::nan("")}) {
    FitOptions o4 = o;
    o4.mirror = bad;
    CHECK_FALSE(fit(ds, sub, o4, tmpdir("md"), &rb, &err));
    CHECK(err.find("mirror") != std::string::npos);
  }
  for (const auto& d : {a, b, c, tmpdir("md")}) std::filesystem::remove_all(d);
}

TEST_CASE("real weight: real views weigh more, resumable, checked", "[fit][real_weight]") {
  data::Dataset ds = make_dataset(4, 1, 40, 10);
  // Half the training objects procedural; the real val views get their own figures.
  for (size_t i = 0; i < ds.objects.size(); i += 2)
    if (ds.objects[i].split == data::Split::kTrain) ds.objects[i].source = data::Source::kProcedural;
  const Subspace sub = make_subspace(ds);
  FitOptions o = small_options();
  o.views_per_epoch = 96;
  o.epochs = 2;
  o.real_weight = 3;
  std::string err;
  const std::string a = tmpdir("ra"), b = tmpdir("rb"), c = tmpdir("rc");
  FitResult ra, rb, rc;
  REQUIRE(fit(ds, sub, o, a, &ra, &err));
  for (const auto& h : ra.history) {
    CHECK(std::isfinite(h.loss));
    CHECK(h.real_mean_deg >= 0);
    CHECK(h.real_mean_deg <= 180);
  }
  require_resume_matches(ds, sub, o, a, b);
  // Weight 1 draws other batches, so other weights.
  FitOptions o0 = o;
  o0.real_weight = 1;
  REQUIRE(fit(ds, sub, o0, c, &rc, &err));
  CHECK_FALSE(same_weights(a, c, sub, o));
  // A resume with another weight is refused.
  FitOptions o3 = o;
  o3.resume = true;
  o3.real_weight = 2;
  CHECK_FALSE(fit(ds, sub, o3, b, &rb, &err));
  for (int bad : {0, -1, 101}) {
    FitOptions o4 = o;
    o4.real_weight = bad;
    CHECK_FALSE(fit(ds, sub, o4, tmpdir("rd"), &rb, &err));
    CHECK(err.find("real weight") != std::string::npos);
  }
  for (const auto& d : {a, b, c, tmpdir("rd")}) std::filesystem::remove_all(d);
}
