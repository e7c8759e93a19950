#include "hbw.h"

#include <cstring>
#include <sstream>

namespace hbeo::learn {

namespace {

void add_f32(HbwFile* f, const std::string& name, const torch::Tensor& t) {
  const torch::Tensor c = t.detach().to(torch::kFloat32).contiguous();
  std::vector<uint32_t> shape;
  for (int64_t i = 0; i < c.dim(); ++i) shape.push_back(uint32_t(c.size(i)));
  f->add_f32(name, shape, c.data_ptr<float>());
}


}  // namespace

torch::Tensor f32_tensor(const codegen::Tensor& t) {
  std::vector<int64_t> shape(t.shape, t.shape + t.ndim);
  return torch::from_blob(const_cast<uint8_t*>(t.data.data()), shape, torch::kFloat32).clone();
}

std::map<std::string, std::string> layer_fields(const std::string& s, std::string* kind) {
  std::istringstream is(s);
  is >> *kind;
  std::map<std::string, std::string> out;
  std::string tok;
  while (is >> tok) {
    const auto eq = tok.find('=');
    if (eq != std::string::npos) out[tok.substr(0, eq)] = tok.substr(eq + 1);
  }
  return out;
}

HbwFile export_hbw(HbeoNet& net, const Subspace& sub, const ExportInfo& info) {
  torch::NoGradGuard ng;
  const NetConfig& c = net->cfg;
  HbwFile f;
  auto kv = [&](const std::string& k, const std::string& v) { f.meta.emplace_back(k, v); };
  std::string classes;
  for (size_t i = 0; i < info.classes.size(); ++i) classes += (i ? "," : "") + info.classes[i];
  std::ostringstream ss;
  kv("format", "hbeo-weights");
  kv("head", head_name(c.head));
  kv("classes", classes);
  if (!info.pose_classes.empty()) {
    std::string pc;
    for (size_t i = 0; i < info.pose_classes.size(); ++i) pc += (i ? "," : "") + info.pose_classes[i];
    kv("pose_classes", pc);
  }
  kv("input", std::to_string(c.input));
  auto fstr = [](double v) { std::ostringstream o; o.precision(9); o << v; return o.str(); };
  kv("adapter.margin", fstr(info.adapter_margin));
  kv("adapter.background", fstr(info.adapter_background));
  kv("grid", std::to_string(sub.grid));
  kv("shape_dim", std::to_string(c.shape_dim));
  {
    std::ostringstream t;  // a float: 7 digits give it back exactly as written
    t.precision(7);
    t << info.shape_threshold;
    kv("shape_threshold", t.str());
  }
  if (c.head == Head::kMdn) {
    kv("mdn.components", std::to_string(c.components));
    kv("mdn.var_eps", fstr(c.var_eps));
  }
  const size_t L = c.channels.size();
  kv("layers", std::to_string(L + 2));
  int cin = 1;
  for (size_t i = 0; i < L; ++i) {
    kv("layer." + std::to_string(i), "conv k=3 s=" + std::to_string(c.strides[i]) +
                                         " p=1 cin=" + std::to_string(cin) +
                                         " cout=" + std::to_string(c.channels[i]) + " act=relu");
    cin = c.channels[i];
    // BatchNorm (eval) folded: y = gamma (conv - mean) / sqrt(var + eps) + beta.
    auto& bn = net->bns[i];
    const auto scale = bn->weight / torch::sqrt(bn->running_var + bn->options.eps());
    const auto w = net->convs[i]->weight * scale.view({-1, 1, 1, 1});
    const auto bias = bn->bias - bn->running_mean * scale;
    add_f32(&f, "layer." + std::to_string(i) + ".weight", w.permute({2, 3, 1, 0}));
    add_f32(&f, "layer." + std::to_string(i) + ".bias", bias);
  }
  kv("layer." + std::to_string(L), "fc in=" + std::to_string(c.flat()) + " out=" +
                                       std::to_string(c.fc) + " act=relu");
  kv("layer." + std::to_string(L + 1), "fc in=" + std::to_string(c.fc) + " out=" +
                                           std::to_string(c.head_outputs()) + " act=none");
  {
    // First fc: libtorch flattens NCHW (c, h, w); the runtime flattens NHWC.
    const int hw = c.out_hw();
    const auto w = net->fc1->weight.view({c.fc, c.channels.back(), hw, hw})
                       .permute({0, 2, 3, 1}).reshape({c.fc, c.flat()});
    add_f32(&f, "layer." + std::to_string(L) + ".weight", w.t());
    add_f32(&f, "layer." + std::to_string(L) + ".bias", net->fc1->bias);
  }
  {
    // Head: undo the shape-target standardisation so the file predicts
    // coefficients in basis units (o' = std * t + mean).
    auto w = net->fc2->weight.clone();
    auto b = net->fc2->bias.clone();
    for (int j = 0; j < c.shape_dim && j < int(info.target_std.size()); ++j) {
      w[j] *= info.target_std[j];
      b[j] = b[j] * info.target_std[j] + info.target_mean[j];
    }
    add_f32(&f, "layer." + std::to_string(L + 1) + ".weight", w.t());
    add_f32(&f, "layer." + std::to_string(L + 1) + ".bias", b);
  }
  {
    f.add_s8("subspace.basis", {uint32_t(sub.dim), uint32_t(sub.n_voxels())},
             sub.q_basis.data());
    add_f32(&f, "subspace.scale",
            torch::from_blob(const_cast<float*>(sub.q_scale.data()),
                             {int64_t(sub.q_scale.size())}, torch::kFloat32));
  }
  for (const auto& p : info.provenance) kv(p.first, p.second);
  return f;
}

bool HbwModule::load(const HbwFile& f, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  layers_.clear();
  const std::string* in = f.get("input");
  const std::string* nl = f.get("layers");
  if (!in || !nl) return fail("missing input/layers");
  input = std::stoi(*in);
  const int n = std::stoi(*nl);
  for (int i = 0; i < n; ++i) {
    const std::string* desc = f.get("layer." + std::to_string(i));
    const codegen::Tensor* w = f.find("layer." + std::to_string(i) + ".weight");
    const codegen::Tensor* b = f.find("layer." + std::to_string(i) + ".bias");
    if (!desc || !w || !b || w->dtype != codegen::DType::kF32 || b->dtype != codegen::DType::kF32) return fail("layer " + std::to_string(i) + " incomplete");
    std::string kind;
    auto fields = layer_fields(*desc, &kind);
    Layer l;
    l.relu = fields["act"] == "relu";
    l.b = f32_tensor(*b).reshape({-1});
    if (kind == "conv") {
      l.conv = true;
      l.stride = std::stoi(fields["s"]);
      l.pad = std::stoi(fields["p"]);
      l.w = f32_tensor(*w).permute({3, 2, 0, 1}).contiguous();  // HWIO -> OIHW
    } else if (kind == "fc") {
      l.w = f32_tensor(*w).reshape({std::stoi(fields["in"]), std::stoi(fields["out"])}).t().contiguous();
    } else {
      return fail("unknown layer kind " + kind);
    }
    layers_.push_back(std::move(l));
  }
  return true;
}

torch::Tensor HbwModule::forward(const torch::Tensor& x0) const {
  torch::NoGradGuard ng;
  torch::Tensor x = x0;
  bool flat = false;
  for (const auto& l : layers_) {
    if (l.conv) {
      x = torch::conv2d(x, l.w, l.b, l.stride, l.pad);
    } else {
      if (!flat) x = x.permute({0, 2, 3, 1}).reshape({x.size(0), -1});  // NHWC order
      flat = true;
      x = torch::addmm(l.b, x, l.w.t());
    }
    if (l.relu) x = torch::relu(x);
  }
  return x;
}

std::vector<float> HbwModule::forward(const float* crop) const {
  const auto x = torch::from_blob(const_cast<float*>(crop), {1, 1, input, input}, torch::kFloat32);
  const auto y = forward(x).contiguous();
  return std::vector<float>(y.data_ptr<float>(), y.data_ptr<float>() + y.numel());
}

}  // namespace hbeo::learn
