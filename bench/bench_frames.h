// The four committed demo frames (firmware_demo/frames), loaded once, for
// the benchmarks that run whole estimates (runtime_bench, scaling_bench).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "frame.h"
#include "hbeo/estimator.h"

namespace hbeo::bench {

struct Frames {
  std::vector<uint16_t> depth[4];
  std::vector<uint8_t> mask[4];
  hbeo::View view[4];
  bool ok = true;
  Frames() {
    const char* names[] = {"airplane_az120_el30", "car_az40_el20", "chair_az200_el25", "sofa_az300_el15"};
    const std::size_t cap = std::size_t(hbeo::demo::kFrameMaxW) * hbeo::demo::kFrameMaxH;
    for (int i = 0; i < 4; ++i) {
      depth[i].assign(cap, 0);
      mask[i].assign(cap, 0);
      hbeo::demo::FrameHeader h;
      std::string p = std::string(HBEO_FRAMES_DIR) + "/" + names[i] + ".hbf";
      ok = ok && hbeo::demo::read_frame(p.c_str(), &h, depth[i].data(), mask[i].data(), cap);
      view[i] = hbeo::demo::frame_view(h, depth[i].data(), mask[i].data());
    }
  }
};

inline const Frames& frames() {
  static Frames f;
  return f;
}

}  // namespace hbeo::bench
