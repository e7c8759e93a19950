// hbeo-eval's core: renders held-out objects (orthographic, as in training,
// and a pinhole sensor track), runs every method through hbeo::Estimator, and
// keeps one record per view; aggregate() turns the records into the paper's
// tables (1-3) and the error-against-N curves (figure 3).
#pragma once
#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "angles.h"
#include "hbeo/estimator.h"
#include "hbeo/shape_library.h"
#include "manifest.h"
#include "mesh.h"
#include "sensor.h"
#include "stats.h"
#include "symmetry.h"

namespace hbeo::eval {

// Curves: the error of the method's answer after N = 1..steps anytime steps.
enum Curve : int {
  kPosteriorMap = 0,   // paper eq. 10, Mode::kPosterior
  kPosteriorMle,       // the MLE of the same posterior run (eq. 9)
  kLikelihood,         // Mode::kLikelihood (no raycast): the paper's Likelihood rows
  kMeansFirstMap,      // posterior, first steps = component means
  kDepthResidualMap,   // posterior + depth-residual term
  kMdnOracle,          // closest MDN sample so far (upper bound of any verifier)
  kUniformSdf,         // uniform SO(3) samples scored by e_R alone
  kUniformOracle,      // closest uniform sample so far
  kKnownShapeMap,      // posterior with the object's own voxels as the verifier's shape
  kPerspectiveMap,     // posterior with the perspective verifier (sensor track only)
  kSdfWeightMap,       // posterior with the silhouette term weighted (Options::sdf_weight)
  kMirrorTtaMap,       // posterior with test-time mirroring (Options::mirror_tta)
  kMirrorDepthMap,     // posterior with test-time mirroring and the depth-residual term
  kKnownFullMap,       // kMirrorDepthMap with the object's own voxels as the verifier's shape
  kKnownPerspMap,      // known shape with the perspective verifier (sensor track only)
  kMirrorDepthPerspMap,  // kMirrorDepthMap with the perspective verifier (sensor track only)
  kCompletionMap,      // posterior, its top 16 re-ranked by the shape-completion residual (Options::completion)
  kMirrorDepthCompletionMap,  // kMirrorDepthMap with the completion re-ranking of its top 16
  kDefaultMap,         // the estimator's defaults, Options() (the default row)
  kKnownDefaultMap,    // Options() with the object's own voxels as the verifier's shape
  kRectifyMap,         // posterior on the rectified pinhole crop (Options::rectify; sensor track only)
  kRectifyOracle,      // closest MDN sample of that run (the proposals on the rectified crop)
  kNumCurves
};
const char* curve_name(int c);  // JSON key

// Predictions whose azimuth / elevation enter table 3 (at N = steps).
enum Pred : int { kPredRegression = 0, kPredLikelihood, kPredPosterior, kPredMeansFirst,
                  kPredDepthResidual, kPredKnownShape, kPredPerspective, kPredMirrorTta,
                  kNumPred };
const char* pred_name(int p);

struct EvalObject {
  std::string name, cls;
  std::string source, family;  // the manifest's columns (empty: none, e.g. a test's object)
  data::Mesh mesh;          // canonical frame, longest half-extent 0.5 (normalize_canonical)
  double metric_scale = 1;  // metres per canonical unit (longest extent in metres)
};

struct EvalOptions {
  int views_per_object = 100;
  uint64_t seed = 1;
  bool ortho = true, sensor = true;
  int steps = 100;
  int render_res = 160;  // the data pipeline's defaults (pipeline.h BuildOptions)
  double window = 1.8;
  data::SensorParams sensor_params;
  bool progress = true;
  // Objects of this manifest split: the test split for the report; the val
  // split to choose options without looking at the test objects.
  data::Split split = data::Split::kTest;
  // The depth-residual ablation's parameters (hbeo::Options).
  float depth_residual_weight = Options{}.depth_residual_weight;
  float depth_residual_clip = Options{}.depth_residual_clip;
  // The silhouette-weight ablation's weight (hbeo::Options::sdf_weight).
  float sdf_weight = 2.0f;
  // The default rows' top k (hbeo::Options::top_k, which the completion
  // phase re-ranks): Options()'s own unless set, to weigh another on val.
  int default_top_k = Options{}.top_k;
  // The default rows' rectification and perspective verifier
  // (hbeo::Options::rectify, ::perspective): Options()'s own unless set.
  bool default_rectify = Options{}.rectify;
  bool default_perspective = Options{}.perspective;
  // The default rows' completion weight (hbeo::Options::completion_weight;
  // 0 re-ranks the top k by the completion residual alone).
  float default_completion_weight = Options{}.completion_weight;
  // The default rows' depth-residual weight (hbeo::Options::depth_residual_weight).
  float default_depth_residual_weight = Options{}.depth_residual_weight;
  // The default rows' refinement (hbeo::Options::refine_steps, ::refine_step_deg).
  int default_refine_steps = Options{}.refine_steps;
  float default_refine_step_deg = Options{}.refine_step_deg;
  bool default_refine_completed = Options{}.refine_completed;
  // The default row's shape library (hbeo::Estimator::set_shape_library;
  // hbeo-eval --default-shape-library train, library.h), or null: none, as
  // Options() alone. default_library_name says where it came from.
  int default_retrieval_candidates = Options{}.retrieval_candidates;  // hbeo::Options::retrieval_candidates
  float default_top_k_separation_deg = Options{}.top_k_separation_deg;  // hbeo::Options::top_k_separation_deg
  const ShapeLibrary* default_library = nullptr;
  const std::vector<std::string>* default_library_names = nullptr;  // one per exemplar
  std::string default_library_name;
};

struct ViewRecord {
  std::string object, cls, track;
  std::string source, family;  // the object's (EvalObject), for the per-source and per-family groups
  double metric_size_m = 0;    // the object's longest extent in metres (EvalObject::metric_scale)
  int object_index = 0, view = 0;
  uint64_t seed = 0;
  float R_true[9] = {};
  Angles truth{};
  double distance_m = 0, fill = 0;  // sensor track only
  bool off_centre = false;
  bool ok = false;
  std::string error;  // status message of the first failing method
  double err_regression = -1, err_mdn_mean = -1, err_mdn_mean_mirror = -1;
  std::vector<float> curve[kNumCurves];  // degrees, index N - 1
  // Thread CPU seconds: begin() + N steps, index N - 1; point estimates one value.
  std::vector<float> time[kNumCurves];
  double time_regression = -1, time_mdn_mean = -1, time_mdn_mean_mirror = -1;
  // The object's rotation symmetry (symmetry.h) and the symmetry-aware
  // errors beside the plain ones: min over g in G of angle(R_est, R_true g),
  // never above the plain error; equal to it for group none.
  Symmetry sym;
  double sym_err_regression = -1, sym_err_mdn_mean = -1, sym_err_mdn_mean_mirror = -1;
  std::vector<float> sym_curve[kNumCurves];  // degrees, index N - 1
  Angles pred[kNumPred]{};
  bool has_pred[kNumPred] = {};
  int mle_mismatch = 0;  // steps where the likelihood run's MLE differs from the posterior run's
  // The default run's predicted class, and whether the model gives it no
  // pose (ModelDesc::no_pose_classes): with Options() as a user runs it,
  // such a view gets Status::kPoseUnsupported. Every row is measured with
  // Options::pose_classes_only off, so these views have errors too.
  std::string pred_cls;
  bool pred_no_pose = false;
  // With a default-row shape library: the exemplar its estimate raycast
  // (EvalOptions::default_library_names), empty when none.
  std::string exemplar;
  float exemplar_iou = 0.0f;
};

// A view worth drawing as the paper's figure 2: crop depth and SDF of the
// input, of a good candidate (the MAP) and of a poor one (the worst sample).
struct FigureExample {
  bool valid = false;
  std::string object, cls;
  int object_index = 0, view = 0, crop = 0;
  double good_err = 0, poor_err = 0;
  std::vector<float> depth[3], sdf[3];  // input, good, poor
  std::vector<uint8_t> mask[3];
};

struct AnytimeRun;

class Evaluator {
 public:
  // mdn must have an mdn head; regression may be null (the HBEO rows are then empty).
  Evaluator(const ModelDesc* mdn, const ModelDesc* regression, const EvalOptions& o);
  ~Evaluator();
  bool init(std::string* error);
  // All views of one object on the enabled tracks, appended to *out. False
  // only for a broken object (mesh cannot be rendered); per-view failures are
  // records with ok = false.
  bool evaluate_object(const EvalObject& obj, int object_index, std::vector<ViewRecord>* out,
                       std::string* error);
  const FigureExample& figure() const { return fig_; }
  // Called after each view (progress reporting).
  void (*on_view)(void* ctx) = nullptr;
  void* on_view_ctx = nullptr;

 private:
  struct Slot;
  // Draws one view at true rotation R into *v (filling the track's fields
  // of *r); false rejects it (r->error says why) and the loop redraws.
  using ViewDraw = std::function<bool(const std::array<double, 9>& R, data::SplitMix* rng,
                                      ViewRecord* r, View* v)>;
  void view_loop(const char* track, uint64_t salt, int object_index, const EvalObject& obj,
                 const ViewDraw& draw, std::vector<ViewRecord>* out);
  void run_view(const View& v, ViewRecord* r);
  void run_point(Slot* s, const View& v, ViewRecord* r, double* err, double* sym_err, double* t,
                 int pred);
  void run_anytime(const AnytimeRun& run, const View& v, ViewRecord* r,
                   std::vector<int>* post_mle_step);
  void keep_figure(const Slot& s, const ViewRecord& r, float good, float worst,
                   const float worst_r[3]);
  static void mark_failed(const Slot* s, ViewRecord* r);
  const ModelDesc* mdn_;
  const ModelDesc* reg_;
  EvalOptions o_;
  std::vector<Slot*> slots_;
  FigureExample fig_;
  const kernels::VoxelGrid* known_ = nullptr;  // the current object's voxels (known-shape rows)
  Symmetry sym_;  // the current object's symmetry, detected from the same voxels
};

// The directory a manifest's relative paths start from ("." for a bare name).
std::string manifest_dir(const std::string& manifest);

// One manifest row's mesh, loaded (from the package cache where the row names
// a package) and normalised to the canonical frame, with its name, class,
// source, family and metric scale; false with a message when it cannot be.
bool load_object(const data::ManifestEntry& e, const std::string& cache, const std::string& base,
                 EvalObject* o, std::string* error);

// Test objects of the manifest whose class is in classes (all if empty),
// loaded and normalised. Objects that fail to load are listed in *skipped.
bool load_test_objects(const std::string& manifest, const std::string& cache, data::Split split,
                       const std::vector<std::string>& classes, std::vector<EvalObject>* out,
                       std::vector<std::string>* skipped, std::string* error);

// ---- aggregation -----------------------------------------------------------
struct Row {
  std::string method;  // table label
  std::string key;     // JSON key
  int n_steps;         // 0 for point estimates
  std::map<std::string, Summary> per_class;  // class -> summary; "all" and "paper classes" too
  double runtime_median_s = -1;
  // The same errors grouped by the object's source and by its family (key
  // "class/family"); only records that name them.
  std::map<std::string, Summary> per_source, per_family;
  // Per class (as per_class) the same views' symmetry-aware errors.
  std::map<std::string, Summary> sym_per_class;
};

struct ChairBins {  // table 3
  std::string method;
  int n = 0;
  double az[4] = {}, el[3] = {};  // azimuth 4/8/12/24 bins, elevation 4/6/12 bins
};

struct CurveStats {  // figure 3
  std::vector<double> mean, lo, hi;  // index N - 1
};

// One object's evaluated views at N = steps: where a class's error comes
// from (a few objects flipped end for end, or every object a little off).
struct ObjectStats {
  std::string object, cls;
  std::string source, family;
  double metric_size_m = 0;
  int views = 0;
  double posterior_mean = 0, posterior_gross = 0;  // eq. 10: mean error, share > 15°
  double posterior_flip = 0;                       // share > 90°
  double known_shape_mean = -1, mdn_oracle_mean = -1;  // -1: the row was not run
  Symmetry sym;                                        // detected from the object's voxels
  double posterior_sym_mean = 0, posterior_sym_gross = 0;  // the symmetry-aware error of eq. 10
};

// One group of objects (a class, a source or a family) on one track: how
// many objects and views, and the metric sizes (longest extent) of its
// objects with at least one evaluated view and of those with none.
struct GroupStats {
  std::string name;  // class, source, or "class/family"
  std::string cls;   // its classes, comma-separated in first-seen order
  int objects = 0, views = 0, failed = 0;
  int objects_unevaluated = 0;                          // objects none of whose views ran
  double size_lo_m = -1, size_hi_m = -1;                // evaluated objects (-1: none)
  double unevaluated_size_lo_m = -1, unevaluated_size_hi_m = -1;
};

// The column of the paper's four classes together (car, airplane, sofa,
// chair) beside "all": present when the track has a class of each kind.
constexpr const char* kPaperClasses = "paper classes";
bool is_paper_class(const std::string& cls);

// Per class, the default run's classification: views, views classified as
// their own class, and views classified as a class the model gives no pose.
struct ClassAnswers {
  int views = 0, correct = 0, no_pose = 0;
};

struct TrackAggregate {
  std::string track;
  std::map<std::string, ClassAnswers> answers;  // class ("all", "paper classes" too) -> counts
  // In first-seen order, then "paper classes" (when the track has both
  // paper and other classes), then "all".
  std::vector<std::string> classes;
  std::map<std::string, int> views, failed;
  std::vector<Row> rows;
  std::map<std::string, std::vector<ChairBins>> bins;  // class -> rows (chair only by default)
  std::map<std::string, std::map<int, CurveStats>> curves;  // class -> curve id -> stats
  double mle_mismatch_rate = 0;
  // Per object, grouped by class in `classes` order, highest posterior mean
  // first within a class (ties: object name).
  std::vector<ObjectStats> objects;
  // Per class (in `classes` order, without "all"), per source and per family
  // (first-seen order; empty when no record names one).
  std::vector<GroupStats> class_groups, sources, families;
};

constexpr int kBinsAz[4] = {4, 8, 12, 24};
constexpr int kBinsEl[3] = {4, 6, 12};

TrackAggregate aggregate(const std::vector<ViewRecord>& records, const std::string& track,
                         int steps, const std::vector<std::string>& bin_classes = {"chair"});

}  // namespace hbeo::eval
