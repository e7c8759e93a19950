#include "import.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include "fit_epoch.h"
#include "fit_state.h"

namespace hbeo::learn {

namespace {

using fit_state::join_ints;
using fit_state::join_strs;
using fit_state::split_str;

int to_int(const std::string* s) {
  if (!s) return -1;
  try {
    return std::stoi(*s);
  } catch (...) {
    return -1;
  }
}


// The network the file describes, checked against the trainer's layout
// (convs 3x3 pad 1 with ReLU, then fc ReLU, then the linear head).
bool net_of(const HbwFile& f, NetConfig* cfg, std::string* why) {
  const int layers = to_int(f.get("layers"));
  cfg->input = to_int(f.get("input"));
  cfg->shape_dim = to_int(f.get("shape_dim"));
  const std::string* head = f.get("head");
  if (layers < 3 || cfg->input < 1 || cfg->shape_dim < 1 || !head || !parse_head(*head, &cfg->head)) {
    *why = "missing or bad layers/input/shape_dim/head";
    return false;
  }
  if (cfg->head == Head::kMdn) {
    cfg->components = to_int(f.get("mdn.components"));
    const std::string* eps = f.get("mdn.var_eps");
    if (cfg->components < 1 || !eps) {
      *why = "missing mdn.components/mdn.var_eps";
      return false;
    }
    cfg->var_eps = std::stof(*eps);
  }
  cfg->channels.clear();
  cfg->strides.clear();
  int cin = 1;
  for (int i = 0; i < layers - 2; ++i) {
    std::string kind;
    const std::string* d = f.get("layer." + std::to_string(i));
    auto fl = layer_fields(d ? *d : "", &kind);
    if (kind != "conv" || fl["k"] != "3" || fl["p"] != "1" || fl["act"] != "relu" ||
        fl["cin"] != std::to_string(cin)) {
      *why = "layer " + std::to_string(i) + " is not a 3x3 pad-1 ReLU conv of the trainer's network";
      return false;
    }
    cfg->strides.push_back(std::stoi(fl["s"]));
    cfg->channels.push_back(cin = std::stoi(fl["cout"]));
  }
  std::string k1, k2;
  const std::string* d1 = f.get("layer." + std::to_string(layers - 2));
  const std::string* d2 = f.get("layer." + std::to_string(layers - 1));
  auto f1 = layer_fields(d1 ? *d1 : "", &k1);
  auto f2 = layer_fields(d2 ? *d2 : "", &k2);
  cfg->fc = std::stoi(f1.count("out") ? f1["out"] : "0");
  if (k1 != "fc" || k2 != "fc" || f1["act"] != "relu" || f2["act"] != "none" ||
      f1["in"] != std::to_string(cfg->flat()) || f2["in"] != std::to_string(cfg->fc)) {
    *why = "the last two layers are not the trainer's fc + head";
    return false;
  }
  const std::string* cl = f.get("classes");
  cfg->num_classes = cl ? int(split_str(*cl).size()) : 0;
  if (f2["out"] != std::to_string(cfg->head_outputs())) {
    *why = "head width does not match shape_dim + classes + pose outputs";
    return false;
  }
  for (int i = 0; i < layers; ++i) {
    const codegen::Tensor* w = f.find("layer." + std::to_string(i) + ".weight");
    const codegen::Tensor* b = f.find("layer." + std::to_string(i) + ".bias");
    if (!w || !b || w->dtype != codegen::DType::kF32 || b->dtype != codegen::DType::kF32) {
      *why = "layer " + std::to_string(i) + " has no f32 weight/bias";
      return false;
    }
  }
  return true;
}

// The file's weights into net: folded convs (no BatchNorm yet), the first
// fc back to NCHW order, the head's shape rows restandardised.
void load_weights(const HbwFile& f, const torch::Tensor& tmean, const torch::Tensor& tstd, HbeoNet& net) {
  torch::NoGradGuard ng;
  const NetConfig& c = net->cfg;
  const size_t L = c.channels.size();
  auto w = [&](size_t i) { return f32_tensor(*f.find("layer." + std::to_string(i) + ".weight")); };
  auto b = [&](size_t i) { return f32_tensor(*f.find("layer." + std::to_string(i) + ".bias")).reshape({-1}); };
  for (size_t i = 0; i < L; ++i) net->convs[i]->weight.copy_(w(i).permute({3, 2, 0, 1}));  // HWIO -> OIHW
  const int hw = c.out_hw();
  net->fc1->weight.copy_(w(L).reshape({c.flat(), c.fc}).t().reshape({c.fc, hw, hw, c.channels.back()})
                             .permute({0, 3, 1, 2}).reshape({c.fc, c.flat()}));
  net->fc1->bias.copy_(b(L));
  auto w2 = w(L + 1).reshape({c.fc, c.head_outputs()}).t().contiguous();
  auto b2 = b(L + 1).clone();
  const int d = c.shape_dim;
  w2.slice(0, 0, d).div_(tstd.view({-1, 1}));
  b2.slice(0, 0, d).sub_(tmean).div_(tstd);
  net->fc2->weight.copy_(w2);
  net->fc2->bias.copy_(b2);
}

// Views of the training objects, evenly strided, at most n.
std::vector<int> calibration_views(const data::Dataset& ds, int n) {
  std::vector<int> train;
  for (size_t i = 0; i < ds.views.size(); ++i)
    if (ds.objects.at(ds.views[i].object).split == data::Split::kTrain) train.push_back(int(i));
  if (int(train.size()) <= n) return train;
  std::vector<int> v;
  for (int k = 0; k < n; ++k) v.push_back(train[size_t(k) * train.size() / size_t(n)]);
  return v;
}

// Sets each BatchNorm from its conv's output statistics over the views,
// layer by layer (layer i's input passes through the layers set before it).
void calibrate_batchnorm(const HbwFile& f, const data::Dataset& ds, const std::vector<int>& views,
                         HbeoNet& net) {
  torch::NoGradGuard ng;
  net->eval();
  const size_t L = net->cfg.channels.size();
  for (size_t i = 0; i < L; ++i) {
    const int64_t C = net->cfg.channels[i];
    torch::Tensor sum = torch::zeros({C}, torch::kFloat64), sq = torch::zeros({C}, torch::kFloat64);
    double count = 0;
    for (size_t b0 = 0; b0 < views.size(); b0 += 128) {
      const size_t b1 = std::min(views.size(), b0 + 128);
      torch::Tensor x = fit_epoch::make_input(ds, views, b0, b1);
      for (size_t j = 0; j < i; ++j) x = torch::relu(net->bns[j](net->convs[j](x)));
      const torch::Tensor y = net->convs[i](x).to(torch::kFloat64);
      sum += y.sum({0, 2, 3});
      sq += (y * y).sum({0, 2, 3});
      count += double(y.size(0) * y.size(2) * y.size(3));
    }
    const torch::Tensor mean = sum / count;
    const torch::Tensor var = (sq / count - mean * mean).clamp_min(0);
    auto& bn = net->bns[i];
    const torch::Tensor bias =
        f32_tensor(*f.find("layer." + std::to_string(i) + ".bias")).reshape({-1}).to(torch::kFloat64);
    bn->running_mean.copy_(mean);
    bn->running_var.copy_(var);
    bn->weight.copy_(torch::sqrt(var + bn->options.eps()));
    bn->bias.copy_(bias + mean);
  }
}

// Head outputs in basis units (the file's own units).
torch::Tensor destandardised(torch::Tensor out, const torch::Tensor& tmean, const torch::Tensor& tstd) {
  const int64_t d = tmean.size(0);
  out = out.clone();
  out.slice(1, 0, d).mul_(tstd).add_(tmean);
  return out;
}

}  // namespace

bool subspace_from_hbw(const HbwFile& f, Subspace* sub, std::string* error) {
  const codegen::Tensor* qb = f.find("subspace.basis");
  const codegen::Tensor* qs = f.find("subspace.scale");
  const int grid = to_int(f.get("grid"));
  const std::string* cl = f.get("classes");
  if (!qb || !qs || qb->dtype != codegen::DType::kS8 || qs->dtype != codegen::DType::kF32 || qb->ndim != 2 ||
      grid < 1 || !cl || qb->shape[1] != uint32_t(grid) * grid * grid || qs->numel() != qb->shape[0]) {
    if (error) *error = "no int8 subspace of grid^3 voxels with one scale per basis vector";
    return false;
  }
  sub->grid = grid;
  sub->dim = int(qb->shape[0]);
  sub->classes = split_str(*cl);
  const size_t n = size_t(sub->n_voxels());
  sub->q_basis.assign(qb->s8(), qb->s8() + size_t(sub->dim) * n);
  sub->q_scale.assign(qs->f32(), qs->f32() + sub->dim);
  sub->basis = sub->dequantised();
  return true;
}

bool import_hbw(const HbwFile& f, const data::Dataset& ds, const ImportOptions& opt, const std::string& dir,
                ImportReport* report, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = "import: " + why;
    return false;
  };
  NetConfig cfg;
  std::string why;
  if (!net_of(f, &cfg, &why)) return fail(why);
  Subspace sub;
  if (!subspace_from_hbw(f, &sub, &why)) return fail(why);
  const std::string* cl = f.get("classes");
  if (split_str(*cl) != ds.classes) return fail("the file's classes differ from the dataset's");
  if (cfg.input != int(ds.crop) || sub.grid != int(ds.grid) || sub.dim != cfg.shape_dim)
    return fail("the file's crop, grid or shape_dim differ from the dataset's");
  const std::string* margin = f.get("adapter.margin");
  const std::string* bg = f.get("adapter.background");
  if (!margin || !bg || std::fabs(std::stof(*margin) - ds.adapter_margin) > 1e-6f ||
      std::fabs(std::stof(*bg) - ds.adapter_background) > 1e-6f)
    return fail("the file's adapter margin/background differ from the dataset's");
  const std::vector<int> views = calibration_views(ds, opt.calib_views);
  if (views.empty()) return fail("the dataset has no training views to calibrate on");

  FitOptions fo;
  fo.head = cfg.head;
  fo.channels = cfg.channels;
  fo.fc = cfg.fc;
  fo.seed = 0;
  fo.epochs = 0;
  fo.command = opt.command;
  fo.dataset_checksum = opt.dataset_checksum;
  const fit_epoch::ShapeTargets t = fit_epoch::shape_targets(ds, sub, fo);

  HbeoNet net(cfg);
  load_weights(f, t.mean, t.std, net);
  calibrate_batchnorm(f, ds, views, net);

  ImportReport rep;
  rep.calib_views = int(views.size());
  HbwModule ref;
  if (!ref.load(f, &why)) return fail(why);
  {
    torch::NoGradGuard ng;
    net->eval();
    for (size_t b0 = 0; b0 < views.size(); b0 += 256) {
      const size_t b1 = std::min(views.size(), b0 + 256);
      const torch::Tensor x = fit_epoch::make_input(ds, views, b0, b1);
      const torch::Tensor want = ref.forward(x);
      const torch::Tensor got = destandardised(net->forward(x), t.mean, t.std);
      rep.max_abs_diff_eval = std::max(rep.max_abs_diff_eval, (got - want).abs().max().item<double>());
      rep.max_abs_output = std::max(rep.max_abs_output, want.abs().max().item<double>());
      if (b0 == 0) {
        // Training mode on this batch, the BatchNorm buffers put back after.
        std::vector<torch::Tensor> kept;
        for (const auto& buf : net->buffers()) kept.push_back(buf.clone());
        net->train();
        const torch::Tensor tr = destandardised(net->forward(x), t.mean, t.std);
        net->eval();
        const auto bufs = net->buffers();
        for (size_t i = 0; i < kept.size(); ++i) bufs[i].copy_(kept[i]);
        rep.max_abs_diff_train = (tr - want).abs().max().item<double>();
      }
    }
  }
  net->train();

  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (!save_subspace(dir + "/subspace.hbs", sub, &why)) return fail(why);
  torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(1e-3));
  fit_state::save_checkpoint(dir, net, adam, t.mean, t.std);
  if (!fit_state::write_state(dir + "/state.txt", fit_state::run_state(ds, fo, cfg, fit_state::InitFrom{}, {}, 0, 0)))
    return fail(dir + "/state.txt: cannot write");
  if (report) *report = rep;
  return true;
}

}  // namespace hbeo::learn
