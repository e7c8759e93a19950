// Classes without a pose (ModelDesc::no_pose_classes, Options::pose_classes_only):
// an object classified as such a class gets its class and kPoseUnsupported,
// never a pose; with the option off, or for a class with a pose, the answer
// is the same bits as with a model that marks no class.
#include <catch2/catch.hpp>

#include <cstring>
#include <string>

#include "runtime_test_util.h"

using namespace rt_test;
using hbeo::Status;

namespace {

// The default model with another class mask (everything else shared).
hbeo::ModelDesc with_mask(uint32_t no_pose) {
  hbeo::ModelDesc m = model::kModel;
  m.no_pose_classes = no_pose;
  return m;
}

struct Answer {
  Status status;
  hbeo::Result r;
  uint64_t hash;
};

Answer run(const hbeo::ModelDesc& m, const hbeo::View& v, const hbeo::Options& o, Arena* arena) {
  hbeo::Estimator est;
  REQUIRE(est.init(arena->base, arena->size, &m, o) == Status::kOk);
  Answer a;
  a.status = est.estimate(v, hbeo::Budget{12}, 7, &a.r);
  a.hash = hbeo::result_hash(a.r);
  if (a.status == Status::kPoseUnsupported) {
    CHECK(std::strstr(est.message(), "no pose") != nullptr);
    // Nothing to step on, and the result says the same as the call.
    CHECK(est.step() == Status::kNotReady);
    CHECK(est.run() == Status::kNotReady);
    CHECK(est.result().status == Status::kPoseUnsupported);
  }
  REQUIRE(arena->guard_intact());
  return a;
}

}  // namespace

TEST_CASE("a class without a pose: its class and kPoseUnsupported, never a pose") {
  Arena arena(model::kArenaBytes);
  for (const char* name : kFrameNames) {
    Frame f;
    REQUIRE(load_frame(name, &f));
    const hbeo::View v = f.view();
    for (const hbeo::Options& base : {hbeo::Options::paper(), hbeo::Options()}) {
      hbeo::Options o = base;
      o.pose_classes_only = false;
      const Answer all = run(with_mask(0), v, o, &arena);
      INFO(name << ": class " << all.r.class_id);
      REQUIRE(all.status == Status::kOk);
      const int c = all.r.class_id;
      REQUIRE((c >= 0 && c < model::kModel.n_classes));

      o.pose_classes_only = true;
      // Its own class marked: the class probabilities and shape coefficients
      // of the same network passes, no pose, no candidate.
      const Answer declined = run(with_mask(1u << c), v, o, &arena);
      CHECK(declined.status == Status::kPoseUnsupported);
      CHECK(declined.r.status == Status::kPoseUnsupported);
      CHECK(declined.r.class_id == c);
      CHECK(declined.r.n_classes == all.r.n_classes);
      CHECK(std::memcmp(declined.r.class_prob, all.r.class_prob, sizeof all.r.class_prob) == 0);
      CHECK(declined.r.shape_dim == all.r.shape_dim);
      CHECK(declined.r.shape != nullptr);
      CHECK(declined.r.n_top == 0);
      CHECK(declined.r.steps_done == 0);
      CHECK(declined.r.completion_steps == 0);
      for (float x : declined.r.map.R) CHECK(x == 0.0f);  // zeros, not a stale rotation
      for (float x : declined.r.mle.R) CHECK(x == 0.0f);

      // Every other class marked: the same bits as a model that marks none.
      const uint32_t all_bits = (1u << model::kModel.n_classes) - 1;
      const Answer others = run(with_mask(all_bits & ~(1u << c)), v, o, &arena);
      CHECK(others.status == Status::kOk);
      CHECK(others.hash == all.hash);

      // The option off: a pose for the marked class too, the same bits.
      o.pose_classes_only = false;
      const Answer forced = run(with_mask(1u << c), v, o, &arena);
      CHECK(forced.status == Status::kOk);
      CHECK(forced.hash == all.hash);
    }
  }
}

TEST_CASE("the committed default model gives no pose for table and bed, a pose for the paper's classes") {
  const hbeo::ModelDesc& m = model::kModel;
  for (int i = 0; i < m.n_classes; ++i) {
    const std::string n = m.class_names[i];
    INFO(n);
    const bool no_pose = (m.no_pose_classes >> i) & 1u;
    if (n == "table" || n == "bed") CHECK(no_pose);
    if (n == "car" || n == "airplane" || n == "sofa" || n == "chair") CHECK_FALSE(no_pose);
  }
}

TEST_CASE("validate_model refuses a no-pose bit beyond the classes") {
  const hbeo::ModelDesc m = with_mask(1u << model::kModel.n_classes);
  const char* why = nullptr;
  CHECK(hbeo::validate_model(&m, &why) == Status::kBadModel);
  REQUIRE(why != nullptr);
  CHECK(std::strstr(why, "no_pose_classes") != nullptr);
  Arena arena(model::kArenaBytes);
  hbeo::Estimator est;
  CHECK(est.init(arena.base, arena.size, &m) == Status::kBadModel);
}
