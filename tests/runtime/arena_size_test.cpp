// The default model's arena has a committed ceiling: a change that grows
// kArenaBytes past it fails here, so the growth is a decision (raise the
// figure below, with docs/runtime.md's memory table), not an accident.
#include <catch2/catch.hpp>

#include "runtime_test_util.h"

namespace {
// 414 144 bytes on 2026-12-18 (lifetime-planned arena, default model: 64²
// crop, 32³ grid, d = 64, 7 layers); 443 264 with the pinhole crop that
// Options::rectify keeps beside the rectified one for the perspective
// verifier; plus 2.7 % headroom: 454 656 = 444 KiB.
constexpr std::size_t kArenaLimitBytes = 454656;
}  // namespace

TEST_CASE("the default model's arena stays under its committed limit") {
  INFO("kArenaBytes " << rt_test::model::kArenaBytes << ", limit " << kArenaLimitBytes);
  CHECK(rt_test::model::kArenaBytes <= kArenaLimitBytes);
  CHECK(hbeo::arena_bytes(rt_test::model::kModel) == rt_test::model::kArenaBytes);
  CHECK(hbeo::arena_bytes(rt_test::model::kModel) <= kArenaLimitBytes);
}
