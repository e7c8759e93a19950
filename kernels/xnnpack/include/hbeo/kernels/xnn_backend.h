// XNNPACK backend for the network layers (conv2d NHWC f32, fully connected
// f32). A speed backend only: XNNPACK uses FMA and a CPU-dependent sum order,
// so its outputs match the reference (nn.h) within a tolerance, never bit
// for bit (DESIGN.md). Golden values always come from nn.h. Measured on the
// default network (tests/xnnpack): max |xnn - ref| <= 2.7e-7 of the layer's
// largest |output| on x86-64 and aarch64; the test allows 1e-5.
//
// Memory: XNNPACK's allocator is process-global, so its hooks serve whatever
// Arena is bound with xnn_bind_arena(); op_create binds the arena it is given
// and every later call on that op rebinds it. All allocations happen in
// create (packed weights, operator) and setup (indirection buffers); run makes
// none. Arenas are bump allocators: freeing returns nothing until
// xnn_arena_reset(), so build a network once at init and keep it.
//
// Not thread-safe (the bound arena is one global slot): create, set up and
// run operators from one thread. Runs single-threaded (no pthreadpool).
#pragma once
#include <cstddef>
#include <cstdint>

#include "hbeo/kernels/nn.h"
#include "hbeo/kernels/status.h"

struct xnn_operator;  // from <xnnpack.h>; kept out of this header

namespace hbeo::kernels {

// A caller-owned block that serves XNNPACK's allocations.
struct XnnArena {
  uint8_t* base = nullptr;
  size_t capacity = 0;
  size_t used = 0;        // bump offset = bytes used, alignment included
  uint32_t calls = 0;     // successful allocate / reallocate calls
  uint32_t failures = 0;  // requests that did not fit
};

// Points the arena at [mem, mem + bytes) and empties it.
void xnn_arena_init(XnnArena* a, void* mem, size_t bytes);
// Forgets every allocation (only once no operator made in it is used again).
void xnn_arena_reset(XnnArena* a);
inline size_t xnn_arena_used_bytes(const XnnArena& a) { return a.used; }

// Initialises XNNPACK once per process with the arena-routing allocator and
// checks that the routing took (another component may have initialised
// XNNPACK with its own allocator first: kBackendError then). Idempotent.
Status xnn_backend_init();
// The arena later XNNPACK allocations come from; nullptr makes them fail.
void xnn_bind_arena(XnnArena* a);

enum class XnnOpKind : uint8_t { kConv2d = 0, kFullyConnected = 1 };

// One network layer, with the project's weight layouts (nn.h): conv HWIO,
// fc [in][out]. Weights and bias are copied (packed) at create.
struct XnnLayer {
  XnnOpKind kind = XnnOpKind::kConv2d;
  Conv2dShape conv{};     // kConv2d
  int fc_in = 0;          // kFullyConnected
  int fc_out = 0;
  const float* weight = nullptr;
  const float* bias = nullptr;  // may be null
  Act act = Act::kNone;
};

// Floats the layer reads and writes (input, output elements).
size_t xnn_layer_input_floats(const XnnLayer& l);
size_t xnn_layer_output_floats(const XnnLayer& l);
// Floats of caller scratch op_create needs (conv: the OHWI copy of the
// weights XNNPACK expects; fc: 0, it takes [in][out] with a transpose flag).
size_t xnn_layer_scratch_floats(const XnnLayer& l);

struct XnnOp {
  xnn_operator* handle = nullptr;
  XnnArena* arena = nullptr;
  XnnLayer layer{};
  bool ready = false;  // set up with buffers
};

// Creates the operator in `arena`; scratch may be reused once this returns.
Status xnn_op_create(XnnArena* arena, const XnnLayer& layer, float* scratch,
                     size_t scratch_floats, XnnOp* op);
// Binds the buffers (call again after changing a pointer: XNNPACK keeps the
// old ones otherwise). in and out must not overlap.
Status xnn_op_setup(XnnOp* op, const float* in, float* out);
// Runs the operator on the buffers of the last setup; no allocation.
Status xnn_op_run(XnnOp* op);
// Releases the handle (the bump arena keeps the bytes until reset).
void xnn_op_destroy(XnnOp* op);

}  // namespace hbeo::kernels
