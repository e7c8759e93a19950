// Shared helpers of the runtime tests: the committed sample frames, small
// synthetic views, and an aligned arena.
#pragma once
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "../../firmware_demo/frame.h"
#include "default_model.h"
#include "hbeo/estimator.h"

namespace rt_test {

namespace model = hbeo::models::default_model;

inline const char* kFrameNames[] = {"airplane_az120_el30", "car_az40_el20", "chair_az200_el25",
                                    "sofa_az300_el15"};

struct Frame {
  hbeo::demo::FrameHeader h{};
  std::vector<uint16_t> depth;
  std::vector<uint8_t> mask;
  hbeo::View view() const { return hbeo::demo::frame_view(h, depth.data(), mask.data()); }
};

inline bool load_frame(const std::string& name, Frame* f) {
  const std::size_t cap = std::size_t(hbeo::demo::kFrameMaxW) * hbeo::demo::kFrameMaxH;
  f->depth.assign(cap, 0);
  f->mask.assign(cap, 0);
  std::string path = std::string(HBEO_FRAMES_DIR) + "/" + name + ".hbf";
  return hbeo::demo::read_frame(path.c_str(), &f->h, f->depth.data(), f->mask.data(), cap);
}

// A w x h metric depth image with a filled rectangle [x0, x1] x [y0, y1].
struct Synthetic {
  int w, h;
  std::vector<float> depth;
  std::vector<uint8_t> mask;
  Synthetic(int w_, int h_, int x0, int y0, int x1, int y1) : w(w_), h(h_), depth(std::size_t(w_) * h_, 0.0f),
                                                             mask(std::size_t(w_) * h_, 0) {
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        mask[std::size_t(y) * w + x] = 1;
        depth[std::size_t(y) * w + x] = 1.5f + 0.001f * float(x + y);
      }
  }
  hbeo::View view() const {
    hbeo::View v;
    v.image.width = w;
    v.image.height = h;
    v.image.depth_m = depth.data();
    v.image.mask = mask.data();
    v.camera = hbeo::kernels::Camera{525.0f, 525.0f, w * 0.5f, h * 0.5f, 0};
    return v;
  }
};

// A deadline clock that counts its reads: with deadline_ns = k + 1 the
// estimator finds it passed at its (k + 1)-th read, that is after k steps
// (it reads the clock before every step, or every batch of parallel steps).
struct CountingClock {
  uint64_t reads = 0;
  static uint64_t read(void* ctx) { return ++static_cast<CountingClock*>(ctx)->reads; }
  hbeo::Budget budget(int steps, uint64_t deadline) {
    hbeo::Budget b{steps};
    b.clock = &CountingClock::read;
    b.clock_ctx = this;
    b.deadline_ns = deadline;
    return b;
  }
};

// 64-byte aligned block with canary bytes after the usable part.
struct Arena {
  static constexpr std::size_t kGuard = 4096;
  std::vector<uint8_t> raw;
  uint8_t* base;
  std::size_t size;
  explicit Arena(std::size_t n) : raw(n + kGuard + 128, 0xA5), size(n) {
    std::uintptr_t p = reinterpret_cast<std::uintptr_t>(raw.data());
    base = raw.data() + ((64 - p % 64) % 64);
  }
  bool guard_intact() const {
    for (std::size_t i = 0; i < kGuard; ++i)
      if (base[size + i] != 0xA5) return false;
    return true;
  }
};

}  // namespace rt_test
