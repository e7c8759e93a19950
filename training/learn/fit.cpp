#include "fit.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include "hbeo/kernels/adapter.h"
#include "mirror.h"

namespace hbeo::learn {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::string join_ints(const std::vector<int>& v) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + std::to_string(v[i]);
  return s;
}

std::vector<int> split_ints(const std::string& s) {
  std::vector<int> v;
  std::stringstream ss(s);
  std::string t;
  while (std::getline(ss, t, ',')) v.push_back(std::stoi(t));
  return v;
}

std::vector<std::string> split_str(const std::string& s) {
  std::vector<std::string> v;
  std::stringstream ss(s);
  std::string t;
  while (std::getline(ss, t, ',')) v.push_back(t);
  return v;
}

using State = std::vector<std::pair<std::string, std::string>>;

bool write_state(const std::string& path, const State& st) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream o(tmp);
    for (const auto& kv : st) o << kv.first << "=" << kv.second << "\n";
    if (!o) return false;
  }
  return std::rename(tmp.c_str(), path.c_str()) == 0;
}

bool read_state(const std::string& path, std::map<std::string, std::string>* st) {
  std::ifstream in(path);
  if (!in) return false;
  std::string line;
  while (std::getline(in, line)) {
    const auto eq = line.find('=');
    if (eq != std::string::npos) (*st)[line.substr(0, eq)] = line.substr(eq + 1);
  }
  return true;
}

std::string fmt(double v) {
  std::ostringstream o;
  o.precision(17);
  o << v;
  return o.str();
}

std::string join_strs(const std::vector<std::string>& v) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + v[i];
  return s;
}

// Loss weights, shape term, learning rate schedule and warm start of a run, in one
// line of state.txt (a resumed run must match it).
std::string schedule_string(const FitOptions& o) {
  std::string s = "lambda=" + fmt(o.lambda_p) + "," + fmt(o.lambda_s) + "," + fmt(o.lambda_c) +
                  " shape_loss=" + o.shape_loss + " lr=" + fmt(o.lr);
  if (o.lr_final >= 0) s += " lr_final=" + fmt(o.lr_final) + " epochs=" + std::to_string(o.epochs);
  if (!o.init_from.empty()) s += " init_from=" + o.init_from;
  if (o.mirror > 0) s += " mirror=" + fmt(o.mirror);
  if (o.real_weight != 1) s += " real_weight=" + std::to_string(o.real_weight);
  return s;
}

// Input batch from the dataset's stored crops (dataset.h decode_depth);
// samples with flip[i - b0] set are mirrored (mirror.h).
torch::Tensor make_input(const data::Dataset& ds, const std::vector<int>& views, size_t b0, size_t b1,
                         const std::vector<char>* flip = nullptr) {
  const int c = int(ds.crop);
  auto x = torch::empty({int64_t(b1 - b0), 1, c, c}, torch::kFloat32);
  float* p = x.data_ptr<float>();
  for (size_t i = b0; i < b1; ++i) {
    const auto& d = ds.views[views[i]].depth;
    float* img = p;
    for (int k = 0; k < c * c; ++k) *p++ = data::decode_depth(d[k]);
    if (flip && (*flip)[i - b0]) kernels::mirror_columns_f32(img, c, c);
  }
  return x;
}

// Uniform [0, 1) from (seed, epoch, position): SplitMix64 finaliser.
double sample_uniform(uint64_t seed, int epoch, size_t pos) {
  uint64_t z = seed * 0xD1B54A32D192ED03ull + uint64_t(epoch) * 0x9E3779B97F4A7C15ull + pos;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return double(z >> 11) * 0x1.0p-53;
}

void save_checkpoint(const std::string& dir, HbeoNet& net, torch::optim::Adam& adam,
                     const torch::Tensor& tmean, const torch::Tensor& tstd) {
  torch::serialize::OutputArchive a;
  net->save(a);
  a.write("target_mean", tmean);
  a.write("target_std", tstd);
  a.save_to(dir + "/checkpoint.pt.tmp");
  torch::serialize::OutputArchive o;
  adam.save(o);
  o.save_to(dir + "/optimizer.pt.tmp");
  std::rename((dir + "/checkpoint.pt.tmp").c_str(), (dir + "/checkpoint.pt").c_str());
  std::rename((dir + "/optimizer.pt.tmp").c_str(), (dir + "/optimizer.pt").c_str());
}

void load_model(const std::string& dir, HbeoNet& net, torch::Tensor* tmean, torch::Tensor* tstd) {
  torch::serialize::InputArchive a;
  a.load_from(dir + "/checkpoint.pt");
  net->load(a);
  a.read("target_mean", *tmean);
  a.read("target_std", *tstd);
}

std::vector<float> to_vec(const torch::Tensor& t) {
  const auto c = t.contiguous();
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

}  // namespace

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

bool fit(const data::Dataset& ds, const Subspace& sub, const FitOptions& opt,
         const std::string& dir, FitResult* result, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  const auto t_start = Clock::now();
  if (sub.grid != int(ds.grid)) return fail("subspace grid does not match the dataset grid");
  if (opt.batch < 1 || opt.threads < 1 || opt.epochs < 0) return fail("bad batch/threads/epochs");
  if (opt.shape_loss != "standardised" && opt.shape_loss != "voxel")
    return fail("shape loss must be standardised or voxel");
  if (!(opt.lambda_p >= 0) || !(opt.lambda_s >= 0) || !(opt.lambda_c >= 0) || !(opt.lr > 0))
    return fail("lambdas must be >= 0 and lr > 0");
  if (!(opt.mirror >= 0 && opt.mirror <= 1)) return fail("mirror must be in [0, 1]");
  if (opt.real_weight < 1 || opt.real_weight > 100) return fail("real weight must be in 1..100");
  torch::set_num_threads(opt.threads);
  torch::manual_seed(opt.seed);

  NetConfig cfg;
  cfg.channels = opt.channels;
  cfg.strides.assign(cfg.channels.size(), 2);
  cfg.strides[0] = 1;
  cfg.fc = opt.fc;
  cfg.input = int(ds.crop);
  cfg.shape_dim = sub.dim;
  cfg.num_classes = int(ds.classes.size());
  cfg.head = opt.head;
  HbeoNet net(cfg);

  // Views of training objects, and held-out views (val, else test).
  std::vector<int> train, val, test;
  for (size_t i = 0; i < ds.views.size(); ++i) {
    const auto sp = ds.objects.at(ds.views[i].object).split;
    (sp == data::Split::kTrain ? train : sp == data::Split::kVal ? val : test).push_back(int(i));
  }
  if (val.empty()) val = test;
  if (train.empty()) return fail("no training views");
  // The epoch's pool: every training view, real ones real_weight times.
  std::vector<int> pool = train;
  for (int k = 1; k < opt.real_weight; ++k)
    for (int i : train)
      if (ds.objects.at(ds.views[i].object).source == data::Source::kReal) pool.push_back(i);
  // Real val views (before the cap), for the real-only validation figures.
  std::vector<int> val_real;
  for (int i : val)
    if (ds.objects.at(ds.views[i].object).source == data::Source::kReal) val_real.push_back(i);
  // At most val_views of each, evenly strided.
  auto cap = [&](std::vector<int>* views) {
    if (int(views->size()) <= opt.val_views || opt.val_views <= 0) return;
    std::vector<int> v;
    for (int k = 0; k < opt.val_views; ++k) v.push_back((*views)[size_t(k) * views->size() / opt.val_views]);
    views->swap(v);
  };
  cap(&val_real);
  cap(&val);

  // Shape targets o' = W^T o (eq. 1), standardised over the training objects.
  const int d = sub.dim, nobj = int(ds.objects.size());
  // Rows nobj..2 nobj-1: the objects mirrored in z (mirror.h), when used.
  const int nrows = opt.mirror > 0 ? 2 * nobj : nobj;
  torch::Tensor targets = torch::zeros({nrows, d});
  {
    Eigen::MatrixXf T(d, nrows);
    for (int i = 0; i < nobj; ++i) {
      const Eigen::VectorXf o = voxel_vector(ds.objects[i], sub.grid);
      T.col(i) = sub.basis.transpose() * o;
      if (nrows > nobj) T.col(nobj + i) = sub.basis.transpose() * mirror_voxels_z(o, sub.grid);
    }
    std::memcpy(targets.data_ptr<float>(), T.data(), sizeof(float) * T.size());
  }
  torch::Tensor tmean, tstd;
  {
    std::vector<int64_t> tr_obj;
    for (int i = 0; i < nobj; ++i)
      if (ds.objects[i].split == data::Split::kTrain) tr_obj.push_back(i);
    const auto tt = targets.index_select(0, torch::tensor(tr_obj));
    tmean = tt.mean(0);
    tstd = tt.std(0, /*unbiased=*/false).clamp_min(1e-3);
  }
  torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(opt.lr));

  // Warm start: another run's weights (same network), a fresh optimiser.
  std::string init_epochs, init_wall, init_command;
  if (!opt.init_from.empty()) {
    std::map<std::string, std::string> m;
    if (!read_state(opt.init_from + "/state.txt", &m))
      return fail(opt.init_from + "/state.txt: cannot read (--init-from)");
    if (m["head"] != head_name(opt.head) || m["channels"] != join_ints(cfg.channels) ||
        m["fc"] != std::to_string(cfg.fc) || m["shape_dim"] != std::to_string(cfg.shape_dim) ||
        m["input"] != std::to_string(cfg.input) || m["classes"] != join_strs(ds.classes))
      return fail("--init-from: head/network/classes differ from this run's");
    init_epochs = m["epochs_done"];
    init_wall = m["wall_s"];
    init_command = m["command"];
    if (!opt.resume) load_model(opt.init_from, net, &tmean, &tstd);
  }

  State st;
  int start_epoch = 0;
  double wall_before = 0;
  std::vector<EpochStats> history;
  if (opt.resume) {
    std::map<std::string, std::string> m;
    if (!read_state(dir + "/state.txt", &m)) return fail(dir + "/state.txt: cannot read (nothing to resume)");
    if (m["head"] != head_name(opt.head) || m["channels"] != join_ints(cfg.channels) ||
        m["fc"] != std::to_string(cfg.fc) || m["seed"] != std::to_string(opt.seed) ||
        m["batch"] != std::to_string(opt.batch) || m["threads"] != std::to_string(opt.threads) ||
        (m.count("schedule") ? m["schedule"] : schedule_string(FitOptions{})) != schedule_string(opt))
      return fail("--resume: head/network/seed/batch/threads/loss/schedule differ from the checkpoint's");
    start_epoch = std::stoi(m["epochs_done"]);
    wall_before = std::stod(m["wall_s"]);
    load_model(dir, net, &tmean, &tstd);
    torch::serialize::InputArchive a;
    a.load_from(dir + "/optimizer.pt");
    adam.load(a);
    for (int e = 0; e < start_epoch; ++e) {
      std::istringstream is(m["epoch." + std::to_string(e)]);
      EpochStats s;
      s.epoch = e + 1;
      is >> s.loss >> s.pose >> s.shape >> s.cls >> s.val_acc >> s.val_iou >> s.val_mean_deg >>
          s.val_median_deg >> s.val_gross >> s.img_per_s >> s.seconds;
      history.push_back(s);
    }
  }
  const std::vector<float> vmean = to_vec(tmean), vstd = to_vec(tstd);
  const torch::Tensor shape_w = opt.shape_loss == "voxel"
                                    ? (tstd * tstd) / (tstd * tstd).mean()
                                    : torch::ones_like(tstd);

  const size_t per_epoch = opt.views_per_epoch > 0 ? std::min<size_t>(opt.views_per_epoch, pool.size())
                                                   : pool.size();
  if (opt.verbose)
    std::fprintf(stderr,
                 "fit: head %s, %zu train views (pool %zu, %zu per epoch), %zu val views (%zu real), "
                 "%d classes, d=%d\n"
                 "fit: network %lld MACs, %lld parameters (BatchNorm folded), %d thread(s)\n",
                 head_name(opt.head), train.size(), pool.size(), per_epoch, val.size(), val_real.size(),
                 cfg.num_classes, d,
                 (long long)cfg.macs(), (long long)cfg.params(), opt.threads);
  net->train();
  bool budget_stop = false;
  double imgs_total = 0, train_s_total = 0, train_cpu_total = 0;
  int epoch = start_epoch;
  for (; epoch < opt.epochs; ++epoch) {
    const auto t0 = Clock::now();
    const std::clock_t c0 = std::clock();
    // The order depends only on (seed, epoch), so a resumed run sees the same batches.
    std::vector<int> order = pool;
    std::mt19937_64 rng(opt.seed * 0x9E3779B97F4A7C15ull + uint64_t(epoch));
    std::shuffle(order.begin(), order.end(), rng);
    order.resize(per_epoch);
    if (opt.lr_final >= 0) {  // linear schedule; depends on the epoch only (resume-safe)
      const double t = opt.epochs > 1 ? double(epoch) / double(opt.epochs - 1) : 1.0;
      const double lr = opt.lr + (opt.lr_final - opt.lr) * t;
      for (auto& g : adam.param_groups())
        static_cast<torch::optim::AdamOptions&>(g.options()).lr(lr);
    }
    double sl = 0, sp = 0, ss = 0, sc = 0;
    long nb = 0;
    auto last_print = Clock::now();
    for (size_t b0 = 0; b0 < order.size(); b0 += size_t(opt.batch)) {
      const size_t b1 = std::min(order.size(), b0 + size_t(opt.batch));
      if (b1 - b0 < 2) break;  // BatchNorm needs two samples
      std::vector<char> flip(b1 - b0, 0);
      if (opt.mirror > 0)
        for (size_t i = b0; i < b1; ++i) flip[i - b0] = sample_uniform(opt.seed, epoch, i) < opt.mirror;
      const auto x = make_input(ds, order, b0, b1, &flip);
      std::vector<int64_t> obj, cls;
      auto pose_t = torch::empty({int64_t(b1 - b0), 3});
      float* pt = pose_t.data_ptr<float>();
      for (size_t i = b0; i < b1; ++i) {
        const auto& v = ds.views[order[i]];
        const bool f = flip[i - b0] != 0;
        obj.push_back(int64_t(v.object) + (f ? nobj : 0));
        cls.push_back(ds.objects[v.object].class_id);
        float* r = pt + 3 * (i - b0);
        if (f) {
          mirror_axis_angle(v.axis_angle, r);
        } else {
          for (int k = 0; k < 3; ++k) r[k] = v.axis_angle[k];
        }
      }
      const auto tgt = (targets.index_select(0, torch::tensor(obj)) - tmean) / tstd;
      const auto out = net->forward(x);
      const auto shape_out = out.slice(1, 0, d);
      const auto cls_out = out.slice(1, d, d + cfg.num_classes);
      const auto pose_out = out.slice(1, d + cfg.num_classes, cfg.head_outputs());
      // Euclidean loss over the standardised coefficients (weights: FitOptions::shape_loss).
      const auto l_shape = ((shape_out - tgt).pow(2) * shape_w).mean();
      const auto l_cls = torch::nn::functional::cross_entropy(cls_out, torch::tensor(cls));
      const auto l_pose = opt.head == Head::kMdn
                              ? mdn_nll(pose_out, pose_t, cfg.components, cfg.var_eps).mean()
                              : (pose_out - pose_t).pow(2).sum(1).mean();
      const auto loss = opt.lambda_p * l_pose + opt.lambda_s * l_shape + opt.lambda_c * l_cls;
      adam.zero_grad();
      loss.backward();
      adam.step();
      sl += loss.item<double>();
      sp += l_pose.item<double>();
      ss += l_shape.item<double>();
      sc += l_cls.item<double>();
      ++nb;
      if (opt.verbose && seconds_since(last_print) > 10) {
        last_print = Clock::now();
        const double el = seconds_since(t0), rate = double(b1) / el;
        const double left = (double(order.size() - b1) + double(opt.epochs - epoch - 1) * order.size()) / rate;
        std::fprintf(stderr, "  epoch %d  %zu/%zu  loss %.4f  %.1f img/s  ETA %.1f min\n", epoch + 1, b1,
                     order.size(), sl / nb, rate, left / 60);
      }
    }
    const double train_s = seconds_since(t0);
    const double train_cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;
    EpochStats s = evaluate(net, ds, sub, val, vmean, vstd);
    if (!val_real.empty()) {
      const EpochStats sr = evaluate(net, ds, sub, val_real, vmean, vstd);
      s.real_mean_deg = sr.val_mean_deg;
      s.real_gross = sr.val_gross;
    }
    s.epoch = epoch + 1;
    s.loss = sl / std::max(nb, 1L);
    s.pose = sp / std::max(nb, 1L);
    s.shape = ss / std::max(nb, 1L);
    s.cls = sc / std::max(nb, 1L);
    s.img_per_s = double(order.size()) / train_s;
    s.img_per_cpu_s = double(order.size()) / std::max(train_cpu, 1e-9);
    train_cpu_total += train_cpu;
    s.seconds = seconds_since(t0);
    imgs_total += double(order.size());
    train_s_total += train_s;
    history.push_back(s);
    if (opt.verbose)
      std::fprintf(stderr,
                   "epoch %d: loss %.4f (pose %.4f shape %.4f class %.4f) | val acc %.3f IoU %.3f "
                   "pose mean %.1f median %.1f >15 %.1f%% (real views: mean %.1f >15 %.1f%%) | "
                   "%.1f img/s (%.1f per CPU-s), %.0f s\n",
                   s.epoch, s.loss, s.pose, s.shape, s.cls, s.val_acc, s.val_iou, s.val_mean_deg,
                   s.val_median_deg, 100 * s.val_gross, s.real_mean_deg, 100 * s.real_gross,
                   s.img_per_s, s.img_per_cpu_s, s.seconds);

    save_checkpoint(dir, net, adam, tmean, tstd);
    const double wall = wall_before + seconds_since(t_start);
    st.clear();
    st.emplace_back("epochs_done", std::to_string(epoch + 1));
    st.emplace_back("wall_s", fmt(wall));
    st.emplace_back("head", head_name(opt.head));
    st.emplace_back("channels", join_ints(cfg.channels));
    st.emplace_back("fc", std::to_string(cfg.fc));
    st.emplace_back("input", std::to_string(cfg.input));
    st.emplace_back("shape_dim", std::to_string(cfg.shape_dim));
    std::string cl;
    for (size_t i = 0; i < ds.classes.size(); ++i) cl += (i ? "," : "") + ds.classes[i];
    st.emplace_back("classes", cl);
    st.emplace_back("seed", std::to_string(opt.seed));
    st.emplace_back("batch", std::to_string(opt.batch));
    st.emplace_back("threads", std::to_string(opt.threads));
    st.emplace_back("adapter_margin", fmt(ds.adapter_margin));
    st.emplace_back("adapter_background", fmt(ds.adapter_background));
    st.emplace_back("dataset_checksum", opt.dataset_checksum);
    st.emplace_back("schedule", schedule_string(opt));
    if (!opt.init_from.empty()) {
      st.emplace_back("init_epochs", init_epochs);
      st.emplace_back("init_wall_s", init_wall);
      st.emplace_back("init_command", init_command);
    }
    st.emplace_back("command", opt.command);
    for (const auto& h : history) {
      std::ostringstream o;
      o.precision(9);
      o << h.loss << " " << h.pose << " " << h.shape << " " << h.cls << " " << h.val_acc << " "
        << h.val_iou << " " << h.val_mean_deg << " " << h.val_median_deg << " " << h.val_gross << " "
        << h.img_per_s << " " << h.seconds;
      st.emplace_back("epoch." + std::to_string(h.epoch - 1), o.str());
    }
    if (!write_state(dir + "/state.txt", st)) return fail(dir + "/state.txt: cannot write");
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
    result->history = history;
    result->epochs_done = epoch;
    result->stopped_by_budget = budget_stop;
    result->wall_s = wall_before + seconds_since(t_start);
    result->img_per_s = train_s_total > 0 ? imgs_total / train_s_total : 0;
    result->img_per_cpu_s = train_cpu_total > 0 ? imgs_total / train_cpu_total : 0;
  }
  return true;
}

bool export_run(const std::string& dir, const Subspace& sub, const std::string& out_path,
                std::string* error, float shape_threshold) {
  std::map<std::string, std::string> m;
  if (!read_state(dir + "/state.txt", &m)) {
    if (error) *error = dir + "/state.txt: cannot read";
    return false;
  }
  NetConfig cfg;
  cfg.channels = split_ints(m["channels"]);
  cfg.strides.assign(cfg.channels.size(), 2);
  cfg.strides[0] = 1;
  cfg.fc = std::stoi(m["fc"]);
  cfg.input = std::stoi(m["input"]);
  cfg.shape_dim = std::stoi(m["shape_dim"]);
  ExportInfo info;
  info.classes = split_str(m["classes"]);
  cfg.num_classes = int(info.classes.size());
  if (!parse_head(m["head"], &cfg.head) || cfg.shape_dim != sub.dim) {
    if (error) *error = dir + ": head or shape_dim does not match the subspace";
    return false;
  }
  HbeoNet net(cfg);
  torch::Tensor tmean, tstd;
  load_model(dir, net, &tmean, &tstd);
  net->eval();
  info.target_mean = to_vec(tmean);
  info.target_std = to_vec(tstd);
  info.adapter_margin = std::stof(m["adapter_margin"]);
  info.adapter_background = std::stof(m["adapter_background"]);
  info.shape_threshold = shape_threshold;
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
  return codegen::write_weights(out_path, export_hbw(net, sub, info), error);
}

}  // namespace hbeo::learn
