// Error codes shared by kernels and runtime. No exceptions anywhere on the
// target path: every fallible call returns a Status.
#pragma once
#include <cstdint>

namespace hbeo {

enum class Status : int32_t {
  kOk = 0,
  kInvalidArgument = 1,   // null pointer, negative size, bad enum
  kSizeTooLarge = 2,      // exceeds a documented compile-time bound
  kEmptyMask = 3,         // mask has no object pixel
  kMaskTooSmall = 4,      // mask bounding box below the minimum (e.g. one pixel)
  kDegenerateMask = 5,    // mask has no background pixel (SDF undefined)
  kBadDepth = 6,          // NaN, Inf, zero or negative depth inside the mask
  kScratchTooSmall = 7,   // caller-provided scratch / arena too small
  kBadModel = 8,          // model descriptor inconsistent
  kNotReady = 9,          // call order violated (e.g. step() before begin())
  kBudgetExhausted = 10,  // step() after the budget ended (not an error for result())
  kBackendError = 11,     // optional backend (XNNPACK) failed
  kDeadline = 12,         // deadline passed before the step budget ended
  kNoCandidate = 13,      // no scored candidate: the deadline came before the
                          // first step, or no candidate could be rendered
  kPoseUnsupported = 14,  // the object's class is one the model gives no pose
                          // for (ModelDesc::no_pose_classes): class, no pose
};

// Static message for a status code; never null.
const char* status_message(Status s);

inline bool ok(Status s) { return s == Status::kOk; }

}  // namespace hbeo
