// XNNPACK backend (xnn_backend.h): arena-routed allocator plus thin
// create / setup / run wrappers for conv2d NHWC f32 and fully connected f32.
#include "hbeo/kernels/xnn_backend.h"

#include <xnnpack.h>

#include <cstring>

namespace hbeo::kernels {
namespace {

// XNNPACK keeps the allocator of its first xnn_initialize for the whole
// process, so its context is this slot, re-pointed at the current arena.
XnnArena* g_bound = nullptr;

// Each block carries its size just below it, for reallocate's copy.
constexpr size_t kHeader = 16;
constexpr size_t kMinAlign = 16;

void* arena_alloc(XnnArena* a, size_t align, size_t size) {
  if (a == nullptr || a->base == nullptr) return nullptr;
  if (align < kMinAlign) align = kMinAlign;
  if ((align & (align - 1)) != 0) return nullptr;
  const uintptr_t base = reinterpret_cast<uintptr_t>(a->base);
  const uintptr_t lo = base + a->used + kHeader;
  const uintptr_t p = (lo + align - 1) & ~(uintptr_t{align} - 1);
  const uintptr_t end = base + a->capacity;
  if (p < lo || p > end || size > end - p) {
    a->failures += 1;
    return nullptr;
  }
  std::memcpy(reinterpret_cast<void*>(p - kHeader), &size, sizeof(size));
  a->used = static_cast<size_t>(p + size - base);
  a->calls += 1;
  return reinterpret_cast<void*>(p);
}

size_t block_size(const void* p) {
  size_t n;
  std::memcpy(&n, static_cast<const uint8_t*>(p) - kHeader, sizeof(n));
  return n;
}

XnnArena* bound(void* context) { return *static_cast<XnnArena**>(context); }

void* hook_allocate(void* context, size_t size) {
  return arena_alloc(bound(context), kMinAlign, size);
}

void* hook_reallocate(void* context, void* pointer, size_t size) {
  void* q = arena_alloc(bound(context), kMinAlign, size);
  if (q != nullptr && pointer != nullptr) {
    const size_t old = block_size(pointer);
    std::memcpy(q, pointer, old < size ? old : size);
  }
  return q;  // on failure the old block stays valid, as XNNPACK requires
}

void hook_deallocate(void*, void*) {}  // bump arena: reclaimed by reset

void* hook_aligned_allocate(void* context, size_t alignment, size_t size) {
  return arena_alloc(bound(context), alignment, size);
}

void hook_aligned_deallocate(void*, void*) {}

const xnn_allocator kAllocator = {
    &g_bound, hook_allocate, hook_reallocate, hook_deallocate,
    hook_aligned_allocate, hook_aligned_deallocate};

bool g_initialised = false;


}  // namespace

void xnn_arena_init(XnnArena* a, void* mem, size_t bytes) {
  if (a == nullptr) return;
  a->base = static_cast<uint8_t*>(mem);
  a->capacity = mem != nullptr ? bytes : 0;
  xnn_arena_reset(a);
}

void xnn_arena_reset(XnnArena* a) {
  if (a == nullptr) return;
  a->used = 0;
  a->calls = 0;
  a->failures = 0;
}

void xnn_bind_arena(XnnArena* a) { g_bound = a; }

Status xnn_backend_init() {
  if (g_initialised) return Status::kOk;
  if (xnn_initialize(&kAllocator) != xnn_status_success) {
    return Status::kBackendError;
  }
  // Check the routing: a tiny operator must land in a probe arena.
  alignas(64) static uint8_t probe_mem[4096];
  XnnArena probe;
  xnn_arena_init(&probe, probe_mem, sizeof(probe_mem));
  XnnArena* prev = g_bound;
  g_bound = &probe;
  const float w[1] = {1.0f};
  xnn_operator_t op = nullptr;
  const xnn_status st = xnn_create_fully_connected_nc_f32(
      1, 1, 1, 1, w, nullptr, -__builtin_inff(), __builtin_inff(), 0, &op);
  if (op != nullptr) xnn_delete_operator(op);
  g_bound = prev;
  if (st != xnn_status_success || probe.calls == 0) return Status::kBackendError;
  g_initialised = true;
  return Status::kOk;
}

size_t xnn_layer_input_floats(const XnnLayer& l) {
  if (l.kind == XnnOpKind::kConv2d) {
    return static_cast<size_t>(l.conv.in_h) * l.conv.in_w * l.conv.in_c;
  }
  return static_cast<size_t>(l.fc_in);
}

size_t xnn_layer_output_floats(const XnnLayer& l) {
  if (l.kind == XnnOpKind::kConv2d) {
    return static_cast<size_t>(l.conv.out_h()) * l.conv.out_w() * l.conv.out_c;
  }
  return static_cast<size_t>(l.fc_out);
}

size_t xnn_layer_scratch_floats(const XnnLayer& l) {
  if (l.kind != XnnOpKind::kConv2d) return 0;
  return static_cast<size_t>(l.conv.kernel) * l.conv.kernel * l.conv.in_c *
         l.conv.out_c;
}

Status xnn_op_create(XnnArena* arena, const XnnLayer& layer, float* scratch,
                     size_t scratch_floats, XnnOp* op) {
  if (op == nullptr || arena == nullptr || layer.weight == nullptr) {
    return Status::kInvalidArgument;
  }
  if (!g_initialised) return Status::kNotReady;
  const float lo = layer.act == Act::kRelu ? 0.0f : -__builtin_inff();
  const float hi = __builtin_inff();
  xnn_operator_t h = nullptr;
  xnn_bind_arena(arena);
  const uint32_t before_fail = arena->failures;
  xnn_status st;
  if (layer.kind == XnnOpKind::kConv2d) {
    const Conv2dShape& s = layer.conv;
    const Status v = conv2d_f32_validate(s);
    if (!ok(v)) return v;
    const size_t need = xnn_layer_scratch_floats(layer);
    if (scratch == nullptr || scratch_floats < need) return Status::kScratchTooSmall;
    // HWIO (ours) -> OHWI (XNNPACK's kernel layout).
    const int k = s.kernel;
    for (int ky = 0; ky < k; ++ky) {
      for (int kx = 0; kx < k; ++kx) {
        for (int ci = 0; ci < s.in_c; ++ci) {
          const float* src = layer.weight +
              (static_cast<size_t>(ky * k + kx) * s.in_c + ci) * s.out_c;
          for (int co = 0; co < s.out_c; ++co) {
            scratch[((static_cast<size_t>(co) * k + ky) * k + kx) * s.in_c + ci] = src[co];
          }
        }
      }
    }
    const uint32_t p = static_cast<uint32_t>(s.pad);
    st = xnn_create_convolution2d_nhwc_f32(
        p, p, p, p, static_cast<uint32_t>(k), static_cast<uint32_t>(k),
        static_cast<uint32_t>(s.stride), static_cast<uint32_t>(s.stride), 1, 1,
        1, static_cast<size_t>(s.in_c), static_cast<size_t>(s.out_c),
        static_cast<size_t>(s.in_c), static_cast<size_t>(s.out_c), scratch,
        layer.bias, lo, hi, 0, &h);
  } else if (layer.kind == XnnOpKind::kFullyConnected) {
    const Status v = fc_f32_validate(layer.fc_in, layer.fc_out);
    if (!ok(v)) return v;
    const size_t in = static_cast<size_t>(layer.fc_in);
    const size_t out = static_cast<size_t>(layer.fc_out);
    st = xnn_create_fully_connected_nc_f32(in, out, in, out, layer.weight,
                                           layer.bias, lo, hi,
                                           XNN_FLAG_TRANSPOSE_WEIGHTS, &h);
  } else {
    return Status::kInvalidArgument;
  }
  if (st != xnn_status_success || h == nullptr) {
    if (h != nullptr) xnn_delete_operator(h);
    return arena->failures != before_fail ? Status::kScratchTooSmall
                                          : Status::kBackendError;
  }
  op->handle = h;
  op->arena = arena;
  op->layer = layer;
  op->ready = false;
  return Status::kOk;
}

Status xnn_op_setup(XnnOp* op, const float* in, float* out) {
  if (op == nullptr || op->handle == nullptr) return Status::kNotReady;
  if (in == nullptr || out == nullptr) return Status::kInvalidArgument;
  xnn_bind_arena(op->arena);
  const uint32_t before_fail = op->arena->failures;
  xnn_status st;
  if (op->layer.kind == XnnOpKind::kConv2d) {
    st = xnn_setup_convolution2d_nhwc_f32(
        op->handle, 1, static_cast<size_t>(op->layer.conv.in_h),
        static_cast<size_t>(op->layer.conv.in_w), in, out, nullptr);
  } else {
    st = xnn_setup_fully_connected_nc_f32(op->handle, 1, in, out, nullptr);
  }
  op->ready = st == xnn_status_success;
  if (op->ready) return Status::kOk;
  return op->arena->failures != before_fail ? Status::kScratchTooSmall
                                            : Status::kBackendError;
}

Status xnn_op_run(XnnOp* op) {
  if (op == nullptr || op->handle == nullptr || !op->ready) return Status::kNotReady;
  xnn_bind_arena(op->arena);
  return xnn_run_operator(op->handle, nullptr) == xnn_status_success
             ? Status::kOk
             : Status::kBackendError;
}

void xnn_op_destroy(XnnOp* op) {
  if (op == nullptr || op->handle == nullptr) return;
  xnn_bind_arena(op->arena);
  xnn_delete_operator(op->handle);
  op->handle = nullptr;
  op->ready = false;
}

}  // namespace hbeo::kernels
