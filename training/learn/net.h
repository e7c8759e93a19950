// The default network hbeo-cnn-v1 (docs/weights-format.md) in libtorch, its
// heads and losses: shape coefficients (linear), class (softmax), pose as a
// 5-component diagonal MDN (paper eq. 3, 5) or as the HBEO axis-angle
// regression. Host only.
#pragma once
#include <torch/torch.h>

#include <string>
#include <vector>

namespace hbeo::learn {

enum class Head { kMdn, kRegression };
const char* head_name(Head h);
bool parse_head(const std::string& s, Head* h);

struct NetConfig {
  std::vector<int> channels{16, 32, 64, 128, 64};
  std::vector<int> strides{1, 2, 2, 2, 2};
  int fc = 256;
  int input = 64;
  int shape_dim = 64;
  int num_classes = 4;
  Head head = Head::kMdn;
  int components = 5;      // K
  float var_eps = 1e-4f;   // translated ELU: var = ELU(z) + 1 + eps
  int out_hw() const;      // spatial edge after the last conv
  int flat() const { return out_hw() * out_hw() * channels.back(); }
  int pose_outputs() const { return head == Head::kMdn ? components * 7 : 3; }
  int head_outputs() const { return shape_dim + num_classes + pose_outputs(); }
  int64_t macs() const;
  int64_t params() const;  // deployed parameters (BatchNorm folded)
};

struct HbeoNetImpl : torch::nn::Module {
  explicit HbeoNetImpl(const NetConfig& cfg);
  torch::Tensor forward(torch::Tensor x);  // [B,1,H,W] -> [B, head_outputs]
  NetConfig cfg;
  std::vector<torch::nn::Conv2d> convs;
  std::vector<torch::nn::BatchNorm2d> bns;
  torch::nn::Linear fc1{nullptr}, fc2{nullptr};
};
TORCH_MODULE(HbeoNet);

// Pose NLL of paper eq. 5 per sample, diagonal covariances.
// pose: [B, 7K] = [logits K | means K x 3 | variance pre-activations K x 3].
torch::Tensor mdn_nll(const torch::Tensor& pose, const torch::Tensor& y, int K, float var_eps);
torch::Tensor mdn_variance(const torch::Tensor& z, float var_eps);  // ELU(z) + 1 + eps
// Mean of the highest-weight component, [B, 3].
torch::Tensor mdn_best_mean(const torch::Tensor& pose, int K);

// Geodesic angle between two axis-angle rotations, degrees.
double geodesic_deg(const float* r1, const float* r2);
void axis_angle_to_matrix(const double r[3], double R[9]);

}  // namespace hbeo::learn
