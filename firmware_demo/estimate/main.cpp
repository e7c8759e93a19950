// hbeo-estimate: one segmented depth image from any sensor -> class and
// orientation, on the host, with the runtime and the default model linked in
// statically (or any trained model with --model FILE.hbw). docs/quickstart.md.
//
//   hbeo-estimate DEPTH (--mask MASK.png | --bbox x,y,w,h [--depth-range near,far])
//                 (--camera-info FILE.yaml | --fx F --fy F --cx C --cy C) [options]
//
// DEPTH: a 16-bit PNG in depth units (--depth-scale units per metre, default
// 1000 = millimetres), or 32-bit float metres as PFM or .npy.
// Exit codes: 0 a pose, 1 refused input or no pose, 2 usage, 3 the object's
// class is one the model gives no pose for (its class is printed).
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cstdarg>
#include <cstdint>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "codegen.h"
#include "default_model.h"
#include "hbeo/estimator.h"
#include "hbeo/kernels/so3.h"
#include "io.h"
#include "picture.h"
#include "weights_file.h"

namespace {

namespace model = hbeo::models::default_model;
namespace est = hbeo::estimate;
constexpr double kDeg = 57.29577951308232;
constexpr double kPi = 3.14159265358979323846;

alignas(64) uint8_t g_arena[model::kArenaBytes];

const char kUsage[] =
    "usage: hbeo-estimate DEPTH (--mask MASK.png | --bbox x,y,w,h [--depth-range near,far])\n"
    "                     (--camera-info FILE.yaml | --fx F --fy F --cx C --cy C) [options]\n"
    "  DEPTH                16-bit PNG in depth units, or float32 metres as .pfm / .npy\n"
    "  --depth FILE         the same as the positional DEPTH\n"
    "  --depth-scale S      depth units per metre of a PNG / uint16 .npy (default 1000 = mm;\n"
    "                       5000 for TUM RGB-D)\n"
    "  --mask FILE          PNG, non-zero = object (same size as DEPTH)\n"
    "  --bbox x,y,w,h       object box in pixels (with or instead of --mask)\n"
    "  --depth-range n,f    keep only depths in [n, f] metres\n"
    "  --camera-info FILE   ROS camera_info YAML (K, width, height)\n"
    "  --fx --fy --cx --cy  pinhole intrinsics, pixels, OpenCV/ROS convention (override the YAML)\n"
    "  --model FILE.hbw     a trained model instead of the built-in default\n"
    "  --preset P           recommended (default) | paper\n"
    "  --mode M             posterior | likelihood | point | uniform (default: the preset's)\n"
    "  --budget N           anytime steps (default 100)\n"
    "  --deadline-ms MS     stop the steps after MS milliseconds (the result so far is kept)\n"
    "  --seed S             random seed (default 1)\n"
    "  --top-k K            candidates kept and printed, 1..16 (default 8)\n"
    "  --all-classes        a pose for every class, also those the model gives none for\n"
    "                       (the default model: table, bed; exit code 3 without this)\n"
    "  --json               print JSON instead of the table\n"
    "  --picture OUT.png    draw the input, the crop and the MAP candidate\n";

int fail(const std::string& msg) {
  std::fprintf(stderr, "hbeo-estimate: %s\n", msg.c_str());
  return 1;
}

uint64_t now_ns(void* = nullptr) {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return uint64_t(ts.tv_sec) * 1000000000ull + uint64_t(ts.tv_nsec);
}

bool parse_double(const std::string& s, double* v) {
  if (s.empty()) return false;
  char* e = nullptr;
  errno = 0;
  *v = std::strtod(s.c_str(), &e);
  return *e == '\0' && errno == 0 && std::isfinite(*v);
}

bool parse_long(const std::string& s, long long lo, long long hi, long long* v) {
  if (s.empty()) return false;
  char* e = nullptr;
  errno = 0;
  *v = std::strtoll(s.c_str(), &e, 10);
  return *e == '\0' && errno == 0 && *v >= lo && *v <= hi;
}

bool parse_list(const std::string& s, int n, double* v) {
  std::size_t p = 0;
  for (int i = 0; i < n; ++i) {
    std::size_t q = s.find(',', p);
    if ((q == std::string::npos) != (i == n - 1)) return false;
    if (!parse_double(s.substr(p, q == std::string::npos ? std::string::npos : q - p), &v[i])) return false;
    p = q + 1;
  }
  return true;
}

std::string json_str(const std::string& s) {
  std::string o = "\"";
  for (char ch : s) {
    const unsigned char u = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') o += '\\', o += ch;
    else if (u < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", u);
      o += b;
    } else o += ch;
  }
  return o + "\"";
}

// Azimuth / elevation / roll of an object -> camera rotation, as the
// evaluation reads them (training/eval/angles.h): the camera's direction
// seen from the object, c = -R^T e_z = (cos a cos e, sin e, sin a cos e),
// and roll what is left of R = Rz(roll) Rx(e) B Ry(a).
struct ViewAngles {
  double az, el, roll;  // degrees
};
ViewAngles view_angles(const float R[9]) {
  const double cx = -R[6], cy = -R[7], cz = -R[8];
  double a = std::atan2(cz, cx);
  if (a < 0) a += 2 * kPi;
  const double e = std::atan2(cy, std::hypot(cx, cz));
  // M = Rx(e) B Ry(a), B = [[0,0,-1],[0,-1,0],[-1,0,0]]: M's first row is
  // B Ry(a)'s, (sin a, 0, -cos a); Rz(roll) = R M^T, first column.
  const double M0[3] = {std::sin(a), 0, -std::cos(a)};
  const double c0 = R[0] * M0[0] + R[1] * M0[1] + R[2] * M0[2];
  const double s0 = R[3] * M0[0] + R[4] * M0[1] + R[5] * M0[2];
  return {a * kDeg, e * kDeg, std::atan2(s0, c0) * kDeg};
}

struct PoseOut {
  float r[3], R[9];
  ViewAngles va;
  double angle_deg;
};
PoseOut pose_out(const hbeo::Pose& p) {
  PoseOut o;
  std::memcpy(o.r, p.r, sizeof o.r);
  std::memcpy(o.R, p.R, sizeof o.R);
  o.va = view_angles(p.R);
  o.angle_deg = std::sqrt(double(p.r[0]) * p.r[0] + double(p.r[1]) * p.r[1] + double(p.r[2]) * p.r[2]) * kDeg;
  return o;
}
// A candidate's pose in the real camera: ray_R * exp(r_crop).
hbeo::Pose candidate_pose(const hbeo::Candidate& c, const float ray_R[9]) {
  hbeo::Pose p;
  float Rc[9];
  hbeo::kernels::so3_exp(c.r_crop, Rc);
  hbeo::kernels::so3_mul(ray_R, Rc, p.R);
  hbeo::kernels::so3_log(p.R, p.r);
  return p;
}

const char* mode_name(hbeo::Mode m) {
  switch (m) {
    case hbeo::Mode::kPosterior: return "posterior";
    case hbeo::Mode::kLikelihood: return "likelihood";
    case hbeo::Mode::kPointEstimate: return "point";
    case hbeo::Mode::kUniformSdf: return "uniform";
  }
  return "?";
}

std::string fmt(const char* f, ...) __attribute__((format(printf, 1, 2)));
std::string fmt(const char* f, ...) {
  char b[1024];
  va_list ap;
  va_start(ap, f);
  std::vsnprintf(b, sizeof b, f, ap);
  va_end(ap);
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  std::string depth_path, mask_path, caminfo_path, model_path, picture_path, preset = "recommended",
                                                                              mode_arg;
  double depth_scale = 1000, fx = NAN, fy = NAN, cx = NAN, cy = NAN, bbox[4], range[2],
         deadline_ms = 0;
  bool have_bbox = false, have_range = false, json = false, all_classes = false;
  long long budget = 100, seed = 1, top_k = 8;

  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i], v;
    bool inline_value = false;
    if (a.rfind("--", 0) == 0 && a.find('=') != std::string::npos) {
      v = a.substr(a.find('=') + 1);
      a = a.substr(0, a.find('='));
      inline_value = true;
    }
    auto value = [&](std::string* out) {
      if (inline_value) {
        *out = v;
        return true;
      }
      if (i + 1 >= argc) return false;
      *out = argv[++i];
      return true;
    };
    auto need = [&](std::string* out) {
      if (!value(out)) {
        std::fprintf(stderr, "hbeo-estimate: %s needs a value\n%s", a.c_str(), kUsage);
        std::exit(2);
      }
    };
    auto bad = [&](const std::string& what) {
      std::fprintf(stderr, "hbeo-estimate: %s %s\n", a.c_str(), what.c_str());
      std::exit(2);
    };
    std::string s;
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (a == "--json") {
      json = true;
    } else if (a == "--all-classes") {
      all_classes = true;
    } else if (a == "--depth") {
      need(&depth_path);
    } else if (a == "--mask") {
      need(&mask_path);
    } else if (a == "--camera-info") {
      need(&caminfo_path);
    } else if (a == "--model") {
      need(&model_path);
    } else if (a == "--picture") {
      need(&picture_path);
    } else if (a == "--depth-scale") {
      need(&s);
      if (!parse_double(s, &depth_scale) || !(depth_scale > 0)) bad("must be a positive number (units per metre)");
    } else if (a == "--fx" || a == "--fy" || a == "--cx" || a == "--cy") {
      need(&s);
      double* dst = a == "--fx" ? &fx : a == "--fy" ? &fy : a == "--cx" ? &cx : &cy;
      if (!parse_double(s, dst)) bad("must be a number (pixels)");
    } else if (a == "--bbox") {
      need(&s);
      if (!parse_list(s, 4, bbox)) bad("must be x,y,w,h (pixels)");
      have_bbox = true;
    } else if (a == "--depth-range") {
      need(&s);
      if (!parse_list(s, 2, range) || !(range[0] >= 0) || !(range[1] > range[0]))
        bad("must be near,far in metres with 0 <= near < far");
      have_range = true;
    } else if (a == "--preset") {
      need(&preset);
      if (preset != "paper" && preset != "recommended") bad("must be paper or recommended");
    } else if (a == "--mode") {
      need(&mode_arg);
      if (mode_arg != "posterior" && mode_arg != "likelihood" && mode_arg != "point" && mode_arg != "uniform")
        bad("must be posterior, likelihood, point or uniform");
    } else if (a == "--budget") {
      need(&s);
      if (!parse_long(s, 1, 1000000, &budget)) bad("must be an integer in 1..1000000");
    } else if (a == "--deadline-ms") {
      need(&s);
      if (!parse_double(s, &deadline_ms) || !(deadline_ms > 0)) bad("must be a positive number of milliseconds");
    } else if (a == "--seed") {
      need(&s);
      if (!parse_long(s, 0, INT64_MAX, &seed)) bad("must be a non-negative integer");
    } else if (a == "--top-k") {
      need(&s);
      if (!parse_long(s, 1, hbeo::kMaxTopK, &top_k)) bad("must be an integer in 1..16");
    } else if (a.rfind("-", 0) == 0 && a.size() > 1) {
      std::fprintf(stderr, "hbeo-estimate: unknown option %s\n%s", a.c_str(), kUsage);
      return 2;
    } else if (depth_path.empty()) {
      depth_path = a;
    } else {
      std::fprintf(stderr, "hbeo-estimate: unexpected argument %s (one depth image per run)\n", a.c_str());
      return 2;
    }
  }
  if (depth_path.empty()) {
    std::fprintf(stderr, "hbeo-estimate: no depth image given\n%s", kUsage);
    return 2;
  }
  if (mask_path.empty() && !have_bbox)
    return fail("no object given: pass --mask MASK.png, or --bbox x,y,w,h with --depth-range near,far");

  // --- depth and mask
  std::string err;
  est::DepthMap dm;
  if (!est::read_depth(depth_path, depth_scale, &dm, &err)) return fail(err);
  int W = dm.width, H = dm.height;
  std::vector<uint8_t> mask;
  if (!mask_path.empty()) {
    int mw = 0, mh = 0;
    if (!est::read_mask(mask_path, &mw, &mh, &mask, &err)) return fail(err);
    if (mw != W || mh != H)
      return fail(fmt("mask %s is %dx%d but the depth image is %dx%d", mask_path.c_str(), mw, mh, W, H));
    std::size_t n = 0;
    for (uint8_t m : mask) n += m;
    if (n == 0) return fail("mask " + mask_path + " is empty (no non-zero pixel)");
  } else {
    mask.assign(std::size_t(W) * H, 1);
  }
  if (have_bbox) {
    const long x0 = std::lround(bbox[0]), y0 = std::lround(bbox[1]), bw = std::lround(bbox[2]),
               bh = std::lround(bbox[3]);
    if (bw < 1 || bh < 1 || x0 >= W || y0 >= H || x0 + bw <= 0 || y0 + bh <= 0)
      return fail(fmt("--bbox %ld,%ld,%ld,%ld is empty or outside the %dx%d image", x0, y0, bw, bh, W, H));
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x)
        if (x < x0 || x >= x0 + bw || y < y0 || y >= y0 + bh) mask[std::size_t(y) * W + x] = 0;
  }
  std::size_t n_mask = 0, dropped = 0;
  for (std::size_t i = 0; i < mask.size(); ++i) {
    if (!mask[i]) continue;
    const float d = dm.metres[i];
    if (have_range && d > 0 && (d < range[0] || d > range[1])) {
      mask[i] = 0;
      continue;
    }
    if (!(d > 0)) {  // a hole in the depth: not part of the object's evidence
      mask[i] = 0;
      ++dropped;
      continue;
    }
    ++n_mask;
  }
  if (n_mask == 0) {
    if (dropped > 0) return fail("no object pixel has valid depth (all " + std::to_string(dropped) + " are 0, NaN or negative)");
    return fail(have_range ? "no pixel of the object region lies within --depth-range" : "the object region is empty");
  }

  // --- intrinsics (OpenCV convention in, the adapter's pixel-edge convention out)
  est::CameraInfo ci;
  if (!caminfo_path.empty()) {
    if (!est::read_camera_info(caminfo_path, &ci, &err)) return fail(err);
    if ((ci.width > 0 && ci.width != W) || (ci.height > 0 && ci.height != H))
      return fail(fmt("camera info %s is for %dx%d images but the depth image is %dx%d", caminfo_path.c_str(),
                      ci.width, ci.height, W, H));
    if (std::isnan(fx)) fx = ci.fx;
    if (std::isnan(fy)) fy = ci.fy;
    if (std::isnan(cx)) cx = ci.cx;
    if (std::isnan(cy)) cy = ci.cy;
  }
  if (std::isnan(fx) || std::isnan(fy) || std::isnan(cx) || std::isnan(cy)) {
    std::string missing;
    for (auto [nm, val] : {std::pair<const char*, double>{"--fx", fx}, {"--fy", fy}, {"--cx", cx}, {"--cy", cy}})
      if (std::isnan(val)) missing += std::string(missing.empty() ? "" : " ") + nm;
    return fail("missing intrinsics (" + missing + "): pass --camera-info FILE.yaml or --fx --fy --cx --cy");
  }
  if (!(fx > 0) || !(fy > 0)) return fail(fmt("focal lengths must be positive (fx = %g, fy = %g pixels)", fx, fy));

  // Images beyond the adapter's bound: cut the region the adapter's square
  // crop reads (the result is the same), shifting the principal point.
  int off_x = 0, off_y = 0;
  std::vector<float> sub_m;
  std::vector<uint16_t> sub_mm;
  std::vector<uint8_t> sub_mask;
  const float* img_m = dm.metres.data();
  const uint16_t* img_mm = dm.mm.empty() ? nullptr : dm.mm.data();
  const uint8_t* img_mask = mask.data();
  const int full_w = W, full_h = H;
  if (W > hbeo::kernels::kAdapterMaxWidth || H > hbeo::kernels::kAdapterMaxHeight) {
    int x0 = W, y0 = H, x1 = -1, y1 = -1;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x)
        if (mask[std::size_t(y) * W + x]) x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
    const double side = std::max(x1 - x0 + 1, y1 - y0 + 1) * 1.5 + 4;  // covers any margin <= 0.25
    const double mx = 0.5 * (x0 + x1 + 1), my = 0.5 * (y0 + y1 + 1);
    const int rx0 = std::max(0, int(std::floor(mx - side / 2))), ry0 = std::max(0, int(std::floor(my - side / 2)));
    const int rx1 = std::min(W, int(std::ceil(mx + side / 2))), ry1 = std::min(H, int(std::ceil(my + side / 2)));
    const int rw = rx1 - rx0, rh = ry1 - ry0;
    if (rw > hbeo::kernels::kAdapterMaxWidth || rh > hbeo::kernels::kAdapterMaxHeight)
      return fail(fmt("the object spans %dx%d pixels; at most %dx%d around it can be read (downscale the image)",
                      x1 - x0 + 1, y1 - y0 + 1, hbeo::kernels::kAdapterMaxWidth, hbeo::kernels::kAdapterMaxHeight));
    sub_m.resize(std::size_t(rw) * rh);
    sub_mask.resize(sub_m.size());
    if (img_mm) sub_mm.resize(sub_m.size());
    for (int y = 0; y < rh; ++y)
      for (int x = 0; x < rw; ++x) {
        const std::size_t s = std::size_t(y + ry0) * W + (x + rx0), d = std::size_t(y) * rw + x;
        sub_m[d] = img_m[s];
        sub_mask[d] = img_mask[s];
        if (img_mm) sub_mm[d] = img_mm[s];
      }
    img_m = sub_m.data();
    img_mm = img_mm ? sub_mm.data() : nullptr;
    img_mask = sub_mask.data();
    off_x = rx0, off_y = ry0, W = rw, H = rh;
  }

  hbeo::View view;
  view.image.width = W;
  view.image.height = H;
  view.image.mask = img_mask;
  if (img_mm) view.image.depth_mm = img_mm;
  else view.image.depth_m = img_m;
  // OpenCV / ROS put pixel centres at integers; the adapter's pixel u spans
  // [u, u + 1) (kernels/adapter.h), so its principal point is half a pixel on.
  view.camera = hbeo::kernels::Camera{float(fx), float(fy), float(cx + 0.5 - off_x), float(cy + 0.5 - off_y), 0};

  // --- model and estimator
  const hbeo::ModelDesc* desc = &model::kModel;
  std::unique_ptr<hbeo::codegen::LoadedModel> loaded;
  void* arena = g_arena;
  std::size_t arena_size = sizeof g_arena;
  std::unique_ptr<uint8_t, void (*)(void*)> heap_arena(nullptr, std::free);
  std::string model_label = std::string(model::kModel.name) + " (built in)";
  if (!model_path.empty()) {
    hbeo::codegen::WeightsFile wf;
    if (!hbeo::codegen::read_weights(model_path, &wf, &err)) return fail(err);
    loaded = std::make_unique<hbeo::codegen::LoadedModel>();
    if (!hbeo::codegen::load_model(wf, "file", loaded.get(), &err)) return fail(model_path + ": " + err);
    desc = &loaded->desc;
    const std::size_t need = hbeo::arena_bytes(*desc);
    if (need == 0) return fail(model_path + ": the runtime cannot plan an arena for this model");
    arena_size = (need + 63) / 64 * 64;
    heap_arena.reset(static_cast<uint8_t*>(std::aligned_alloc(64, arena_size)));
    if (!heap_arena) return fail("out of memory for the arena");
    arena = heap_arena.get();
    model_label = model_path;
  }
  hbeo::Options opt = preset == "paper" ? hbeo::Options::paper() : hbeo::Options::recommended();
  if (mode_arg == "posterior") opt.mode = hbeo::Mode::kPosterior;
  else if (mode_arg == "likelihood") opt.mode = hbeo::Mode::kLikelihood;
  else if (mode_arg == "point") opt.mode = hbeo::Mode::kPointEstimate;
  else if (mode_arg == "uniform") opt.mode = hbeo::Mode::kUniformSdf;
  opt.top_k = int(top_k);
  opt.pose_classes_only = !all_classes;
  // The uniform baseline draws no mixture, so it has nothing to mirror.
  if (opt.mode == hbeo::Mode::kUniformSdf && opt.mirror_tta) {
    opt.mirror_tta = false;
    preset += " (no mirroring in uniform mode)";
  }

  static hbeo::Estimator e;
  hbeo::Status s = e.init(arena, arena_size, desc, opt);
  if (!hbeo::ok(s)) return fail(fmt("init failed: %s (%s)", hbeo::status_message(s), e.message()));
  const uint64_t t0 = now_ns();
  s = e.begin(view, uint64_t(seed), int(budget));
  const uint64_t t1 = now_ns();
  if (s == hbeo::Status::kPoseUnsupported) {
    // The class, and why there is no pose (Options::pose_classes_only).
    const hbeo::Result& r = e.result();
    const hbeo::ModelDesc& m = *e.model();
    const char* cls = m.class_names[r.class_id];
    if (json) {
      std::string o = "{\"model\":" + json_str(model_label) + ",\"preset\":" + json_str(preset) +
                      ",\"class\":" + json_str(cls) + ",\"class_probs\":{";
      for (int c = 0; c < m.n_classes; ++c)
        o += (c ? "," : "") + json_str(m.class_names[c]) + fmt(":%.6g", r.class_prob[c]);
      o += "},\"status\":\"pose_unsupported\"}";
      std::printf("%s\n", o.c_str());
    } else {
      std::printf("class    %s", cls);
      for (int c = 0; c < m.n_classes; ++c)
        std::printf("%s %s %.3f", c ? "," : "  (", m.class_names[c], r.class_prob[c]);
      std::printf(")\n");
    }
    std::fprintf(stderr,
                 "hbeo-estimate: no pose: the model gives no pose for class '%s' (--all-classes estimates one "
                 "anyway; docs/RESULTS.md says how good it is)\n",
                 cls);
    return 3;
  }
  if (!hbeo::ok(s)) return fail(fmt("the estimator refused this frame: %s (%s)", hbeo::status_message(s), e.message()));
  s = e.run(deadline_ms > 0 ? now_ns : nullptr, nullptr,
            deadline_ms > 0 ? t0 + uint64_t(deadline_ms * 1e6) : 0);
  const uint64_t t2 = now_ns();
  const hbeo::Result& r = e.result();
  if (r.status != hbeo::Status::kOk && r.status != hbeo::Status::kDeadline) {
    if (deadline_ms > 0 && r.steps_done == 0)
      return fail(fmt("no pose: --deadline-ms %g ran out before the first step (begin: adapter, network and shape took %.1f ms)",
                      deadline_ms, (t1 - t0) * 1e-6));
    return fail(fmt("no pose: %s (%s)", hbeo::status_message(r.status), e.message()));
  }
  const double ms_begin = (t1 - t0) * 1e-6, ms_total = (t2 - t0) * 1e-6;

  // --- report
  const hbeo::ModelDesc& m = *e.model();
  const PoseOut map = pose_out(r.map), mle = pose_out(r.mle);
  const char* cls = r.class_id >= 0 && r.class_id < m.n_classes ? m.class_names[r.class_id] : "?";
  const hbeo::kernels::AdapterInfo& ai = e.frame().adapter;
  std::vector<PoseOut> top;
  for (int i = 0; i < r.n_top; ++i) top.push_back(pose_out(candidate_pose(r.top[i], r.ray_R)));
  const char* status = r.status == hbeo::Status::kOk ? "ok" : "deadline";

  if (json) {
    auto pose_json = [](const PoseOut& p) {
      return fmt("{\"axis_angle_rad\":[%.7g,%.7g,%.7g],\"angle_deg\":%.4f,\"R\":[%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g],"
                 "\"azimuth_deg\":%.4f,\"elevation_deg\":%.4f,\"roll_deg\":%.4f}",
                 p.r[0], p.r[1], p.r[2], p.angle_deg, p.R[0], p.R[1], p.R[2], p.R[3], p.R[4], p.R[5], p.R[6], p.R[7],
                 p.R[8], p.va.az, p.va.el, p.va.roll);
    };
    std::string o = "{\"model\":" + json_str(model_label) + ",\"preset\":" + json_str(preset) +
                    ",\"mode\":" + json_str(mode_name(opt.mode)) + fmt(",\"budget\":%lld,\"seed\":%lld", budget, seed);
    o += ",\"input\":{\"depth\":" + json_str(depth_path) + ",\"format\":" + json_str(dm.format) +
         fmt(",\"width\":%d,\"height\":%d,\"mask_pixels\":%d,\"dropped_invalid_depth\":%zu,\"bbox\":[%d,%d,%d,%d],"
             "\"d_min_m\":%.5g,\"d_mean_m\":%.5g,\"fx\":%.6g,\"fy\":%.6g,\"cx\":%.6g,\"cy\":%.6g}",
             full_w, full_h, ai.mask_pixels, dropped, ai.bbox[0] + off_x, ai.bbox[1] + off_y, ai.bbox[2] + off_x,
             ai.bbox[3] + off_y, ai.d_min, ai.d_mean, fx, fy, cx, cy);
    o += ",\"class\":" + json_str(cls) + ",\"class_probs\":{";
    for (int c = 0; c < m.n_classes; ++c)
      o += (c ? "," : "") + json_str(m.class_names[c]) + fmt(":%.6g", r.class_prob[c]);
    o += "},\"map\":" + pose_json(map) + ",\"mle\":" + pose_json(mle) + ",\"top\":[";
    for (int i = 0; i < r.n_top; ++i) {
      const hbeo::Candidate& c = r.top[i];
      o += (i ? "," : "") + fmt("{\"step\":%d,\"log_post\":%.7g,\"log_lik\":%.7g,\"e_r\":%.7g,\"pose\":", c.step,
                                c.log_post, c.log_lik, c.e_r) +
           pose_json(top[i]) + "}";
    }
    o += fmt("],\"status\":\"%s\",\"steps_done\":%d,\"completion_steps\":%d,\"retrieval_steps\":%d,"
             "\"exemplar\":%d,\"exemplar_iou\":%.6g,\"refine_steps\":%d,\"ms_begin\":%.3f,\"ms_total\":%.3f}",
             status, r.steps_done, r.completion_steps, r.retrieval_steps, r.exemplar, r.exemplar_iou,
             r.refine_steps, ms_begin, ms_total);
    std::printf("%s\n", o.c_str());
  } else {
    std::printf("hbeo-estimate: model %s, preset %s, mode %s, budget %lld, seed %lld\n", model_label.c_str(),
                preset.c_str(), mode_name(opt.mode), budget, seed);
    std::printf("input    %s (%s %dx%d), object %d px in x %d..%d y %d..%d, nearest %.3f m, mean %.3f m\n",
                depth_path.c_str(), dm.format.c_str(), full_w, full_h, ai.mask_pixels, ai.bbox[0] + off_x,
                ai.bbox[2] + off_x, ai.bbox[1] + off_y, ai.bbox[3] + off_y, ai.d_min, ai.d_mean);
    if (dropped) std::printf("         %zu mask pixels without valid depth left out\n", dropped);
    std::printf("class    %s", cls);
    for (int c = 0; c < m.n_classes; ++c) std::printf("%s %s %.3f", c ? "," : "  (", m.class_names[c], r.class_prob[c]);
    std::printf(")\n");
    auto pose_line = [](const char* name, const PoseOut& p) {
      std::printf("%-8s axis-angle (%7.2f, %7.2f, %7.2f) deg, angle %6.2f deg; azimuth %6.2f, elevation %6.2f, roll %7.2f deg\n",
                  name, p.r[0] * kDeg, p.r[1] * kDeg, p.r[2] * kDeg, p.angle_deg, p.va.az, p.va.el, p.va.roll);
      for (int k = 0; k < 3; ++k)
        std::printf("%-8s %s[%8.5f %8.5f %8.5f]\n", "", k == 0 ? "R = " : "    ", p.R[3 * k], p.R[3 * k + 1], p.R[3 * k + 2]);
    };
    pose_line("MAP", map);
    pose_line("MLE", mle);
    std::printf("top %-4d %4s %6s %10s %10s %8s  %-28s %7s %7s\n", r.n_top, "#", "step", "ln post", "ln p(r)", "e_R",
                "axis-angle (deg)", "az", "el");
    for (int i = 0; i < r.n_top; ++i) {
      const hbeo::Candidate& c = r.top[i];
      const PoseOut& p = top[i];
      std::printf("%-8s %4d %6d %10.4f %10.4f %8.4f  (%7.2f, %7.2f, %7.2f) %7.2f %7.2f\n", "", i + 1, c.step, c.log_post,
                  c.log_lik, c.e_r, p.r[0] * kDeg, p.r[1] * kDeg, p.r[2] * kDeg, p.va.az, p.va.el);
    }
    if (r.retrieval_steps > 0)
      std::printf("shape    library exemplar %d, the best of %d tried (voxel IoU with the decoded shape %.3f)\n", r.exemplar,
                  r.retrieval_steps, r.exemplar_iou);
    std::printf("steps    %d of %lld (%s), then %d %s and %d refinement steps, %.2f ms (begin: adapter, "
                "network, shape %.2f ms)\n",
                r.steps_done, budget, status, r.retrieval_steps > 0 ? r.retrieval_steps : r.completion_steps,
                r.retrieval_steps > 0 ? "retrieval" : "completion", r.refine_steps, ms_total, ms_begin);
  }

  if (!picture_path.empty()) {
    est::PictureInput pin;
    pin.width = W;
    pin.height = H;
    pin.metres = img_m;
    pin.mask = img_mask;
    std::string cp;
    for (int c = 0; c < m.n_classes; ++c) cp += fmt("%s%s %.2f", c ? ", " : "", m.class_names[c], r.class_prob[c]);
    pin.footer.push_back(fmt("class %s   (%s)", cls, cp.c_str()));
    pin.footer.push_back(fmt("MAP azimuth %.1f, elevation %.1f, roll %.1f deg   MLE azimuth %.1f, elevation %.1f deg",
                             map.va.az, map.va.el, map.va.roll, mle.va.az, mle.va.el));
    pin.footer.push_back(fmt("%s, mode %s, %d steps, %.1f ms   %s", preset.c_str(), mode_name(opt.mode), r.steps_done,
                             ms_total, depth_path.substr(depth_path.find_last_of('/') + 1).c_str()));
    if (!est::write_picture(picture_path, pin, e, r, &err)) return fail(err);
    if (!json) std::printf("picture  %s\n", picture_path.c_str());
  }
  return 0;
}
