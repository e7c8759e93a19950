// A tiny end-to-end fit on procedurally made voxel shapes rendered in the
// test: the loss falls, validation pose error is far below chance (126.5 deg
// for random rotations), a resumed run gives the same bits as an
// uninterrupted one, and the wall-clock budget stops after a checkpoint.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <random>

#include "fit.h"

// libtorch pulls in glog, whose CHECK would shadow Catch's.
#undef CHECK
#include <catch2/catch.hpp>

using namespace hbeo;
using namespace hbeo::learn;

namespace {

constexpr int kGrid = 16, kCrop = 32;

struct Box {
  double lo[3], hi[3];
};

// Class 0: a car-like body with a cabin towards the back; class 1: a chair
// with a seat, a back at -x and four legs. Both asymmetric front to back.
std::vector<Box> make_shape(int cls, std::mt19937_64* rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  auto j = [&](double s) { return s * u(*rng); };
  if (cls == 0) {
    const double w = 0.22 + j(0.04), h = 0.12 + j(0.03);
    return {{{-0.5, -0.25, -w}, {0.5, -0.25 + 2 * h, w}},
            {{-0.35 + j(0.05), -0.25 + 2 * h, -w * 0.8}, {0.05 + j(0.05), 0.1 + h + j(0.03), w * 0.8}}};
  }
  const double s = 0.32 + j(0.05), sy = -0.05 + j(0.05);
  std::vector<Box> b = {{{-s, sy, -s}, {s, sy + 0.1, s}},
                        {{-s, sy + 0.1, -s}, {-s + 0.12, 0.5, s}}};
  for (double lx : {-1.0, 1.0})
    for (double lz : {-1.0, 1.0})
      b.push_back({{lx * s - 0.06, -0.5, lz * s - 0.06}, {lx * s + 0.06, sy, lz * s + 0.06}});
  for (auto& x : b)
    for (int k = 0; k < 3; ++k) x.lo[k] = std::max(x.lo[k], -0.5), x.hi[k] = std::min(x.hi[k], 0.5);
  return b;
}

void mat_mul(const double A[9], const double B[9], double C[9]) {
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) C[i * 3 + k] = A[i * 3] * B[k] + A[i * 3 + 1] * B[3 + k] + A[i * 3 + 2] * B[6 + k];
}

// Rodrigues log map with the branch near pi.
void rotation_to_axis_angle(const double R[9], float r[3]) {
  const double c = std::max(-1.0, std::min(1.0, (R[0] + R[4] + R[8] - 1) / 2));
  const double th = std::acos(c);
  double v[3] = {R[7] - R[5], R[2] - R[6], R[3] - R[1]};
  if (th < 1e-6) {
    for (int i = 0; i < 3; ++i) r[i] = float(v[i] / 2);
  } else if (th < M_PI - 1e-3) {
    for (int i = 0; i < 3; ++i) r[i] = float(v[i] * th / (2 * std::sin(th)));
  } else {
    // R + I = 2 k k^T near pi: take the largest column.
    int i = R[0] >= R[4] && R[0] >= R[8] ? 0 : (R[4] >= R[8] ? 1 : 2);
    double k[3];
    for (int a = 0; a < 3; ++a) k[a] = R[a * 3 + i] + (a == i ? 1 : 0);
    const double n = std::sqrt(k[0] * k[0] + k[1] * k[1] + k[2] * k[2]);
    const double sg = (k[0] * v[0] + k[1] * v[1] + k[2] * v[2]) < 0 ? -1 : 1;
    for (int a = 0; a < 3; ++a) r[a] = float(sg * k[a] / n * th);
  }
}

data::Dataset make_dataset(int train_per_class, int val_per_class, int views_train, int views_val) {
  data::Dataset ds;
  ds.crop = kCrop;
  ds.grid = kGrid;
  ds.classes = {"car", "chair"};
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u01(0, 1);
  std::normal_distribution<double> roll(0, 25.0 / 2.5758 * M_PI / 180);
  for (int cls = 0; cls < 2; ++cls)
    for (int i = 0; i < train_per_class + val_per_class; ++i) {
      data::Object o;
      o.class_id = uint32_t(cls);
      o.split = i < train_per_class ? data::Split::kTrain : data::Split::kVal;
      o.voxels.assign(kGrid * kGrid * kGrid / 8, 0);
      const auto boxes = make_shape(cls, &rng);
      for (int z = 0; z < kGrid; ++z)
        for (int y = 0; y < kGrid; ++y)
          for (int x = 0; x < kGrid; ++x) {
            const double p[3] = {(x + 0.5) / kGrid - 0.5, (y + 0.5) / kGrid - 0.5, (z + 0.5) / kGrid - 0.5};
            for (const auto& b : boxes)
              if (p[0] >= b.lo[0] && p[0] <= b.hi[0] && p[1] >= b.lo[1] && p[1] <= b.hi[1] &&
                  p[2] >= b.lo[2] && p[2] <= b.hi[2]) {
                const int v = x + kGrid * (y + kGrid * z);
                o.voxels[v >> 3] |= uint8_t(1 << (v & 7));
                break;
              }
          }
      ds.objects.push_back(o);
    }
  for (uint32_t oi = 0; oi < ds.objects.size(); ++oi) {
    const auto& o = ds.objects[oi];
    const int nv = o.split == data::Split::kTrain ? views_train : views_val;
    for (int k = 0; k < nv; ++k) {
      // Azimuth and elevation over the full range, roll ~ N(0, sigma).
      const double az = 2 * M_PI * u01(rng), el = std::asin(2 * u01(rng) - 1), rl = roll(rng);
      const double Ry[9] = {std::cos(az), 0, std::sin(az), 0, 1, 0, -std::sin(az), 0, std::cos(az)};
      const double Rx[9] = {1, 0, 0, 0, std::cos(el), -std::sin(el), 0, std::sin(el), std::cos(el)};
      const double Rz[9] = {std::cos(rl), -std::sin(rl), 0, std::sin(rl), std::cos(rl), 0, 0, 0, 1};
      double T[9], R[9];
      mat_mul(Rx, Ry, T);
      mat_mul(Rz, T, R);
      data::View v;
      v.object = oi;
      rotation_to_axis_angle(R, v.axis_angle);
      // Orthographic voxel splatting with a z-buffer, depth scaled to [0, 1].
      std::vector<float> zb(kCrop * kCrop, 1e9f);
      const double win = 1.8;
      for (int z = 0; z < kGrid; ++z)
        for (int y = 0; y < kGrid; ++y)
          for (int x = 0; x < kGrid; ++x) {
            if (!o.voxel(kGrid, x, y, z)) continue;
            const double p[3] = {(x + 0.5) / kGrid - 0.5, (y + 0.5) / kGrid - 0.5, (z + 0.5) / kGrid - 0.5};
            const double cx = R[0] * p[0] + R[1] * p[1] + R[2] * p[2];
            const double cy = R[3] * p[0] + R[4] * p[1] + R[5] * p[2];
            const double cz = R[6] * p[0] + R[7] * p[1] + R[8] * p[2];
            const int px = int(std::floor((cx / win + 0.5) * kCrop - 0.5));
            const int py = int(std::floor((-cy / win + 0.5) * kCrop - 0.5));
            for (int dy = 0; dy < 2; ++dy)
              for (int dx = 0; dx < 2; ++dx) {
                const int qx = px + dx, qy = py + dy;
                if (qx < 0 || qy < 0 || qx >= kCrop || qy >= kCrop) continue;
                zb[qy * kCrop + qx] = std::min(zb[qy * kCrop + qx], float(cz));
              }
          }
      v.depth.resize(kCrop * kCrop);
      for (int i = 0; i < kCrop * kCrop; ++i) {
        if (zb[i] > 1e8f) {
          v.depth[i] = 0;
          continue;
        }
        const double xv = (zb[i] + 1.0) / 2.0;  // adapter-style value in [0, 1]
        v.depth[i] = uint16_t(std::max(1.0, std::min(65535.0, std::nearbyint((xv + 1) * 16384))));
      }
      ds.views.push_back(std::move(v));
    }
  }
  return ds;
}

Subspace make_subspace(const data::Dataset& ds) {
  SubspaceOptions so;
  so.dim = 8;
  so.verbose = false;
  return build_subspace(ds, so, nullptr);
}

FitOptions small_options() {
  FitOptions o;
  o.channels = {8, 16, 16, 32, 32};
  o.fc = 64;
  o.batch = 32;
  o.threads = 1;
  o.seed = 5;
  o.verbose = false;
  return o;
}

std::string tmpdir(const std::string& tag) {
  const std::string d = "/tmp/hbeo_fit_test_" + std::to_string(getpid()) + "_" + tag;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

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
