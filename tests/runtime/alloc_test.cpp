// No heap after init: malloc and friends are interposed and counted while
// 1000+ estimates run (both backends where available).
#include <catch2/catch.hpp>

#include <cstddef>
#include <cstdlib>

#include "codegen.h"
#include "runtime_test_util.h"

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);
}

namespace {
volatile bool g_counting = false;
volatile long g_calls = 0;
inline void count() {
  if (g_counting) g_calls = g_calls + 1;
}
}  // namespace

// operator new/delete of libstdc++ go through these too.
extern "C" void* malloc(std::size_t n) {
  count();
  return __libc_malloc(n);
}
extern "C" void* calloc(std::size_t a, std::size_t b) {
  count();
  return __libc_calloc(a, b);
}
extern "C" void* realloc(void* p, std::size_t n) {
  count();
  return __libc_realloc(p, n);
}
extern "C" void free(void* p) {
  if (p != nullptr) count();
  __libc_free(p);
}
extern "C" void* memalign(std::size_t a, std::size_t n) {
  count();
  return __libc_memalign(a, n);
}
extern "C" void* aligned_alloc(std::size_t a, std::size_t n) {
  count();
  return __libc_memalign(a, n);
}
extern "C" int posix_memalign(void** out, std::size_t a, std::size_t n) {
  count();
  *out = __libc_memalign(a, n);
  return *out ? 0 : 12;
}
void* operator new(std::size_t n) {
  count();
  void* p = __libc_malloc(n ? n : 1);
  if (!p) std::abort();
  return p;
}
void operator delete(void* p) noexcept {
  if (p != nullptr) count();
  __libc_free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  if (p != nullptr) count();
  __libc_free(p);
}

using namespace rt_test;

namespace {

// A tiny model of the same kind (16x16 crop, 8^3 grid): the same code paths
// at a cost that lets 1000 estimates run under qemu too.
const hbeo::ModelDesc& tiny_model() {
  static hbeo::codegen::LoadedModel lm;
  static bool loaded = false;
  if (!loaded) {
    hbeo::codegen::RandomModelOptions o;
    o.input = 16;
    o.grid = 8;
    o.shape_dim = 4;
    o.conv_channels = {4, 8};
    o.conv_strides = {2, 2};
    o.fc_hidden = 16;
    std::string err;
    REQUIRE(hbeo::codegen::load_model(hbeo::codegen::make_random_model(o), "tiny", &lm, &err));
    loaded = true;
  }
  return lm.desc;
}

long count_calls(const hbeo::ModelDesc& m, hbeo::Backend backend, int estimates, int budget,
                 bool mirror_tta = false) {
  std::size_t bytes = hbeo::arena_bytes(m, backend);
  REQUIRE(bytes > 0);
  Arena a(bytes);
  hbeo::Options o = hbeo::Options::paper();
  o.backend = backend;
  o.mirror_tta = mirror_tta;
  hbeo::Estimator est;  // after the arena: destroyed first, while its arena lives
  REQUIRE(est.init(a.base, a.size, &m, o) == hbeo::Status::kOk);
  Frame frames[4];
  for (int i = 0; i < 4; ++i) REQUIRE(load_frame(kFrameNames[i], &frames[i]));
  hbeo::View views[4];
  for (int i = 0; i < 4; ++i) views[i] = frames[i].view();
  Synthetic bad(40, 30, 5, 5, 5, 5);
  hbeo::View bad_view = bad.view();
  hbeo::Result r;
  long failures = 0;
  g_calls = 0;
  g_counting = true;
  for (int i = 0; i < estimates; ++i) {
    hbeo::Budget b;
    b.steps = budget;
    if (est.estimate(views[i % 4], b, uint64_t(i), &r) != hbeo::Status::kOk) ++failures;
    // Error paths allocate nothing either.
    if (i % 50 == 0 && est.estimate(bad_view, b, 1, &r) == hbeo::Status::kOk) ++failures;
  }
  g_counting = false;
  CHECK(failures == 0);
  return g_calls;
}

}  // namespace

TEST_CASE("the interposer sees allocations") {
  g_calls = 0;
  g_counting = true;
  void* volatile p = std::malloc(32);
  std::free(p);
  int* volatile q = new int(3);
  delete q;
  g_counting = false;
  CHECK(g_calls == 4);
}

TEST_CASE("zero heap calls over 1000 estimates, reference backend") {
  CHECK(count_calls(tiny_model(), hbeo::Backend::kReference, 1000, 3) == 0);
  CHECK(count_calls(model::kModel, hbeo::Backend::kReference, 40, 3) == 0);
  // The test-time mirror's second pass reuses the same arena.
  CHECK(count_calls(tiny_model(), hbeo::Backend::kReference, 200, 3, true) == 0);
  CHECK(count_calls(model::kModel, hbeo::Backend::kReference, 20, 3, true) == 0);
}

TEST_CASE("zero heap calls over 1000 estimates, XNNPACK backend") {
#if defined(HBEO_TEST_HAVE_XNNPACK)
  // The build has XNNPACK: the backend must be there, not skipped.
  REQUIRE(hbeo::arena_bytes(model::kModel, hbeo::Backend::kXnnpack) != 0);
#endif
  if (hbeo::arena_bytes(model::kModel, hbeo::Backend::kXnnpack) == 0) {
    WARN("built without XNNPACK");
    return;
  }
  CHECK(count_calls(tiny_model(), hbeo::Backend::kXnnpack, 1000, 3) == 0);
  CHECK(count_calls(model::kModel, hbeo::Backend::kXnnpack, 40, 3) == 0);
  CHECK(count_calls(model::kModel, hbeo::Backend::kXnnpack, 20, 3, true) == 0);
}
