// XNNPACK network for the estimator: one operator per layer, created and set
// up once at init inside the estimator's arena, bound to fixed buffers, so a
// forward pass is a run of each operator with no allocation. A speed backend
// held to a tolerance against the reference (DESIGN.md), never golden.
#include <cstddef>
#include <cstdint>
#include <new>

#include "hbeo/kernels/xnn_backend.h"
#include "runtime_internal.h"

namespace hbeo::detail {
namespace k = hbeo::kernels;

namespace {

constexpr std::size_t kAlign = 64;
std::size_t up(std::size_t x, std::size_t a = kAlign) { return (x + a - 1) / a * a; }

struct XnnNet {
  k::XnnArena arena;
  int n;
  k::XnnOp ops[kMaxLayers];
};

k::XnnLayer to_xnn(const LayerDesc& l) {
  k::XnnLayer x;
  if (l.kind == LayerKind::kConv) {
    x.kind = k::XnnOpKind::kConv2d;
    x.conv = k::Conv2dShape{l.in_h, l.in_w, l.in_c, l.out_c, l.kernel, l.stride, l.pad};
  } else {
    x.kind = k::XnnOpKind::kFullyConnected;
    x.fc_in = l.in_c;
    x.fc_out = l.out_c;
  }
  x.weight = l.weight;
  x.bias = l.bias;
  x.act = l.act;
  return x;
}

// Bound on XNNPACK's own allocations for one layer: packed weights with the
// output channels rounded up to the widest tile (32), the conv indirection
// buffer (one pointer per output pixel and tap, pixels rounded up to 16), a
// zero buffer, and the operator object itself.
std::size_t layer_bound(const LayerDesc& l) {
  std::size_t oc = up(std::size_t(l.out_c), 32);
  std::size_t taps = l.kind == LayerKind::kConv ? std::size_t(l.kernel) * l.kernel : 1;
  std::size_t ic = std::size_t(l.in_c);
  std::size_t packed = oc * (taps * ic + 1) * sizeof(float) + 4 * kAlign;
  std::size_t indir = 0;
  if (l.kind == LayerKind::kConv)
    indir = up(std::size_t(l.out_h) * l.out_w, 16) * taps * sizeof(void*) + ic * sizeof(float) + 4 * kAlign;
  return up(packed) + up(indir) + 32768;
}

std::size_t scratch_floats(const ModelDesc& m) {
  std::size_t s = 0;
  for (int i = 0; i < m.n_layers; ++i) {
    std::size_t f = k::xnn_layer_scratch_floats(to_xnn(m.layers[i]));
    if (f > s) s = f;
  }
  return s;
}

}  // namespace

std::size_t xnn_net_bytes(const ModelDesc& m) {
  std::size_t b = up(sizeof(XnnNet)) + up(scratch_floats(m) * sizeof(float));
  for (int i = 0; i < m.n_layers; ++i) b += layer_bound(m.layers[i]);
  return b;
}

Status xnn_net_init(void* mem, std::size_t bytes, const ModelDesc& m,
                    const float* input, float* const* outs, void** net_out,
                    std::size_t* used) {
  *net_out = nullptr;
  if (bytes < xnn_net_bytes(m)) return Status::kScratchTooSmall;
  Status s = k::xnn_backend_init();
  if (!ok(s)) return s;
  uint8_t* base = static_cast<uint8_t*>(mem);
  XnnNet* net = new (base) XnnNet();
  std::size_t sf = scratch_floats(m);
  float* scratch = reinterpret_cast<float*>(base + up(sizeof(XnnNet)));
  std::size_t head_bytes = up(sizeof(XnnNet)) + up(sf * sizeof(float));
  k::xnn_arena_init(&net->arena, base + head_bytes, bytes - head_bytes);
  net->n = 0;
  const float* in = input;
  for (int i = 0; i < m.n_layers; ++i) {
    k::XnnLayer xl = to_xnn(m.layers[i]);
    s = k::xnn_op_create(&net->arena, xl, scratch, sf, &net->ops[i]);
    if (!ok(s)) {
      xnn_net_release(net);
      return s;
    }
    net->n = i + 1;
    float* out = outs[i];
    s = k::xnn_op_setup(&net->ops[i], in, out);
    if (!ok(s)) {
      xnn_net_release(net);
      return s;
    }
    in = out;
  }
  if (used) *used = head_bytes + k::xnn_arena_used_bytes(net->arena);
  *net_out = net;
  return Status::kOk;
}

Status xnn_net_run(void* p) {
  XnnNet* net = static_cast<XnnNet*>(p);
  for (int i = 0; i < net->n; ++i) {
    Status s = k::xnn_op_run(&net->ops[i]);
    if (!ok(s)) return s;
  }
  return Status::kOk;
}

void xnn_net_release(void* p) {
  if (p == nullptr) return;
  XnnNet* net = static_cast<XnnNet*>(p);
  for (int i = 0; i < net->n; ++i) k::xnn_op_destroy(&net->ops[i]);
  net->n = 0;
}

}  // namespace hbeo::detail
