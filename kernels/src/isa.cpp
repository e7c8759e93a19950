#include "hbeo/kernels/isa.h"

#include <cstdlib>
#include <cstring>

namespace hbeo::kernels {
namespace {

bool cpu_has(Isa isa) {
  switch (isa) {
    case Isa::kScalar: return true;
#if defined(HBEO_ARCH_X86)
    case Isa::kSse2: return true;  // baseline of x86-64
    case Isa::kAvx2: return __builtin_cpu_supports("avx2");
#endif
#if defined(HBEO_ARCH_ARM)
    case Isa::kNeon: return true;  // baseline of aarch64
#endif
    default: return false;
  }
}

Isa best() {
  if (cpu_has(Isa::kAvx2)) return Isa::kAvx2;
  if (cpu_has(Isa::kNeon)) return Isa::kNeon;
  if (cpu_has(Isa::kSse2)) return Isa::kSse2;
  return Isa::kScalar;
}

Isa initial() {
  const char* env = std::getenv("HBEO_ISA");
  if (env != nullptr) {
    const Isa all[] = {Isa::kScalar, Isa::kSse2, Isa::kAvx2, Isa::kNeon};
    for (Isa i : all) {
      if (std::strcmp(env, isa_name(i)) == 0 && cpu_has(i)) return i;
    }
  }
  return best();
}

Isa& active_slot() {
  static Isa active = initial();
  return active;
}

}  // namespace

bool isa_available(Isa isa) { return cpu_has(isa); }
Isa isa_active() { return active_slot(); }

bool isa_force(Isa isa) {
  if (!cpu_has(isa)) return false;
  active_slot() = isa;
  return true;
}

const char* isa_name(Isa isa) {
  switch (isa) {
    case Isa::kScalar: return "scalar";
    case Isa::kSse2: return "sse2";
    case Isa::kAvx2: return "avx2";
    case Isa::kNeon: return "neon";
  }
  return "unknown";
}

}  // namespace hbeo::kernels
