#include "net.h"

#include <cmath>

namespace hbeo::learn {

const char* head_name(Head h) { return h == Head::kMdn ? "mdn" : "regression"; }

bool parse_head(const std::string& s, Head* h) {
  if (s == "mdn") *h = Head::kMdn;
  else if (s == "regression") *h = Head::kRegression;
  else return false;
  return true;
}

int NetConfig::out_hw() const {
  int hw = input;
  for (int s : strides) hw = (hw + 2 - 3) / s + 1;
  return hw;
}

int64_t NetConfig::macs() const {
  int64_t m = 0;
  int hw = input, cin = 1;
  for (size_t i = 0; i < channels.size(); ++i) {
    hw = (hw + 2 - 3) / strides[i] + 1;
    m += int64_t(hw) * hw * 9 * cin * channels[i];
    cin = channels[i];
  }
  return m + int64_t(flat()) * fc + int64_t(fc) * head_outputs();
}

int64_t NetConfig::params() const {
  int64_t p = 0;
  int cin = 1;
  for (int c : channels) {
    p += 9 * cin * c + c;
    cin = c;
  }
  return p + int64_t(flat()) * fc + fc + int64_t(fc) * head_outputs() + head_outputs();
}

HbeoNetImpl::HbeoNetImpl(const NetConfig& c) : cfg(c) {
  int cin = 1;
  for (size_t i = 0; i < cfg.channels.size(); ++i) {
    // No conv bias: BatchNorm's shift takes its place and is folded at export.
    convs.push_back(register_module(
        "conv" + std::to_string(i),
        torch::nn::Conv2d(torch::nn::Conv2dOptions(cin, cfg.channels[i], 3)
                              .stride(cfg.strides[i]).padding(1).bias(false))));
    bns.push_back(register_module("bn" + std::to_string(i),
                                  torch::nn::BatchNorm2d(cfg.channels[i])));
    cin = cfg.channels[i];
  }
  fc1 = register_module("fc1", torch::nn::Linear(cfg.flat(), cfg.fc));
  fc2 = register_module("fc2", torch::nn::Linear(cfg.fc, cfg.head_outputs()));
}

torch::Tensor HbeoNetImpl::forward(torch::Tensor x) {
  for (size_t i = 0; i < convs.size(); ++i) x = torch::relu(bns[i](convs[i](x)));
  x = torch::relu(fc1(x.flatten(1)));  // NCHW flatten; export permutes to NHWC
  return fc2(x);
}

torch::Tensor mdn_variance(const torch::Tensor& z, float var_eps) {
  // Continuous reading of the paper's translated ELU (DESIGN.md).
  return torch::elu(z) + (1.0f + var_eps);
}

torch::Tensor mdn_nll(const torch::Tensor& pose, const torch::Tensor& y, int K, float var_eps) {
  const int64_t B = pose.size(0);
  const auto logits = pose.slice(1, 0, K);
  const auto mu = pose.slice(1, K, 4 * K).reshape({B, K, 3});
  const auto var = mdn_variance(pose.slice(1, 4 * K, 7 * K).reshape({B, K, 3}), var_eps);
  const auto d = y.unsqueeze(1) - mu;
  // log N(y | mu_k, diag var_k), eq. 5 with k = 3.
  const auto log_n = -0.5 * (d * d / var + torch::log(var) + std::log(2.0 * M_PI)).sum(2);
  return -torch::logsumexp(torch::log_softmax(logits, 1) + log_n, 1);
}

torch::Tensor mdn_best_mean(const torch::Tensor& pose, int K) {
  const int64_t B = pose.size(0);
  const auto best = pose.slice(1, 0, K).argmax(1);
  const auto mu = pose.slice(1, K, 4 * K).reshape({B, K, 3});
  return mu.gather(1, best.view({B, 1, 1}).expand({B, 1, 3})).squeeze(1);
}

void axis_angle_to_matrix(const double r[3], double R[9]) {
  const double th = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
  double k[3] = {0, 0, 0};
  if (th > 1e-12) for (int i = 0; i < 3; ++i) k[i] = r[i] / th;
  const double c = std::cos(th), s = std::sin(th), v = 1 - c;
  R[0] = c + k[0] * k[0] * v;        R[1] = k[0] * k[1] * v - k[2] * s; R[2] = k[0] * k[2] * v + k[1] * s;
  R[3] = k[1] * k[0] * v + k[2] * s; R[4] = c + k[1] * k[1] * v;        R[5] = k[1] * k[2] * v - k[0] * s;
  R[6] = k[2] * k[0] * v - k[1] * s; R[7] = k[2] * k[1] * v + k[0] * s; R[8] = c + k[2] * k[2] * v;
}

double geodesic_deg(const float* r1, const float* r2) {
  const double a[3] = {r1[0], r1[1], r1[2]}, b[3] = {r2[0], r2[1], r2[2]};
  double A[9], B[9];
  axis_angle_to_matrix(a, A);
  axis_angle_to_matrix(b, B);
  double tr = 0;  // tr(A^T B)
  for (int i = 0; i < 9; ++i) tr += A[i] * B[i];
  const double c = std::max(-1.0, std::min(1.0, (tr - 1) / 2));
  return std::acos(c) * 180.0 / M_PI;
}

}  // namespace hbeo::learn
