#include "fit.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <map>

#include "fit_epoch.h"
#include "fit_state.h"
#include "mirror.h"

namespace hbeo::learn {

using namespace fit_epoch;
using namespace fit_state;

namespace {

// The network's layers (class count and head set by the caller): convs of
// the given widths, the first at stride 1, the rest at stride 2.
NetConfig net_config(const std::vector<int>& channels, int fc, int input, int shape_dim) {
  NetConfig cfg;
  cfg.channels = channels;
  cfg.strides.assign(cfg.channels.size(), 2);
  cfg.strides[0] = 1;
  cfg.fc = fc;
  cfg.input = input;
  cfg.shape_dim = shape_dim;
  return cfg;
}

}  // namespace

namespace fit_epoch {

ShapeTargets shape_targets(const data::Dataset& ds, const Subspace& sub, const FitOptions& opt) {
  const int d = sub.dim, nobj = int(ds.objects.size());
  const int nrows = opt.mirror > 0 ? 2 * nobj : nobj;
  ShapeTargets t;
  t.rows = torch::zeros({nrows, d});
  Eigen::MatrixXf T(d, nrows);
  for (int i = 0; i < nobj; ++i) {
    const Eigen::VectorXf o = voxel_vector(ds.objects[i], sub.grid);
    T.col(i) = sub.basis.transpose() * o;
    if (nrows > nobj) T.col(nobj + i) = sub.basis.transpose() * mirror_voxels_z(o, sub.grid);
  }
  std::memcpy(t.rows.data_ptr<float>(), T.data(), sizeof(float) * T.size());
  std::vector<int64_t> tr_obj;
  for (int i = 0; i < nobj; ++i)
    if (ds.objects[i].split == data::Split::kTrain) tr_obj.push_back(i);
  const auto tt = t.rows.index_select(0, torch::tensor(tr_obj));
  t.mean = tt.mean(0);
  t.std = tt.std(0, /*unbiased=*/false).clamp_min(1e-3);
  return t;
}

}  // namespace fit_epoch

EpochStats evaluate(HbeoNet& net, const data::Dataset& ds, const Subspace& sub,
                    const std::vector<int>& views, const std::vector<float>& tmean,
                    const std::vector<float>& tstd) {
  torch::NoGradGuard ng;
  net->eval();
  const NetConfig& c = net->cfg;
  EpochStats s;
  std::vector<double> errs;
  long correct = 0;
  double iou_sum = 0;
  std::map<uint32_t, Eigen::VectorXf> truth;
  for (size_t b0 = 0; b0 < views.size(); b0 += 256) {
    const size_t b1 = std::min(views.size(), b0 + 256);
    const auto out = net->forward(make_input(ds, views, b0, b1)).contiguous();
    const auto logits = out.slice(1, c.shape_dim, c.shape_dim + c.num_classes).argmax(1);
    const auto pose = out.slice(1, c.shape_dim + c.num_classes, c.head_outputs());
    const auto r = (c.head == Head::kMdn ? mdn_best_mean(pose, c.components) : pose).contiguous();
    const auto shp = out.slice(1, 0, c.shape_dim).contiguous();
    for (size_t i = b0; i < b1; ++i) {
      const auto& v = ds.views[views[i]];
      const auto& obj = ds.objects[v.object];
      correct += logits[int64_t(i - b0)].item<int64_t>() == int64_t(obj.class_id);
      errs.push_back(geodesic_deg(r[int64_t(i - b0)].data_ptr<float>(), v.axis_angle));
      Eigen::VectorXf coef(c.shape_dim);
      const float* sp = shp[int64_t(i - b0)].data_ptr<float>();
      for (int j = 0; j < c.shape_dim; ++j) coef[j] = sp[j] * tstd[j] + tmean[j];
      auto it = truth.find(v.object);
      if (it == truth.end()) it = truth.emplace(v.object, voxel_vector(obj, sub.grid)).first;
      iou_sum += iou(sub.basis.leftCols(c.shape_dim) * coef, it->second);  // eq. 2
    }
  }
  const double n = std::max<size_t>(views.size(), 1);
  s.val_acc = correct / n;
  s.val_iou = iou_sum / n;
  if (!errs.empty()) {
    double sum = 0;
    long gross = 0;
    for (double e : errs) {
      sum += e;
      gross += e > 15.0;
    }
    s.val_mean_deg = sum / n;
    s.val_gross = gross / n;
    std::nth_element(errs.begin(), errs.begin() + errs.size() / 2, errs.end());
    s.val_median_deg = errs[errs.size() / 2];
  }
  net->train();
  return s;
}

namespace {

// The options a run refuses ("" when none).
std::string check_options(const data::Dataset& ds, const Subspace& sub, const FitOptions& opt) {
  if (sub.grid != int(ds.grid)) return "subspace grid does not match the dataset grid";
  if (opt.batch < 1 || opt.threads < 1 || opt.epochs < 0) return "bad batch/threads/epochs";
  if (opt.shape_loss != "standardised" && opt.shape_loss != "voxel")
    return "shape loss must be standardised or voxel";
  if (!(opt.lambda_p >= 0) || !(opt.lambda_s >= 0) || !(opt.lambda_c >= 0) || !(opt.lr > 0))
    return "lambdas must be >= 0 and lr > 0";
  if (!(opt.mirror >= 0 && opt.mirror <= 1)) return "mirror must be in [0, 1]";
  if (opt.real_weight < 1 || opt.real_weight > 100) return "real weight must be in 1..100";
  return "";
}

// The views a run trains and validates on.
struct ViewSets {
  std::vector<int> train;     // views of training objects
  std::vector<int> pool;      // the epoch's pool: every training view, real ones real_weight times
  std::vector<int> val;       // held-out views (val, else test), at most val_views
  std::vector<int> val_real;  // the real ones (taken before the cap), at most val_views
};

bool is_real(const data::Dataset& ds, int view) {
  return ds.objects.at(ds.views[view].object).source == data::Source::kReal;
}

// At most n of the views, evenly strided (n <= 0: all).
void cap_views(std::vector<int>* views, int n) {
  if (int(views->size()) <= n || n <= 0) return;
  std::vector<int> v;
  for (int k = 0; k < n; ++k) v.push_back((*views)[size_t(k) * views->size() / n]);
  views->swap(v);
}

ViewSets view_sets(const data::Dataset& ds, const FitOptions& opt) {
  ViewSets s;
  std::vector<int> test;
  for (size_t i = 0; i < ds.views.size(); ++i) {
    const auto sp = ds.objects.at(ds.views[i].object).split;
    (sp == data::Split::kTrain ? s.train : sp == data::Split::kVal ? s.val : test).push_back(int(i));
  }
  if (s.val.empty()) s.val = test;
  s.pool = s.train;
  for (int k = 1; k < opt.real_weight; ++k)
    for (int i : s.train)
      if (is_real(ds, i)) s.pool.push_back(i);
  for (int i : s.val)
    if (is_real(ds, i)) s.val_real.push_back(i);
  cap_views(&s.val_real, opt.val_views);
  cap_views(&s.val, opt.val_views);
  return s;
}


// Warm start (--init-from): another run's weights (same network), a fresh
// optimiser; loaded only when not resuming (a resumed run has its own).
// Returns the error, "" when none.
std::string warm_start(const data::Dataset& ds, const FitOptions& opt, const NetConfig& cfg, HbeoNet& net,
                       ShapeTargets* t, InitFrom* init) {
  if (opt.init_from.empty()) return "";
  std::map<std::string, std::string> m;
  if (!read_state(opt.init_from + "/state.txt", &m)) return opt.init_from + "/state.txt: cannot read (--init-from)";
  if (m["head"] != head_name(opt.head) || m["channels"] != join_ints(cfg.channels) ||
      m["fc"] != std::to_string(cfg.fc) || m["shape_dim"] != std::to_string(cfg.shape_dim) ||
      m["input"] != std::to_string(cfg.input))
    return "--init-from: head/network differ from this run's";
  // The run's classes: the other run's, or a selection of them (fit
  // --classes), whose class logits are the other run's rows for them.
  const std::vector<std::string> from = split_str(m["classes"]);
  std::vector<int64_t> rows;
  for (const auto& c : ds.classes) {
    const auto it = std::find(from.begin(), from.end(), c);
    if (it == from.end())
      return "--init-from: class '" + c + "' is not one of the other run's (" + m["classes"] + ")";
    rows.push_back(int64_t(it - from.begin()));
  }
  init->epochs = m["epochs_done"];
  init->wall_s = m["wall_s"];
  init->command = m["command"];
  if (opt.resume) return "";
  if (from == ds.classes) {
    load_model(opt.init_from, net, &t->mean, &t->std);
    return "";
  }
  NetConfig fcfg = cfg;
  fcfg.num_classes = int(from.size());
  HbeoNet other(fcfg);
  load_model(opt.init_from, other, &t->mean, &t->std);
  // fc2's outputs: [shape_dim | classes | pose]; the rows of the kept classes.
  std::vector<int64_t> keep;
  for (int64_t i = 0; i < cfg.shape_dim; ++i) keep.push_back(i);
  for (int64_t r : rows) keep.push_back(cfg.shape_dim + r);
  for (int64_t i = 0; i < cfg.pose_outputs(); ++i) keep.push_back(fcfg.shape_dim + fcfg.num_classes + i);
  const torch::Tensor idx = torch::tensor(keep, torch::kLong);
  torch::NoGradGuard ng;
  auto src = other->named_parameters(), dst = net->named_parameters();
  for (auto& p : dst) {
    const torch::Tensor& v = src[p.key()];
    p.value().copy_(p.key().rfind("fc2.", 0) == 0 ? v.index_select(0, idx) : v);
  }
  auto sb = other->named_buffers(), db = net->named_buffers();
  for (auto& b : db) b.value().copy_(sb[b.key()]);
  return "";
}

// Where a run stands: its first epoch and the wall time of the runs before
// it (resume), the history of every epoch so far.
struct Progress {
  int start_epoch = 0;
  double wall_before = 0;
  std::vector<EpochStats> history;
};

// Resume (--resume): the run directory's checkpoint, optimiser and history,
// when its state matches these options. Returns the error, "" when none.
std::string resume(const std::string& dir, const FitOptions& opt, const NetConfig& cfg, HbeoNet& net,
                   torch::optim::Adam& adam, ShapeTargets* t, Progress* p) {
  std::map<std::string, std::string> m;
  if (!read_state(dir + "/state.txt", &m)) return dir + "/state.txt: cannot read (nothing to resume)";
  if (m["head"] != head_name(opt.head) || m["channels"] != join_ints(cfg.channels) ||
      m["fc"] != std::to_string(cfg.fc) || m["seed"] != std::to_string(opt.seed) ||
      m["batch"] != std::to_string(opt.batch) || m["threads"] != std::to_string(opt.threads) ||
      (m.count("schedule") ? m["schedule"] : schedule_string(FitOptions{})) != schedule_string(opt))
    return "--resume: head/network/seed/batch/threads/loss/schedule differ from the checkpoint's";
  p->start_epoch = std::stoi(m["epochs_done"]);
  p->wall_before = std::stod(m["wall_s"]);
  load_model(dir, net, &t->mean, &t->std);
  load_optimizer(dir, adam);
  p->history = read_history(m, p->start_epoch);
  return "";
}

// Validation figures on the held-out views, and on their real ones.
EpochStats validate(HbeoNet& net, const data::Dataset& ds, const Subspace& sub, const ViewSets& views,
                    const std::vector<float>& vmean, const std::vector<float>& vstd) {
  EpochStats s = evaluate(net, ds, sub, views.val, vmean, vstd);
  if (!views.val_real.empty()) {
    const EpochStats sr = evaluate(net, ds, sub, views.val_real, vmean, vstd);
    s.real_mean_deg = sr.val_mean_deg;
    s.real_gross = sr.val_gross;
  }
  return s;
}

// Training throughput over a run's epochs (FitResult's rates).
struct Throughput {
  double images = 0, train_s = 0, train_cpu = 0;
};

// One epoch: the training pass over the epoch's order, validation, the
// epoch's figures (training means and rates).
EpochStats run_epoch(Trainer& tr, const Subspace& sub, const ViewSets& views, const std::vector<float>& vmean,
                     const std::vector<float>& vstd, size_t per_epoch, int epoch, Throughput* tp) {
  const auto t0 = Clock::now();
  const std::clock_t c0 = std::clock();
  const std::vector<int> order = epoch_order(views.pool, tr.opt.seed, epoch, per_epoch);
  set_epoch_lr(tr.opt, epoch, tr.adam);
  const EpochSums sums = train_epoch(tr, order, epoch, t0);
  const double train_s = seconds_since(t0);
  const double train_cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;
  EpochStats s = validate(tr.net, tr.ds, sub, views, vmean, vstd);
  s.epoch = epoch + 1;
  s.loss = sums.loss / std::max(sums.batches, 1L);
  s.pose = sums.pose / std::max(sums.batches, 1L);
  s.shape = sums.shape / std::max(sums.batches, 1L);
  s.cls = sums.cls / std::max(sums.batches, 1L);
  s.img_per_s = double(order.size()) / train_s;
  s.img_per_cpu_s = double(order.size()) / std::max(train_cpu, 1e-9);
  s.seconds = seconds_since(t0);
  tp->images += double(order.size());
  tp->train_s += train_s;
  tp->train_cpu += train_cpu;
  return s;
}

// The checkpoint after epochs_done epochs: weights, optimiser, state.txt.
bool checkpoint(const std::string& dir, const Trainer& tr, const InitFrom& init, const Progress& progress,
                int epochs_done, Clock::time_point t_start) {
  save_checkpoint(dir, tr.net, tr.adam, tr.targets.mean, tr.targets.std);
  const double wall = progress.wall_before + seconds_since(t_start);
  return write_state(dir + "/state.txt",
                     run_state(tr.ds, tr.opt, tr.cfg, init, progress.history, epochs_done, wall));
}

void print_start(const FitOptions& opt, const NetConfig& cfg, const ViewSets& views, size_t per_epoch) {
  std::fprintf(stderr,
               "fit: head %s, %zu train views (pool %zu, %zu per epoch), %zu val views (%zu real), "
               "%d classes, d=%d\n"
               "fit: network %lld MACs, %lld parameters (BatchNorm folded), %d thread(s)\n",
               head_name(opt.head), views.train.size(), views.pool.size(), per_epoch, views.val.size(),
               views.val_real.size(), cfg.num_classes, cfg.shape_dim,
               (long long)cfg.macs(), (long long)cfg.params(), opt.threads);
}

void print_epoch(const EpochStats& s) {
  std::fprintf(stderr,
               "epoch %d: loss %.4f (pose %.4f shape %.4f class %.4f) | val acc %.3f IoU %.3f "
               "pose mean %.1f median %.1f >15 %.1f%% (real views: mean %.1f >15 %.1f%%) | "
               "%.1f img/s (%.1f per CPU-s), %.0f s\n",
               s.epoch, s.loss, s.pose, s.shape, s.cls, s.val_acc, s.val_iou, s.val_mean_deg,
               s.val_median_deg, 100 * s.val_gross, s.real_mean_deg, 100 * s.real_gross,
               s.img_per_s, s.img_per_cpu_s, s.seconds);
}

}  // namespace

bool fit(const data::Dataset& ds, const Subspace& sub, const FitOptions& opt,
         const std::string& dir, FitResult* result, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  const auto t_start = Clock::now();
  const std::string bad = check_options(ds, sub, opt);
  if (!bad.empty()) return fail(bad);
  torch::set_num_threads(opt.threads);
  torch::manual_seed(opt.seed);

  NetConfig cfg = net_config(opt.channels, opt.fc, int(ds.crop), sub.dim);
  cfg.num_classes = int(ds.classes.size());
  cfg.head = opt.head;
  HbeoNet net(cfg);

  const ViewSets views = view_sets(ds, opt);
  if (views.train.empty()) return fail("no training views");
  ShapeTargets targets = shape_targets(ds, sub, opt);
  torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(opt.lr));
  InitFrom init;
  std::string why = warm_start(ds, opt, cfg, net, &targets, &init);
  if (!why.empty()) return fail(why);
  Progress progress;
  if (opt.resume) {
    why = resume(dir, opt, cfg, net, adam, &targets, &progress);
    if (!why.empty()) return fail(why);
  }
  const std::vector<float> vmean = to_vec(targets.mean), vstd = to_vec(targets.std);
  const torch::Tensor& tstd = targets.std;
  Trainer tr{ds, opt, cfg, net, adam, targets,
             opt.shape_loss == "voxel" ? (tstd * tstd) / (tstd * tstd).mean() : torch::ones_like(tstd)};

  const size_t per_epoch = opt.views_per_epoch > 0 ? std::min<size_t>(opt.views_per_epoch, views.pool.size())
                                                   : views.pool.size();
  if (opt.verbose) print_start(opt, cfg, views, per_epoch);
  net->train();
  bool budget_stop = false;
  Throughput tp;
  int epoch = progress.start_epoch;
  for (; epoch < opt.epochs; ++epoch) {
    const EpochStats s = run_epoch(tr, sub, views, vmean, vstd, per_epoch, epoch, &tp);
    progress.history.push_back(s);
    if (opt.verbose) print_epoch(s);
    if (!checkpoint(dir, tr, init, progress, epoch + 1, t_start)) return fail(dir + "/state.txt: cannot write");
    // Stop after this checkpoint when another epoch would overrun the budget.
    if (opt.minutes > 0 && epoch + 1 < opt.epochs &&
        seconds_since(t_start) + s.seconds > opt.minutes * 60) {
      budget_stop = true;
      ++epoch;
      if (opt.verbose) std::fprintf(stderr, "fit: --minutes budget reached, stopped after epoch %d\n", epoch);
      break;
    }
  }
  if (result) {
    result->history = progress.history;
    result->epochs_done = epoch;
    result->stopped_by_budget = budget_stop;
    result->wall_s = progress.wall_before + seconds_since(t_start);
    result->img_per_s = tp.train_s > 0 ? tp.images / tp.train_s : 0;
    result->img_per_cpu_s = tp.train_cpu > 0 ? tp.images / tp.train_cpu : 0;
  }
  return true;
}

namespace {

// A run directory's state and the network of its checkpoint (eval mode),
// for export and validation; false with *error when the state cannot be read
// or its head or d does not fit the subspace.
bool load_run(const std::string& dir, const Subspace& sub, std::map<std::string, std::string>* m, HbeoNet* net,
              torch::Tensor* tmean, torch::Tensor* tstd, std::string* error) {
  if (!read_state(dir + "/state.txt", m)) {
    if (error) *error = dir + "/state.txt: cannot read";
    return false;
  }
  NetConfig cfg = net_config(split_ints((*m)["channels"]), std::stoi((*m)["fc"]), std::stoi((*m)["input"]),
                             std::stoi((*m)["shape_dim"]));
  cfg.num_classes = int(split_str((*m)["classes"]).size());
  if (!parse_head((*m)["head"], &cfg.head) || cfg.shape_dim != sub.dim) {
    if (error) *error = dir + ": head or shape_dim does not match the subspace";
    return false;
  }
  *net = HbeoNet(cfg);
  load_model(dir, *net, tmean, tstd);
  (*net)->eval();
  return true;
}

}  // namespace

bool validate_run(const std::string& dir, const data::Dataset& ds, const Subspace& sub, int max_views,
                  std::vector<ValidationRow>* rows, std::string* error) {
  std::map<std::string, std::string> m;
  HbeoNet net{nullptr};
  torch::Tensor tmean, tstd;
  if (!load_run(dir, sub, &m, &net, &tmean, &tstd, error)) return false;
  if (net->cfg.input != int(ds.crop)) {
    *error = dir + ": the network's input is not the dataset's crop";
    return false;
  }
  if (m["classes"] != join_strs(ds.classes)) {
    *error = dir + ": the run's classes (" + m["classes"] + ") are not the dataset's (" + join_strs(ds.classes) + ")";
    return false;
  }
  const std::vector<float> vmean = to_vec(tmean), vstd = to_vec(tstd);
  std::vector<int> held, test;
  for (size_t i = 0; i < ds.views.size(); ++i) {
    const auto sp = ds.objects[ds.views[i].object].split;
    if (sp == data::Split::kVal) held.push_back(int(i));
    if (sp == data::Split::kTest) test.push_back(int(i));
  }
  if (held.empty()) held = test;
  std::vector<std::string> names = ds.classes;
  names.push_back("all");
  for (size_t c = 0; c < names.size(); ++c)
    for (const char* kind : {"real", "procedural", "all"}) {
      std::vector<int> v;
      for (int i : held) {
        const auto& o = ds.objects[ds.views[i].object];
        if (c < ds.classes.size() && o.class_id != c) continue;
        const bool real = o.source == data::Source::kReal;
        if ((kind[0] == 'r' && !real) || (kind[0] == 'p' && real)) continue;
        v.push_back(i);
      }
      if (v.empty()) continue;
      cap_views(&v, max_views);
      ValidationRow r;
      r.cls = names[c];
      r.kind = kind;
      r.views = v.size();
      r.s = evaluate(net, ds, sub, v, vmean, vstd);
      rows->push_back(r);
    }
  return true;
}

bool export_run(const std::string& dir, const Subspace& sub, const std::string& out_path,
                std::string* error, float shape_threshold,
                const std::vector<std::string>& pose_classes) {
  std::map<std::string, std::string> m;
  HbeoNet net{nullptr};
  torch::Tensor tmean, tstd;
  if (!load_run(dir, sub, &m, &net, &tmean, &tstd, error)) return false;
  ExportInfo info;
  info.classes = split_str(m["classes"]);
  info.target_mean = to_vec(tmean);
  info.target_std = to_vec(tstd);
  info.adapter_margin = std::stof(m["adapter_margin"]);
  info.adapter_background = std::stof(m["adapter_background"]);
  info.shape_threshold = shape_threshold;
  info.pose_classes = pose_classes;
  info.provenance = {{"train.network", "hbeo-cnn-v1"},
                     {"train.seed", m["seed"]},
                     {"train.threads", m["threads"]},
                     {"train.batch", m["batch"]},
                     {"train.epochs", m["epochs_done"]},
                     {"train.wall_s", m["wall_s"]},
                     {"train.dataset_checksum", m["dataset_checksum"]},
                     {"train.command", m["command"]}};
  if (!m["schedule"].empty()) info.provenance.push_back({"train.schedule", m["schedule"]});
  if (!m["init_command"].empty()) {
    info.provenance.push_back({"train.init_epochs", m["init_epochs"]});
    info.provenance.push_back({"train.init_wall_s", m["init_wall_s"]});
    info.provenance.push_back({"train.init_command", m["init_command"]});
  }
  const HbwFile f = export_hbw(net, sub, info);
  codegen::ModelSpec spec;  // the runtime's own checks (pose_classes among them)
  if (!codegen::parse_model(f, &spec, error)) return false;
  return codegen::write_weights(out_path, f, error);
}

}  // namespace hbeo::learn
