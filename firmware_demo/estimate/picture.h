// hbeo-estimate --picture: the input depth with its mask outline and the
// adapter's crop square, then the network's input crop with the MAP
// candidate's silhouette outline, and the MAP candidate's depth laid over the
// crop (hbeo::render_candidate, as the verifier drew it), with a text footer.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "hbeo/estimator.h"

namespace hbeo::estimate {

struct PictureInput {
  int width = 0, height = 0;
  const float* metres = nullptr;  // depth, 0 = invalid
  const uint8_t* mask = nullptr;  // the mask the estimator saw
  std::vector<std::string> footer;
};

// est: after a successful begin()/run(); r: its result (holds a pose).
bool write_picture(const std::string& path, const PictureInput& in, const Estimator& est,
                   const Result& r, std::string* err);

}  // namespace hbeo::estimate
