// hbeo-estimate's command line: the committed sample frame
// (firmware_demo/estimate/samples, hbeo-make-estimate-samples: a procedural
// car at azimuth 35, elevation 20, roll 0 degrees) gives the class car and a
// MAP pose within a stated bound, through every input path (mask or box,
// 16-bit PNG, PFM, .npy, camera_info or flags, both presets, --model); and
// every bad input gives one line on stderr and a non-zero exit, never a crash.
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "io.h"
#include "weights_file.h"

namespace est = hbeo::estimate;

namespace {

const std::string kExe = HBEO_ESTIMATE_EXE;
const std::string kS = HBEO_ESTIMATE_SAMPLES;
const std::string kDepth = kS + "/car_depth.png", kMask = kS + "/car_mask.png", kCam = kS + "/camera_info.yaml";

// Measured on the committed sample (docs/quickstart.md; map_error prints
// them): MAP 3.09 deg (recommended) and 5.04 deg (paper) from the true
// pose; every input path
// below gives the same pose bits as the 16-bit PNG with its mask. The bound leaves room for a retrained default
// model without letting a flipped (180 deg) or lost pose through.
constexpr double kBoundDeg = 12.0;

std::string tmp(const std::string& name) {
  return "/tmp/hbeo_estimate_cli_" + std::to_string(::getpid()) + "_" + name;
}

std::string slurp(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

struct Run {
  int rc = -1;        // exit status; -1 when killed by a signal
  std::string out, err;
};

Run run(const std::string& args) {
  const std::string o = tmp("stdout"), e = tmp("stderr");
  const std::string cmd = "'" + kExe + "' " + args + " >'" + o + "' 2>'" + e + "'";
  const int st = std::system(cmd.c_str());
  Run r;
  r.rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  r.out = slurp(o);
  r.err = slurp(e);
  std::remove(o.c_str());
  std::remove(e.c_str());
  return r;
}

// The numbers of the JSON array that follows `key` after position `from`.
std::vector<double> json_array(const std::string& j, const std::string& key, std::size_t from = 0) {
  std::vector<double> v;
  std::size_t p = j.find("\"" + key + "\":[", from);
  if (p == std::string::npos) return v;
  p = j.find('[', p) + 1;
  const std::size_t end = j.find(']', p);
  while (p < end) {
    char* e = nullptr;
    v.push_back(std::strtod(j.c_str() + p, &e));
    p = std::size_t(e - j.c_str()) + 1;
  }
  return v;
}

std::string json_string(const std::string& j, const std::string& key) {
  std::size_t p = j.find("\"" + key + "\":\"");
  if (p == std::string::npos) return "";
  p += key.size() + 4;
  return j.substr(p, j.find('"', p) - p);
}

// The sample's true pose: R = Rz(roll) Rx(el) B Ry(az) (training/data/render.h).
void true_rotation(double R[9]) {
  const double a = 35 * M_PI / 180, e = 20 * M_PI / 180;
  const double ca = std::cos(a), sa = std::sin(a), ce = std::cos(e), se = std::sin(e);
  const double BRy[9] = {sa, 0, -ca, 0, -1, 0, -ca, 0, -sa};  // B Ry(a)
  const double Rx[9] = {1, 0, 0, 0, ce, -se, 0, se, ce};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      R[3 * i + j] = Rx[3 * i] * BRy[j] + Rx[3 * i + 1] * BRy[3 + j] + Rx[3 * i + 2] * BRy[6 + j];
}

double error_deg(const std::vector<double>& R) {
  double T[9];
  true_rotation(T);
  double tr = 0;
  for (int i = 0; i < 9; ++i) tr += T[i] * R[i];  // trace(T^T R)
  return std::acos(std::max(-1.0, std::min(1.0, (tr - 1) / 2))) * 180 / M_PI;
}

// Runs the tool with --json and returns the MAP error; checks the class.
double map_error(const std::string& args, const char* label) {
  const Run r = run(args + " --json");
  INFO(label << ": " << args << "\nstderr: " << r.err);
  REQUIRE(r.rc == 0);
  CHECK(json_string(r.out, "class") == "car");
  const std::size_t map = r.out.find("\"map\":");
  REQUIRE(map != std::string::npos);
  const std::vector<double> R = json_array(r.out, "R", map);
  REQUIRE(R.size() == 9);
  const double err = error_deg(R);
  std::printf("hbeo-estimate sample, %-34s MAP error %.2f deg\n", label, err);
  return err;
}

// The sample depth as float metres, for the PFM and .npy paths.
std::vector<float> sample_metres(int* w, int* h) {
  est::DepthMap d;
  std::string err;
  REQUIRE(est::read_depth(kDepth, 1000.0, &d, &err));
  *w = d.width;
  *h = d.height;
  return d.metres;
}

void write_bytes(const std::string& p, const std::string& b) {
  std::ofstream f(p, std::ios::binary);
  f.write(b.data(), std::streamsize(b.size()));
}

// One line on stderr, the expected words in it, a plain non-zero exit.
void check_refused(const std::string& args, const std::string& words) {
  const Run r = run(args);
  INFO("args: " << args << "\nstderr: " << r.err);
  CHECK(r.rc >= 1);
  CHECK(r.rc <= 2);
  CHECK(r.err.find(words) != std::string::npos);
  CHECK(r.err.rfind("hbeo-estimate: ", 0) == 0);
  if (r.rc == 1) CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
}

}  // namespace

TEST_CASE("sample frame: class car and the MAP pose within the bound, every input path") {
  const std::string base = "'" + kDepth + "' --mask '" + kMask + "' --camera-info '" + kCam + "'";
  CHECK(map_error(base, "png16 + mask, recommended") < kBoundDeg);
  CHECK(map_error(base + " --preset paper", "png16 + mask, paper") < kBoundDeg);
  CHECK(map_error("'" + kDepth + "' --bbox 240,180,230,170 --depth-range 0.5,2.0 --camera-info '" + kCam + "'",
                  "png16 + bbox/depth-range") < kBoundDeg);
  CHECK(map_error("'" + kDepth + "' --mask '" + kMask + "' --fx 525 --fy 525 --cx 319.5 --cy 239.5",
                  "png16 + mask, intrinsics flags") < kBoundDeg);
  CHECK(map_error(base + " --model '" HBEO_DEFAULT_MODEL_HBW "'", "png16 + mask, --model default.hbw") < kBoundDeg);

  int w = 0, h = 0;
  const std::vector<float> m = sample_metres(&w, &h);
  std::string pfm = "Pf\n" + std::to_string(w) + " " + std::to_string(h) + "\n-1.0\n";
  for (int y = h - 1; y >= 0; --y) pfm.append(reinterpret_cast<const char*>(&m[std::size_t(y) * w]), w * 4);
  const std::string pp = tmp("depth.pfm");
  write_bytes(pp, pfm);
  CHECK(map_error("'" + pp + "' --mask '" + kMask + "' --camera-info '" + kCam + "'", "pfm + mask") < kBoundDeg);
  std::remove(pp.c_str());

  std::string dict = "{'descr': '<f4', 'fortran_order': False, 'shape': (" + std::to_string(h) + ", " +
                     std::to_string(w) + "), }";
  while ((10 + dict.size() + 1) % 64) dict += ' ';
  dict += '\n';
  std::string npy("\x93NUMPY\x01\x00", 8);
  npy += char(dict.size() & 0xff);
  npy += char(dict.size() >> 8);
  npy += dict;
  npy.append(reinterpret_cast<const char*>(m.data()), m.size() * 4);
  const std::string pn = tmp("depth.npy");
  write_bytes(pn, npy);
  CHECK(map_error("'" + pn + "' --mask '" + kMask + "' --camera-info '" + kCam + "'", "npy + mask") < kBoundDeg);
  std::remove(pn.c_str());
}

TEST_CASE("table output, every mode, --picture") {
  const std::string base = "'" + kDepth + "' --mask '" + kMask + "' --camera-info '" + kCam + "'";
  for (const char* mode : {"posterior", "likelihood", "point", "uniform"}) {
    const std::string pic = tmp(std::string(mode) + ".png");
    const Run r = run(base + " --mode " + mode + " --budget 20 --picture '" + pic + "'");
    INFO(mode << " stderr: " << r.err);
    REQUIRE(r.rc == 0);
    CHECK(r.out.find("class    car") != std::string::npos);
    CHECK(r.out.find("MAP") != std::string::npos);
    CHECK(r.out.find("MLE") != std::string::npos);
    CHECK(r.out.find(std::string("mode ") + mode) != std::string::npos);
    const std::string png = slurp(pic);
    CHECK(png.size() > 1000);
    CHECK(png.compare(0, 4, "\x89PNG") == 0);
    std::remove(pic.c_str());
  }
  // A deadline keeps the result so far (1.5 s: well past the network on a
  // sanitizer build, far short of a million steps).
  const Run r = run(base + " --budget 1000000 --deadline-ms 1500 --json");
  REQUIRE(r.rc == 0);
  CHECK(json_string(r.out, "status") == "deadline");
}

TEST_CASE("a class the model gives no pose for: the class, exit code 3; --all-classes a pose") {
  // The default model with car among the classes without a pose.
  hbeo::codegen::WeightsFile wf;
  std::string err;
  REQUIRE(hbeo::codegen::read_weights(HBEO_DEFAULT_MODEL_HBW, &wf, &err));
  wf.set("pose_classes", "airplane,sofa,chair");
  const std::string model = tmp("no_car.hbw");
  REQUIRE(hbeo::codegen::write_weights(model, wf, &err));
  const std::string base = "'" + kDepth + "' --mask '" + kMask + "' --camera-info '" + kCam + "' --model '" + model + "'";
  Run r = run(base);
  INFO("stderr: " << r.err);
  CHECK(r.rc == 3);
  CHECK(r.out.find("class    car") != std::string::npos);
  CHECK(r.out.find("MAP") == std::string::npos);
  CHECK(r.err.find("no pose") != std::string::npos);
  CHECK(r.err.find("'car'") != std::string::npos);
  r = run(base + " --json");
  CHECK(r.rc == 3);
  CHECK(json_string(r.out, "status") == "pose_unsupported");
  CHECK(json_string(r.out, "class") == "car");
  CHECK(r.out.find("\"map\"") == std::string::npos);
  r = run(base + " --all-classes --json --budget 20");
  CHECK(r.rc == 0);
  CHECK(json_string(r.out, "status") == "ok");
  CHECK(json_array(r.out, "R", r.out.find("\"map\":")).size() == 9);
  std::remove(model.c_str());
}

TEST_CASE("bad inputs: one clear line on stderr and a non-zero exit") {
  const std::string cam = " --camera-info '" + kCam + "'";
  const std::string mask = " --mask '" + kMask + "'";
  std::string err;
  // Files made here: a smaller depth image, an empty mask, a depth with no
  // valid pixel, a truncated PNG, a camera_info for another resolution.
  const std::string small = tmp("small.png"), empty = tmp("empty.png"), zero = tmp("zero.png"),
                    trunc = tmp("trunc.png"), cam2 = tmp("cam720.yaml"), garbage = tmp("garbage.hbw");
  std::vector<uint16_t> d16(320 * 240, 1500), z16(640 * 480, 0);
  std::vector<uint8_t> m8(640 * 480, 0);
  REQUIRE(est::write_png16(small, 320, 240, d16.data(), &err));
  REQUIRE(est::write_png8(empty, 640, 480, 1, m8.data(), &err));
  REQUIRE(est::write_png16(zero, 640, 480, z16.data(), &err));
  const std::string png = slurp(kDepth);
  write_bytes(trunc, png.substr(0, png.size() / 2));
  write_bytes(cam2, "width: 1280\nheight: 720\nK: [900, 0, 640, 0, 900, 360, 0, 0, 1]\n");
  write_bytes(garbage, "not a weights file");

  check_refused("/nonexistent/depth.png" + mask + cam, "cannot open");
  check_refused("'" + kMask + "'" + mask + cam, "8-bit PNG");
  check_refused("'" + kCam + "'" + mask + cam, "unsupported depth format");
  check_refused("'" + trunc + "'" + mask + cam, "PNG");
  check_refused("'" + small + "'" + mask + cam, "is 640x480 but the depth image is 320x240");
  check_refused("'" + kDepth + "' --mask '" + empty + "'" + cam, "is empty");
  check_refused("'" + zero + "'" + mask + cam, "no object pixel has valid depth");
  check_refused("'" + kDepth + "'" + mask, "missing intrinsics");
  check_refused("'" + kDepth + "'" + mask + " --fx 525 --fy 525", "missing intrinsics (--cx --cy)");
  check_refused("'" + kDepth + "'" + mask + " --fx 0 --fy 525 --cx 319.5 --cy 239.5", "focal lengths must be positive");
  check_refused("'" + kDepth + "'" + mask + " --fx -525 --fy 525 --cx 319.5 --cy 239.5", "focal lengths must be positive");
  check_refused("'" + kDepth + "'" + mask + " --camera-info '" + cam2 + "'", "is for 1280x720 images");
  check_refused("'" + kDepth + "'" + mask + " --camera-info '" + kMask + "'", "no K:");
  check_refused("'" + kDepth + "'" + cam, "no object given");
  check_refused("'" + kDepth + "' --bbox 0,0,5,5 --depth-range 0.1,0.2" + cam, "within --depth-range");
  check_refused("'" + kDepth + "' --bbox 900,900,5,5" + cam, "outside the 640x480 image");
  // The estimator's own message when begin() refuses the frame.
  check_refused("'" + kDepth + "' --bbox 300,300,1,1" + cam, "bounding box");
  check_refused("'" + kDepth + "'" + mask + cam + " --model '" + garbage + "'", "garbage.hbw");
  check_refused("'" + kDepth + "'" + mask + cam + " --depth-scale 0", "--depth-scale");
  check_refused("'" + kDepth + "'" + mask + cam + " --budget 0", "--budget");
  check_refused("'" + kDepth + "'" + mask + cam + " --mode best", "--mode");
  check_refused("'" + kDepth + "'" + mask + cam + " --bbox 1,2,3", "--bbox");
  check_refused("'" + kDepth + "'" + mask + cam + " --frobnicate", "unknown option");
  check_refused("", "no depth image");
  for (const std::string& p : {small, empty, zero, trunc, cam2, garbage}) std::remove(p.c_str());
}
