#include "fit_epoch.h"

#include <algorithm>
#include <cstdio>
#include <random>

#include "hbeo/kernels/adapter.h"
#include "mirror.h"

namespace hbeo::learn::fit_epoch {
namespace {

// Uniform [0, 1) from (seed, epoch, position): SplitMix64 finaliser.
double sample_uniform(uint64_t seed, int epoch, size_t pos) {
  uint64_t z = seed * 0xD1B54A32D192ED03ull + uint64_t(epoch) * 0x9E3779B97F4A7C15ull + pos;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return double(z >> 11) * 0x1.0p-53;
}

// One batch, views order[b0..b1): inputs and labels, the samples drawn for
// mirroring (mirror.h) mirrored in all three.
struct Batch {
  torch::Tensor x, pose;
  std::vector<int64_t> rows, cls;  // shape-target rows, class ids
};

Batch make_batch(const Trainer& tr, const std::vector<int>& order, size_t b0, size_t b1, int epoch) {
  const data::Dataset& ds = tr.ds;
  const int nobj = int(ds.objects.size());
  std::vector<char> flip(b1 - b0, 0);
  if (tr.opt.mirror > 0)
    for (size_t i = b0; i < b1; ++i) flip[i - b0] = sample_uniform(tr.opt.seed, epoch, i) < tr.opt.mirror;
  Batch b;
  b.x = make_input(ds, order, b0, b1, &flip);
  b.pose = torch::empty({int64_t(b1 - b0), 3});
  float* pt = b.pose.data_ptr<float>();
  for (size_t i = b0; i < b1; ++i) {
    const auto& v = ds.views[order[i]];
    const bool f = flip[i - b0] != 0;
    b.rows.push_back(int64_t(v.object) + (f ? nobj : 0));
    b.cls.push_back(ds.objects[v.object].class_id);
    float* r = pt + 3 * (i - b0);
    if (f) {
      mirror_axis_angle(v.axis_angle, r);
    } else {
      for (int k = 0; k < 3; ++k) r[k] = v.axis_angle[k];
    }
  }
  return b;
}

// One optimiser step on the loss of paper eq. 6; the terms added to *sums.
void train_batch(Trainer& tr, const Batch& b, EpochSums* sums) {
  const NetConfig& cfg = tr.cfg;
  const int d = cfg.shape_dim;
  const auto tgt = (tr.targets.rows.index_select(0, torch::tensor(b.rows)) - tr.targets.mean) / tr.targets.std;
  const auto out = tr.net->forward(b.x);
  const auto shape_out = out.slice(1, 0, d);
  const auto cls_out = out.slice(1, d, d + cfg.num_classes);
  const auto pose_out = out.slice(1, d + cfg.num_classes, cfg.head_outputs());
  // Euclidean loss over the standardised coefficients (weights: FitOptions::shape_loss).
  const auto l_shape = ((shape_out - tgt).pow(2) * tr.shape_w).mean();
  const auto l_cls = torch::nn::functional::cross_entropy(cls_out, torch::tensor(b.cls));
  const auto l_pose = tr.opt.head == Head::kMdn
                          ? mdn_nll(pose_out, b.pose, cfg.components, cfg.var_eps).mean()
                          : (pose_out - b.pose).pow(2).sum(1).mean();
  const auto loss = tr.opt.lambda_p * l_pose + tr.opt.lambda_s * l_shape + tr.opt.lambda_c * l_cls;
  tr.adam.zero_grad();
  loss.backward();
  tr.adam.step();
  sums->loss += loss.item<double>();
  sums->pose += l_pose.item<double>();
  sums->shape += l_shape.item<double>();
  sums->cls += l_cls.item<double>();
  ++sums->batches;
}

}  // namespace

torch::Tensor make_input(const data::Dataset& ds, const std::vector<int>& views, size_t b0, size_t b1,
                         const std::vector<char>* flip) {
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

std::vector<int> epoch_order(const std::vector<int>& pool, uint64_t seed, int epoch, size_t per_epoch) {
  std::vector<int> order = pool;
  std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ull + uint64_t(epoch));
  std::shuffle(order.begin(), order.end(), rng);
  order.resize(per_epoch);
  return order;
}

void set_epoch_lr(const FitOptions& opt, int epoch, torch::optim::Adam& adam) {
  if (opt.lr_final < 0) return;
  const double t = opt.epochs > 1 ? double(epoch) / double(opt.epochs - 1) : 1.0;
  const double lr = opt.lr + (opt.lr_final - opt.lr) * t;
  for (auto& g : adam.param_groups()) static_cast<torch::optim::AdamOptions&>(g.options()).lr(lr);
}

EpochSums train_epoch(Trainer& tr, const std::vector<int>& order, int epoch, Clock::time_point t0) {
  const FitOptions& opt = tr.opt;
  EpochSums sums;
  auto last_print = Clock::now();
  for (size_t b0 = 0; b0 < order.size(); b0 += size_t(opt.batch)) {
    const size_t b1 = std::min(order.size(), b0 + size_t(opt.batch));
    if (b1 - b0 < 2) break;  // BatchNorm needs two samples
    train_batch(tr, make_batch(tr, order, b0, b1, epoch), &sums);
    if (opt.verbose && seconds_since(last_print) > 10) {
      last_print = Clock::now();
      const double el = seconds_since(t0), rate = double(b1) / el;
      const double left = (double(order.size() - b1) + double(opt.epochs - epoch - 1) * order.size()) / rate;
      std::fprintf(stderr, "  epoch %d  %zu/%zu  loss %.4f  %.1f img/s  ETA %.1f min\n", epoch + 1, b1,
                   order.size(), sums.loss / sums.batches, rate, left / 60);
    }
  }
  return sums;
}

}  // namespace hbeo::learn::fit_epoch
