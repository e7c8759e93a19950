#include "hbeo/kernels/status.h"

namespace hbeo {

const char* status_message(Status s) {
  switch (s) {
    case Status::kOk: return "ok";
    case Status::kInvalidArgument: return "invalid argument (null pointer, bad size or enum)";
    case Status::kSizeTooLarge: return "size exceeds a compile-time bound";
    case Status::kEmptyMask: return "mask has no object pixel";
    case Status::kMaskTooSmall: return "mask bounding box is too small";
    case Status::kDegenerateMask: return "mask has no background pixel";
    case Status::kBadDepth: return "NaN, infinite, zero or negative depth inside the mask";
    case Status::kScratchTooSmall: return "scratch or arena buffer too small";
    case Status::kBadModel: return "model descriptor is inconsistent";
    case Status::kNotReady: return "call order violated (begin() not called or failed)";
    case Status::kBudgetExhausted: return "step budget exhausted";
    case Status::kBackendError: return "network backend failed";
    case Status::kDeadline: return "deadline reached before the step budget ended";
    case Status::kNoCandidate: return "no scored candidate (deadline before the first step, or no candidate rendered)";
    case Status::kPoseUnsupported: return "the object's class is one the model gives no pose for";
  }
  return "unknown status";
}

}  // namespace hbeo
