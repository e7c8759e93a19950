// 64-byte aligned std::vector storage, for host-side buffers that kernels
// read as they read the runtime's: codegen emits alignas(64) constant arrays
// and the estimator's arena is 64-byte aligned, so a tensor loaded from a
// .hbw file (or a benchmark's buffer) gets the same alignment (a 64-byte
// AVX-512 load from a 16-byte aligned heap block crosses a cache line every
// time).
#pragma once
#include <cstddef>
#include <new>
#include <vector>

namespace hbeo::codegen {

template <class T>
struct Aligned64 {
  using value_type = T;
  Aligned64() = default;
  template <class U>
  Aligned64(const Aligned64<U>&) {}
  T* allocate(std::size_t n) {
    return static_cast<T*>(::operator new(n * sizeof(T), std::align_val_t{64}));
  }
  void deallocate(T* p, std::size_t) { ::operator delete(p, std::align_val_t{64}); }
  bool operator==(const Aligned64&) const { return true; }
  bool operator!=(const Aligned64&) const { return false; }
};
template <class T>
using AlignedVector = std::vector<T, Aligned64<T>>;

}  // namespace hbeo::codegen
