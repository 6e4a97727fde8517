#include "swarmcap/track/tracker.h"

#include <fmt/core.h>

#include <algorithm>
#include <deque>
#include <chrono>
#include <limits>
#include <memory>
#include <cmath>
#include <string>

#include "swarmcap/body/kinematics.h"
#include "swarmcap/likelihood/fast_log.h"
#include "swarmcap/likelihood/stage_evaluator.h"
#include "swarmcap/track/limb_hypotheses.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/random.h"

namespace swarmcap {
namespace {

// A proposed pose replaces the search's only when it costs less than this
// share of the search's cost. TrackTake's proposals (the labeller's poses):
// every cheaper one since the labeller models the subject's extra points
// (session 10; before, on the clean Plug-in Gait walk, its proposals that
// cost up to 10 % less were farther from the truth, 3.5 -> 6.8 mm, and 0.9
// was used; now 1.0 takes that walk 3.52 -> 3.46 mm and the noisy takes
// down, but the noisy CMU punch on pear16 9.9 -> 11.2 mm: docs/RESULTS.md).
// The opt-in point fit (ProposePointFit) keeps 0.9, as measured.
constexpr double kLabellerProposalRatio = 1.0;
constexpr double kPointFitProposalRatio = 0.9;

// Frames whose lowest cost is the recovery's reference.
constexpr int kRecoveryWindow = 10;

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// TrackerOptions::proposals_first on the tracker's current frame: the
// proposal clamped, scored and refined into *est; true when it is trusted
// without a search (the body and every limb supported, its cost at most
// recovery_ratio x `reference` + recovery_margin, `reference` finite).
// `data` is scratch.
bool TrustedProposal(Tracker& tracker, const BodyModel& model, Eigen::VectorXd q, double reference,
                     BodyData* data, FrameEstimate* est) {
  const TrackerOptions& o = tracker.options();
  model.ClampToLimits(&q);
  double cost = tracker.Cost(q);
  est->evaluations = 1;
  if (o.refine) {
    tracker.Refine(&q, &cost);
    ++est->evaluations;
  }
  est->q = std::move(q);
  est->fitness = cost;
  if (!std::isfinite(reference) || !(cost <= o.recovery_ratio * reference + o.recovery_margin)) return false;
  ForwardKinematics(model, est->q, data);
  const FrameQuality quality = AssessFrame(model, tracker.observations(), data->markers, o.quality);
  if (quality.lost || !quality.unsupported.empty()) return false;
  est->proposal_won = true;
  est->searched = false;
  return true;
}

}  // namespace

const char* TrackInputName(TrackInput input) {
  return input == TrackInput::kPoints ? "points" : "detections";
}

const std::vector<TrackerAlgorithm>& TrackerAlgorithms() {
  // name, optimizer, staged, unstaged iterations, keeps particles, needs pagmo
  static const std::vector<TrackerAlgorithm> kAlgorithms = {
      {"apso", "apso", true, 10, false, false},
      {"classic-pso", "pso", true, 10, false, false},
      {"pso", "apso", false, 10, false, false},
      {"pf", "pf", false, 1, true, false},
      {"apf", "apf", false, 5, true, false},
      {"pa", "pa", false, 5, false, false},
      {"pagmo-pso", "pagmo-pso", true, 10, false, true},
      {"pagmo-cmaes", "pagmo-cmaes", true, 10, false, true},
      {"pagmo-pso-unstaged", "pagmo-pso", false, 10, false, true},
      {"pagmo-cmaes-unstaged", "pagmo-cmaes", false, 10, false, true},
  };
  return kAlgorithms;
}

const TrackerAlgorithm* FindTrackerAlgorithm(const std::string& name) {
  for (const TrackerAlgorithm& a : TrackerAlgorithms()) {
    if (name == a.name) return &a;
  }
  return nullptr;
}

std::string TrackerAlgorithmNames() {
  std::string names;
  for (const TrackerAlgorithm& a : TrackerAlgorithms()) names += (names.empty() ? "" : ", ") + std::string(a.name);
  return names;
}

bool TrackerAlgorithmAvailable(const TrackerAlgorithm& algorithm) {
  return !algorithm.needs_pagmo || HavePagmo();
}

bool TrackerOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  const TrackerAlgorithm* a = FindTrackerAlgorithm(algorithm);
  if (a == nullptr) return fail("algorithm must be one of " + TrackerAlgorithmNames() + ", got '" + algorithm + "'");
  if (!TrackerAlgorithmAvailable(*a)) return fail(PagmoMissingMessage("algorithm '" + algorithm + "'"));
  std::string sub;
  if (!likelihood.IsValid(&sub)) return fail("likelihood: " + sub);
  if (input == TrackInput::kPoints && likelihood.type == "epipolar") {
    return fail("the epipolar likelihood scores 2-D detections; input points takes the 3-D likelihood");
  }
  if (input == TrackInput::kDetections && likelihood.type == "points") {
    return fail("the points likelihood scores 3-D points; it needs input points");
  }
  if (proposals_first && a->keeps_particles) {
    return fail("proposals first skips searches: not for the algorithm '" + algorithm +
                "', whose particle set carries between frames");
  }
  if (!FindConfigPreset(config)) {
    return fail("unknown config '" + config + "' (known: " + ConfigPresetNames() + ")");
  }
  for (int s = 0; s < kNumPartitions; ++s) {
    if (particles[s] < 0) return fail(std::string("particles of stage ") + kStageNames[s] + " must be >= 1");
    if (iterations[s] < 0) return fail(std::string("iterations of stage ") + kStageNames[s] + " must be >= 1");
  }
  if (!(sigma_angle_rad > 0.0) || !std::isfinite(sigma_angle_rad)) return fail("sigma_angle_rad must be > 0");
  if (!(sigma_translation_m > 0.0) || !std::isfinite(sigma_translation_m)) {
    return fail("sigma_translation_m must be > 0");
  }
  if (!(p0_scale >= 0.0) || !std::isfinite(p0_scale)) return fail("p0_scale must be >= 0 (0 = automatic)");
  if (prediction != "zero-velocity" && prediction != "constant-velocity") {
    return fail("prediction must be zero-velocity or constant-velocity, got '" + prediction + "'");
  }
  if (!(velocity_factor >= 0.0 && velocity_factor <= 1.0)) return fail("velocity_factor must be in [0, 1]");
  if (!(root_refine_factor > 0.0 && root_refine_factor <= 1.0)) {
    return fail("root_refine_factor must be in (0, 1]");
  }
  if (!(point_prior_weight >= 0.0) || !std::isfinite(point_prior_weight)) {
    return fail("point_prior_weight must be >= 0");
  }
  if (!(point_prior_scale_m > 0.0) || !std::isfinite(point_prior_scale_m)) {
    return fail("point_prior_scale_m must be > 0");
  }
  if (recenter_min_points < 1) return fail("recenter_min_points must be >= 1");
  if (recenter_iterations < 1) return fail("recenter_iterations must be >= 1");
  if (!(recenter_max_pair_m > 0.0) || !std::isfinite(recenter_max_pair_m)) {
    return fail("recenter_max_pair_m must be > 0");
  }
  if (!(point_prior_full_points >= 1.0) || !std::isfinite(point_prior_full_points)) {
    return fail("point_prior_full_points must be >= 1");
  }
  if (!(motion_prior_weight >= 0.0) || !std::isfinite(motion_prior_weight)) {
    return fail("motion_prior_weight must be >= 0");
  }
  if (!(motion_prior_scale_m > 0.0) || !std::isfinite(motion_prior_scale_m)) {
    return fail("motion_prior_scale_m must be > 0");
  }
  if (!(motion_velocity_factor >= 0.0 && motion_velocity_factor <= 1.0)) {
    return fail("motion_velocity_factor must be in [0, 1]");
  }
  if (!std::isfinite(noise_px)) return fail("noise_px must be a number (< 0: auto, 0: off)");
  if (!noise.IsValid(&sub)) return fail(sub);
  if (refine && !refine_options.IsValid(&sub)) return fail(sub);
  if (recovery_sweeps < 0) return fail("recovery_sweeps must be >= 0");
  if (!(recovery_ratio >= 1.0) || !std::isfinite(recovery_ratio)) return fail("recovery_ratio must be >= 1");
  if (!(recovery_margin >= 0.0) || !std::isfinite(recovery_margin)) return fail("recovery_margin must be >= 0");
  if (!(recovery_sigma_scale > 0.0) || !std::isfinite(recovery_sigma_scale)) {
    return fail("recovery_sigma_scale must be > 0");
  }
  if (!quality.IsValid(&sub)) return fail(sub);
  if (reinit_interval < 1) return fail("reinit_interval must be >= 1");
  if (threads < 1) return fail("threads must be >= 1");
  if (init != "truth" && init != "auto" && init != "pose") {
    return fail("init must be truth, auto or pose, got '" + init + "'");
  }
  if (init == "pose" && (init_pose.size() != kNumBodyParams || !init_pose.allFinite())) {
    return fail("init pose needs " + std::to_string(kNumBodyParams) + " finite pose values");
  }
  if (!auto_init.IsValid(&sub)) return fail("auto init: " + sub);
  return CheckUpperBounds(error);
}

// The upper ends of the ranges in docs/FORMATS.md ("Numeric arguments"):
// no value a user types makes a run hang, allocate without bound or
// overflow. The flags named are those of `swarmcap track`.
bool TrackerOptions::CheckUpperBounds(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  auto in = [](double x, double lo, double hi) { return x >= lo && x <= hi; };
  if (threads > kMaxThreads) {
    return fail(fmt::format("--threads must be in [1, {}], got {}", kMaxThreads, threads));
  }
  for (int s = 0; s < kNumPartitions; ++s) {
    if (particles[s] > kMaxParticles) {
      return fail(fmt::format("--particles (stage {}) must be in [1, {}], got {}", kStageNames[s], kMaxParticles,
                              particles[s]));
    }
    if (iterations[s] > kMaxIterations) {
      return fail(fmt::format("--iterations (stage {}) must be in [1, {}], got {}", kStageNames[s], kMaxIterations,
                              iterations[s]));
    }
  }
  long budget = 0;
  for (const StageBudget& b : Budgets()) budget += b.evaluations();
  if (budget > kMaxEvaluationsPerFrame) {
    return fail(fmt::format("particles x iterations over the stages is {} evaluations per frame, more than the "
                            "limit of {}",
                            budget, kMaxEvaluationsPerFrame));
  }
  if (!in(sigma_angle_rad, 0, 10)) return fail("--sigma-angle-rad must be in (0, 10]");
  if (!in(sigma_translation_m, 0, 10)) return fail("--sigma-translation-m must be in (0, 10]");
  if (!in(p0_scale, 0, 100)) return fail("--p0-scale must be in [0, 100]");
  if (!in(point_prior_weight, 0, 1e6)) return fail("--point-prior must be in [0, 1e6]");
  if (!in(motion_prior_weight, 0, 1e6)) return fail("--motion-prior must be in [0, 1e6]");
  if (!in(motion_prior_scale_m, 0, 10)) return fail("--motion-prior-scale-m must be in (0, 10]");
  if (!(noise_px <= 1000)) return fail("--noise-px must be auto or in [0, 1000]");
  if (!in(likelihood.gate_px, 0, 1e4)) return fail("--gate-px must be in (0, 10000]");
  if (!in(likelihood.kernel_scale_px, 0, 1e4)) return fail("--kernel-scale-px must be in (0, 10000]");
  if (!in(likelihood.epipolar_weight, 0, 1e6)) return fail("--epipolar-weight must be in [0, 1e6]");
  if (refine_options.max_iterations > 1000) return fail("--refine-iterations must be in [1, 1000]");
  if (!in(refine_options.gate_px, 0, 1e4)) return fail("--refine-gate-px must be in (0, 10000]");
  if (!in(refine_options.huber_px, 0, 1e4)) return fail("--refine-kernel-px must be in (0, 10000]");
  if (recovery_sweeps > 100) return fail("--recovery-sweeps must be in [0, 100]");
  if (!in(recovery_ratio, 1, 1e6)) return fail("--recovery-ratio must be in [1, 1e6]");
  if (auto_init.yaw_hypotheses > 360) return fail("--init-hypotheses must be in [1, 360]");
  if (auto_init.rounds > 100) return fail("--init-rounds must be in [1, 100]");
  if (auto_init.final_rounds > 100) return fail("--init-final-rounds must be in [0, 100]");
  if (!in(auto_init.start_sigma_scale, 1, 100)) return fail("--init-sigma-scale must be in [1, 100]");
  if (!(auto_init.wide_gate_px <= 1e4)) return fail("--init-gate-px must be at most 10000 (<= 0: unchanged)");
  if (!in(auto_init.point_prior_weight, 0, 1e6)) return fail("--init-point-weight must be in [0, 1e6]");
  return true;
}

TrackerOptions TrackerOptions::Paper(TrackerOptions base) {
  base.prediction = "zero-velocity";
  base.include_center = false;
  base.point_prior_weight = 0.0;
  base.refine = false;
  base.recovery_sweeps = 0;
  base.reinit = false;
  base.noise_px = 0.0;
  base.recenter = false;
  base.point_fit_proposal = false;
  base.proposals_first = false;
  base.motion_prior_weight = 0.0;
  base.limb_hypotheses = false;
  return base;
}

TrackerOptions TrackerOptions::Paper() { return Paper(TrackerOptions()); }

StageBudgets TrackerOptions::Budgets() const {
  const ConfigPreset* preset = FindConfigPreset(config);
  SWARMCAP_CHECK_MSG(preset != nullptr, "unknown config " + config);
  StageBudgets b = preset->stages;
  for (int s = 0; s < kNumPartitions; ++s) {
    if (particles[s] > 0) b[s].particles = particles[s];
    if (iterations[s] > 0) b[s].iterations = iterations[s];
  }
  return b;
}

bool TrackerOptions::Staged() const { return FindTrackerAlgorithm(algorithm)->staged; }

StageBudget TrackerOptions::UnstagedBudget() const {
  long total = 0;
  for (const StageBudget& b : Budgets()) total += b.evaluations();
  const int iters = FindTrackerAlgorithm(algorithm)->unstaged_iterations;
  StageBudget b{static_cast<int>(std::max(1L, total / iters)), iters};
  if (particles[0] > 0) b.particles = particles[0];
  if (iterations[0] > 0) b.iterations = iterations[0];
  return b;
}

std::string TrackerOptions::OptimizerName() const { return FindTrackerAlgorithm(algorithm)->optimizer; }

double TrackerOptions::P0Scale(double fps) const {
  if (p0_scale > 0.0) return p0_scale;
  return fps <= 12.5 ? 2.0 : 1.0;
}

// Routes each thread's calls to its own StageEvaluator.
class Tracker::StageObjective : public Objective {
 public:
  explicit StageObjective(Tracker& tracker) : tracker_(tracker) {}
  double Evaluate(const Eigen::VectorXd& x, int thread) override {
    StageEvaluator& e = *tracker_.evaluators_[thread];
    double cost = e.Evaluate(x);
    if (tracker_.prior_.active()) cost += tracker_.prior_stages_[thread].Cost(tracker_.prior_, e.last_data().markers);
    if (tracker_.motion_prior_.active()) {
      cost += tracker_.motion_prior_.Cost(e.last_data().markers, tracker_.motion_markers_[tracker_.stage_]);
    }
    return cost;
  }

 private:
  Tracker& tracker_;
};

void Tracker::SetPointPrior(const Eigen::Matrix3Xd& points, double scale_m, double weight) {
  SWARMCAP_CHECK(scale_m > 0.0);
  prior_.Set(points, scale_m, weight, options_.point_prior_full_points);
}

namespace {

// The options as the tracker runs them: on 3-D points, the 3-D likelihood.
TrackerOptions ForInput(TrackerOptions o) {
  if (o.input == TrackInput::kPoints) o.likelihood.type = "points";
  return o;
}

}  // namespace

Tracker::Tracker(const BodyModel& model, const Rig& rig, double fps, const TrackerOptions& options)
    : model_(model), rig_(rig), fps_(fps), base_options_(ForInput(options)), options_(ForInput(options)) {
  std::string error;
  if (!options.IsValid(&error)) throw UsageError(error);
  if (!(fps > 0.0) || !std::isfinite(fps)) throw InputError("take.json", 0, "fps", "the frame rate must be > 0");
  if (rig.num_cameras() < 2) {
    throw InputError("cameras.json", 0, "cameras", "the tracker needs at least 2 calibrated views");
  }
  budgets_ = options.Budgets();
  p0_scale_ = options.P0Scale(fps);
  const double f = std::sqrt(p0_scale_);
  sigma_ = Eigen::VectorXd::Constant(kNumBodyParams, f * options.sigma_angle_rad);
  sigma_.head<3>().setConstant(f * options.sigma_translation_m);

  likelihood_ = MakeLikelihood(options_.likelihood);
  optimizer_ = MakeOptimizer(options.OptimizerName());
  obs_.SetRig(rig);
  // The robust likelihood's gate: NearestWithin's gated-grid fast path.
  likelihood_->ConfigureObservations(&obs_);

  const JointLimits& limits = model.limits();
  const bool bounded = !limits.IsUnbounded();
  const int torso = model.PartitionIndex(kStageNames[0]);
  SWARMCAP_CHECK(torso >= 0);
  const std::vector<int>& root_params = model.partitions()[torso].params;
  if (!options.Staged()) {
    num_stages_ = 1;
    budgets_ = StageBudgets{};
    budgets_[0] = options.UnstagedBudget();
  }
  for (int s = 0; s < num_stages_; ++s) {
    Stage& st = stages_[s];
    std::vector<double> sd;
    if (s > 0 && options.refine_root) {
      for (int i : root_params) {
        st.params.push_back(i);
        sd.push_back(options.root_refine_factor * sigma_[i]);
      }
    }
    // Stage s searches partition s; an unstaged search takes every
    // partition's parameters, in stage order.
    const int first = num_stages_ == 1 ? 0 : s;
    const int last = num_stages_ == 1 ? kNumPartitions - 1 : s;
    for (int k = first; k <= last; ++k) {
      const int p = model.PartitionIndex(kStageNames[k]);
      SWARMCAP_CHECK_MSG(p >= 0, std::string("the body model has no partition ") + kStageNames[k]);
      for (int i : model.partitions()[p].params) {
        st.params.push_back(i);
        sd.push_back(sigma_[i]);
      }
    }
    const int n = static_cast<int>(st.params.size());
    st.sigma = Eigen::Map<const Eigen::VectorXd>(sd.data(), n);
    if (bounded) {
      st.lower.resize(n);
      st.upper.resize(n);
      for (int k = 0; k < n; ++k) {
        st.lower[k] = limits.lower[st.params[k]];
        st.upper[k] = limits.upper[st.params[k]];
      }
    }
  }
  if (num_stages_ == kNumPartitions) {
    for (int s = 0; s < num_stages_; ++s) motion_markers_[s] = LimbMotionMarkers(model_, kStageNames[s]);
  }
  refine_data_ = std::make_unique<BodyData>(model_);
  for (int t = 0; t < options.threads; ++t) {
    evaluators_.push_back(std::make_unique<StageEvaluator>(model_, *likelihood_, obs_));
  }
  prior_stages_.resize(options.threads);
}

Tracker::~Tracker() = default;

TrackerOptions NoiseScaledOptions(const TrackerOptions& base, double noise_px, double m_per_px) {
  TrackerOptions o = base;
  if (!(noise_px > 0.0)) return o;
  auto raise = [](double* value, double floor_value) { *value = std::max(*value, floor_value); };
  const double s = noise_px;
  raise(&o.likelihood.kernel_scale_px, 1.25 * s);
  raise(&o.likelihood.gate_px, 6.0 * s);
  TriangulationOptions& t = o.auto_init.triangulation;
  raise(&t.epipolar_threshold_px, 4.0 * s);
  raise(&t.reprojection_threshold_px, 2.5 * s);
  raise(&o.refine_options.gate_px, 5.0 * s);
  raise(&o.refine_options.huber_px, 1.0 * s);
  raise(&o.quality.match_px, 3.0 * s);
  if (m_per_px > 0.0) raise(&o.point_prior_scale_m, 2.0 * s * m_per_px);
  if (m_per_px > 0.0) raise(&o.motion_prior_scale_m, 6.0 * s * m_per_px);
  return o;
}

double MetresPerPixel(const Rig& rig, const Eigen::Vector3d& x) {
  double sum = 0.0;
  int n = 0;
  for (const Camera& cam : rig.cameras) {
    const double z = cam.R.row(2).dot(x) + cam.t.z();
    if (!(z > kMinDepthM)) continue;
    sum += z / cam.K(0, 0);
    ++n;
  }
  return n > 0 ? sum / n : 0.0;
}

void Tracker::SetNoisePx(double noise_px, double m_per_px) {
  noise_px_ = noise_px > 0.0 ? noise_px : 0.0;
  TrackerOptions next = NoiseScaledOptions(base_options_, noise_px_, m_per_px);
  const LikelihoodOptions& a = next.likelihood;
  const LikelihoodOptions& b = options_.likelihood;
  const bool rebuild = a.gate_px != b.gate_px || a.kernel_scale_px != b.kernel_scale_px;
  options_ = std::move(next);
  if (!rebuild) return;
  likelihood_ = MakeLikelihood(options_.likelihood);
  likelihood_->ConfigureObservations(&obs_);
  for (auto& e : evaluators_) e = std::make_unique<StageEvaluator>(model_, *likelihood_, obs_);
}

void Tracker::ResetOptimizer() { optimizer_->Reset(); }

void Tracker::SetFrame(const Detections& detections, int frame) {
  if (detections.num_views() != rig_.num_cameras()) {
    throw InputError("detections.csv", 0, "view",
                     "the detections have " + std::to_string(detections.num_views()) + " views but the rig has " +
                         std::to_string(rig_.num_cameras()) + " cameras");
  }
  SWARMCAP_CHECK(frame >= 0 && frame < detections.num_frames());
  obs_.SetFrame(detections, frame);
  frame_points_ready_ = false;
  if (options_.point_prior_weight > 0.0) {
    SetPointPrior(PointPositions(frame_points()), options_.point_prior_scale_m, options_.point_prior_weight);
  }
}

void Tracker::SetFrame(const Eigen::Matrix3Xd& points, int frame) {
  SWARMCAP_CHECK(frame >= 0);
  if (!points.allFinite()) {
    throw InputError("points.csv", 0, "x", "frame " + std::to_string(frame) + " has a non-finite point");
  }
  obs_.SetPoints(points);
  frame_points_ready_ = false;
  if (options_.point_prior_weight > 0.0) SetPointPrior(points, options_.point_prior_scale_m, options_.point_prior_weight);
}

void Tracker::SetMotionPrior(const Eigen::Matrix3Xd& predicted) {
  motion_prior_.Set(predicted, options_.motion_prior_scale_m, options_.motion_prior_weight);
}

double Tracker::MotionCost(const Eigen::Ref<const Eigen::Matrix3Xd>& markers) const {
  double sum = 0.0;
  for (int s = 0; s < num_stages_; ++s) sum += motion_prior_.Cost(markers, motion_markers_[s]);
  return sum;
}

const std::vector<TriangulatedPoint>& Tracker::frame_points() {
  if (!frame_points_ready_) {
    if (obs_.has_points()) {
      frame_points_.assign(static_cast<size_t>(obs_.num_points()), TriangulatedPoint{});
      for (int k = 0; k < obs_.num_points(); ++k) frame_points_[k].position = obs_.points().col(k);
    } else {
      frame_points_ = TriangulateDetections(obs_, options_.auto_init.triangulation);
    }
    frame_points_ready_ = true;
  }
  return frame_points_;
}

double Tracker::Cost(const Eigen::VectorXd& q) {
  StageEvaluator& e = *evaluators_[0];
  const double cost = e.EvaluateFull(q);
  if (!prior_.active()) return cost;
  return cost + prior_.Cost(e.last_data().markers);
}

double Tracker::SearchStage(int stage, double sigma_scale, uint64_t stream, Eigen::VectorXd* q, long* evaluations) {
  SWARMCAP_CHECK(stage >= 0 && stage < num_stages_);
  SWARMCAP_CHECK(q->size() == kNumBodyParams);
  SWARMCAP_CHECK(sigma_scale > 0.0);
  const Stage& st = stages_[stage];
  stage_ = stage;
  for (size_t t = 0; t < evaluators_.size(); ++t) {
    StageEvaluator& e = *evaluators_[t];
    e.SetStage(st.params);
    e.SetBase(*q);
    if (prior_.active()) prior_stages_[t].SetBase(prior_, e.last_data().markers, e.free_markers());
  }
  SearchSpace space;
  space.center = *q;
  space.params = st.params;
  space.sigma = sigma_scale * st.sigma;
  space.lower = st.lower;
  space.upper = st.upper;
  OptimizerOptions oo;
  oo.particles = budgets_[stage].particles;
  oo.iterations = budgets_[stage].iterations;
  oo.threads = options_.threads;
  oo.include_center = options_.include_center;
  oo.seed = DeriveSeed(options_.seed, {stream, static_cast<uint64_t>(stage)});
  StageObjective objective(*this);
  OptimizerSummary summary = optimizer_->Minimize(objective, space, oo);
  if (evaluations) *evaluations += summary.evaluations;
  *q = std::move(summary.best);
  return summary.best_cost;
}

SweepResult Tracker::Sweep(const Eigen::VectorXd& start, double sigma_scale, uint64_t stream) {
  SWARMCAP_CHECK(start.size() == kNumBodyParams);
  SweepResult out;
  out.q = start;
  for (int s = 0; s < num_stages_; ++s) {
    const auto t0 = std::chrono::steady_clock::now();
    out.cost = SearchStage(s, sigma_scale, stream, &out.q, &out.evaluations);
    out.stage_cost[s] = out.cost;
    out.stage_ms[s] = MsSince(t0);
  }
  return out;
}

bool Tracker::Refine(Eigen::VectorXd* q, double* cost) {
  SWARMCAP_CHECK(q->size() == kNumBodyParams);
  Eigen::VectorXd refined = *q;
  if (obs_.has_points()) {
    // 3-D points: articulated ICP within the likelihood's gate.
    refined = FitPoseToPoints(model_, obs_.points(), refined, kPointRefineRounds, options_.likelihood.point_gate_m);
  } else {
    RefinePose(model_, obs_, options_.refine_options, &refined, refine_data_.get());
  }
  model_.ClampToLimits(&refined);
  if (!refined.allFinite()) return false;
  const double c = Cost(refined);
  if (!(c <= *cost)) return false;
  *q = std::move(refined);
  *cost = c;
  return true;
}

bool Tracker::Recenter(Eigen::VectorXd* center, long* evaluations) {
  if (!options_.recenter || !prior_.active() || prior_.num_points() < options_.recenter_min_points) return false;
  Eigen::VectorXd fitted = FitPoseToPoints(model_, prior_.points(), *center, options_.recenter_iterations,
                                           options_.recenter_max_pair_m);
  model_.ClampToLimits(&fitted);
  if (!fitted.allFinite()) return false;
  if (evaluations) *evaluations += 2;
  if (!(Cost(fitted) < Cost(*center))) return false;
  *center = std::move(fitted);
  return true;
}

bool Tracker::ProposePointFit(FrameEstimate* est) {
  const std::vector<TriangulatedPoint>& tp = frame_points();
  if (static_cast<int>(tp.size()) < options_.recenter_min_points) return false;
  Eigen::VectorXd q = FitPoseToPoints(model_, PointPositions(tp), est->q, options_.recenter_iterations,
                                      options_.recenter_max_pair_m);
  if (!q.allFinite()) return false;
  return OfferProposal(std::move(q), kPointFitProposalRatio, est);
}

bool Tracker::OfferProposal(Eigen::VectorXd q, double ratio, FrameEstimate* est) {
  SWARMCAP_CHECK(q.size() == kNumBodyParams);
  model_.ClampToLimits(&q);
  double cost = Cost(q);
  ++est->evaluations;
  if (options_.refine) {
    Refine(&q, &cost);
    ++est->evaluations;
  }
  if (!(cost < ratio * est->fitness)) return false;
  est->q = std::move(q);
  est->fitness = cost;
  est->proposal_won = true;
  return true;
}

FrameEstimate Tracker::TrackFrame(const Detections& detections, int frame, const Eigen::VectorXd& previous) {
  const auto t0 = std::chrono::steady_clock::now();
  SetFrame(detections, frame);
  return TrackCurrentFrame(frame, previous, t0);
}

FrameEstimate Tracker::TrackFrame(const Eigen::Matrix3Xd& points, int frame, const Eigen::VectorXd& previous) {
  const auto t0 = std::chrono::steady_clock::now();
  SetFrame(points, frame);
  return TrackCurrentFrame(frame, previous, t0);
}

FrameEstimate Tracker::TrackCurrentFrame(int frame, const Eigen::VectorXd& previous,
                                         std::chrono::steady_clock::time_point t0) {
  Eigen::VectorXd center = previous;
  long recenter_evaluations = 0;
  const bool recentered = Recenter(&center, &recenter_evaluations);
  SweepResult r = Sweep(center, 1.0, static_cast<uint64_t>(frame));
  FrameEstimate est;
  est.recentered = recentered;
  est.frame = frame;
  est.q = std::move(r.q);
  est.fitness = r.cost;
  est.evaluations = r.evaluations + recenter_evaluations;
  est.stage_ms = r.stage_ms;
  if (options_.refine) {
    const auto t1 = std::chrono::steady_clock::now();
    est.refined = Refine(&est.q, &est.fitness);
    ++est.evaluations;  // the refined pose's cost
    est.refine_ms = MsSince(t1);
  }
  est.ms = MsSince(t0);
  return est;
}

Eigen::VectorXd PredictCenter(const TrackerOptions& options, const BodyModel& model,
                              const Eigen::VectorXd& previous, const Eigen::VectorXd& before_previous) {
  SWARMCAP_CHECK(previous.size() == kNumBodyParams);
  if (options.prediction != "constant-velocity" || before_previous.size() != kNumBodyParams) return previous;
  Eigen::VectorXd center = previous + options.velocity_factor * (previous - before_previous);
  model.ClampToLimits(&center);
  return center;
}

void Tracker::Recover(const Eigen::VectorXd& previous, FrameEstimate* est) {
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < options_.recovery_sweeps; ++k) {
    // Streams above the frames' (frame numbers) and the init's (2^40).
    const uint64_t stream = (uint64_t{1} << 48) + static_cast<uint64_t>(est->frame) * 64 + k;
    SweepResult r = Sweep(k == 0 ? previous : est->q, options_.recovery_sigma_scale, stream);
    est->evaluations += r.evaluations;
    if (options_.refine) {
      Refine(&r.q, &r.cost);
      ++est->evaluations;
    }
    ++est->recovery_sweeps;
    if (r.cost < est->fitness) {
      est->q = std::move(r.q);
      est->fitness = r.cost;
      est->recovered = true;
    }
  }
  est->ms += MsSince(t0);
}

TrackResult TrackTake(const Take& take, const BodyModel& model, const TrackerOptions& options,
                      const TrackProgress& progress, const TrackStream* stream,
                      const std::vector<Eigen::VectorXd>* proposals) {
  std::string error;
  if (!options.IsValid(&error)) throw UsageError(error);
  if (proposals && !proposals->empty() && static_cast<int>(proposals->size()) != take.info.num_frames) {
    throw UsageError(
        fmt::format("{} proposed poses for a take of {} frames", proposals->size(), take.info.num_frames));
  }
  // 3-D points (TrackInput::kPoints): take.points, never streamed.
  const bool points = options.input == TrackInput::kPoints;
  if (points && stream) throw UsageError("a streamed take is tracked from its detections, not from 3-D points");
  if (points && static_cast<int>(take.points.size()) != take.info.num_frames) {
    throw InputError("points.csv", 0, "frame",
                     fmt::format("the take has {} frames but {} frames of 3-D points", take.info.num_frames,
                                 take.points.size()));
  }
  // Streaming: the frames come from stream->frame and go to stream->sink.
  const int n = points ? static_cast<int>(take.points.size())
                       : (stream ? take.info.num_frames : take.detections.num_frames());
  if (n <= 0 || (stream && stream->has_frame && !stream->has_frame(0))) {
    throw InputError(points ? "points.csv" : "detections.csv", 0, "frame", "the take has no frame to track");
  }
  const Detections* window = &take.detections;
  auto detections_of = [&](int f) -> const Detections& {
    if (stream && (window == &take.detections || window->first_frame() != f)) window = &stream->frame(f);
    return *window;
  };
  // Frame f's observations into a tracker.
  auto set_frame = [&](Tracker& t, int f) {
    if (points) {
      t.SetFrame(take.points[f], f);
    } else {
      t.SetFrame(detections_of(f), f);
    }
  };
  if (!points && detections_of(0).num_views() != take.rig.num_cameras()) {
    throw InputError("detections.csv", 0, "view",
                     "the detections have " + std::to_string(detections_of(0).num_views()) +
                         " views but cameras.json has " + std::to_string(take.rig.num_cameras()));
  }
  Tracker tracker(model, take.rig, take.info.fps, options);
  TrackResult out;
  out.fps = take.info.fps;
  out.budgets = tracker.budgets();
  out.num_stages = tracker.num_stages();
  out.p0_scale = tracker.p0_scale();
  out.sigma_translation_m = tracker.sigma()[0];
  out.sigma_angle_rad = tracker.sigma()[3];
  // The detection noise: estimated as the take is tracked (auto), given, or off.
  NoiseEstimator noise(options.noise);
  double m_per_px = 0.0;  // a pixel's size at the subject (the last pose's root)
  // (On 3-D points the detection-noise model is off.)
  const bool noise_auto = options.NoiseAuto() && !points;
  out.noise_mode = points ? "off" : (options.NoiseAuto() ? "auto" : (options.noise_px > 0.0 ? "fixed" : "off"));
  // The automatic initialisation is the six-stage annealed PSO's, whatever tracks.
  std::unique_ptr<Tracker> init_tracker;
  auto init_on = [&](Tracker& t, int frame) {
    return points ? InitializeAuto(t, take.points[frame], frame) : InitializeAuto(t, detections_of(frame), frame);
  };
  auto auto_init = [&](int frame) {
    if (options.algorithm == "apso") return init_on(tracker, frame);
    if (!init_tracker) {
      TrackerOptions init_options = options;
      init_options.algorithm = "apso";
      init_tracker = std::make_unique<Tracker>(model, take.rig, take.info.fps, init_options);
    }
    init_tracker->SetNoisePx(tracker.noise_px(), m_per_px);
    return init_on(*init_tracker, frame);
  };
  if (options.init == "truth") {
    out.init = InitializeFromTruth(take, model);
    set_frame(tracker, 0);
    out.init.cost = tracker.Cost(out.init.q);
  } else if (options.init == "pose") {
    out.init.mode = "pose";
    out.init.q = options.init_pose;
    set_frame(tracker, 0);
    out.init.cost = tracker.Cost(out.init.q);
  } else {
    out.init = auto_init(0);
  }
  tracker.ResetOptimizer();
  BodyData data(model);
  // The noise: the init pose's residuals on frame 0 start the estimate.
  m_per_px = MetresPerPixel(take.rig, out.init.q.head<3>());
  if (noise_auto) {
    ForwardKinematics(model, out.init.q, &data);
    noise.AddFrame(tracker.observations(), data.markers);
    tracker.SetNoisePx(noise.px(), m_per_px);
  } else {
    tracker.SetNoisePx(points ? 0.0 : options.noise_px, m_per_px);
  }
  Eigen::VectorXd previous = out.init.q;
  Eigen::VectorXd before_previous;  // the estimate of frame f - 2, once there is one
  if (!stream) out.frames.reserve(n);
  // The recovery's reference: the last kRecoveryWindow frames. Held frames
  // count only as the last one; frame 0 never does: its search starts at
  // the initialisation (with init truth the truth itself, a near-zero cost
  // that no tracked frame reaches: every frame after it would "recover").
  struct Recent {
    double fitness;
    bool held;
    bool init;
  };
  std::deque<Recent> recent;
  std::string previous_status;
  // Not for the filters: their particle set carries between frames, and
  // extra sweeps would advance it.
  const bool may_recover = options.recovery_sweeps > 0 && !FindTrackerAlgorithm(options.algorithm)->keeps_particles;
  bool lost = false;       // the body is lost (since the last supported frame)
  int frames_lost = 0;     // frames with detections since it was lost
  int last_good = -1;      // the last frame that was not lost (the recovery's reference window)
  for (int f = 0; f < n; ++f) {
    if (f > 0 && stream && stream->has_frame && !stream->has_frame(f)) break;
    long detections = 0;
    const Detections* dets = points ? nullptr : &detections_of(f);
    if (points) {
      detections = take.points[f].cols();
    } else {
      for (int v = 0; v < dets->num_views(); ++v) detections += dets->At(f, v).cols();
    }
    // This frame's observations into the tracker.
    auto set_this_frame = [&]() {
      if (points) {
        tracker.SetFrame(take.points[f], f);
      } else {
        tracker.SetFrame(*dets, f);
      }
    };
    FrameEstimate est;
    const double frame_noise = tracker.noise_px();
    if (detections == 0) {
      // Nothing to see: no search (every pose would score alike); the last
      // pose is held and flagged lost.
      const auto t0 = std::chrono::steady_clock::now();
      set_this_frame();
      est.frame = f;
      est.q = previous;
      est.fitness = tracker.Cost(previous);
      est.evaluations = 1;
      est.held = true;
      est.ms = MsSince(t0);
    } else {
      // The reference of the recovery and of a trusted proposal: the lowest
      // cost of the last kRecoveryWindow frames (+inf when there is none:
      // lost, or only the initialisation).
      auto reference = [&]() {
        if (lost || f == 0 || last_good < 0) return std::numeric_limits<double>::infinity();
        // (last_good is f - 1 here: the previous frame was not lost.)
        SWARMCAP_CHECK(last_good == f - 1 && !recent.empty());
        double r = recent.back().init ? std::numeric_limits<double>::infinity() : recent.back().fitness;
        for (const Recent& x : recent) {
          if (!x.held && !x.init) r = std::min(r, x.fitness);
        }
        return r;
      };
      const bool has_proposal =
          proposals && !proposals->empty() && (*proposals)[static_cast<size_t>(f)].size() == kNumBodyParams;
      bool trusted = false;
      FrameEstimate tried;  // the proposal first (proposals_first), refined
      const bool try_first = has_proposal && options.proposals_first;
      if (try_first) {
        const auto t0 = std::chrono::steady_clock::now();
        set_this_frame();
        trusted = TrustedProposal(tracker, model, (*proposals)[static_cast<size_t>(f)], reference(), &data, &tried);
        tried.frame = f;
        tried.ms = MsSince(t0);
        if (trusted) est = std::move(tried);
      }
      if (!trusted) {
        const double proposal_ms = tried.ms;
        const long proposal_evaluations = tried.evaluations;
        const Eigen::VectorXd center = lost ? previous : PredictCenter(options, model, previous, before_previous);
        SetLimbMotionFromHistory(tracker, previous, lost ? Eigen::VectorXd() : before_previous);
        // (The proposal's try set the frame already.)
        est = try_first ? tracker.TrackCurrentFrame(f, center, std::chrono::steady_clock::now())
                        : (points ? tracker.TrackFrame(take.points[f], f, center) : tracker.TrackFrame(*dets, f, center));
        est.ms += proposal_ms;
        est.evaluations += proposal_evaluations;
        const double ref = may_recover ? reference() : std::numeric_limits<double>::infinity();
        if (std::isfinite(ref) && est.fitness > options.recovery_ratio * ref + options.recovery_margin) {
          tracker.Recover(previous, &est);
        }
        if (!lost) TryLimbHypotheses(tracker, previous, before_previous, &est);
        if (options.point_fit_proposal && !points) tracker.ProposePointFit(&est);
        if (try_first) {
          // Tried already: kept when it costs less than the search's.
          if (tried.fitness < kLabellerProposalRatio * est.fitness) {
            est.q = std::move(tried.q);
            est.fitness = tried.fitness;
            est.proposal_won = true;
          }
        } else if (has_proposal) {
          // On the frame the search left set.
          tracker.OfferProposal((*proposals)[static_cast<size_t>(f)], kLabellerProposalRatio, &est);
        }
      }
      tracker.ClearMotionPrior();  // not for the re-initialisation's searches
      if (lost && options.reinit && frames_lost % options.reinit_interval == 0) {
        // Re-initialise from the detections rather than search around a wrong pose.
        InitResult r = auto_init(f);
        r.frame = f;
        set_this_frame();
        double cost = tracker.Cost(r.q);
        est.evaluations += r.evaluations + 1;
        if (options.refine) {
          tracker.Refine(&r.q, &cost);
          ++est.evaluations;
        }
        r.used = cost < est.fitness;
        r.cost = cost;
        if (r.used) {
          est.q = r.q;
          est.fitness = cost;
        }
        est.reinitialised = true;
        est.ms += r.ms;
        out.reinits.push_back(std::move(r));
      }
      if (lost) ++frames_lost;
    }
    ForwardKinematics(model, est.q, &data);
    est.noise_px = frame_noise;
    est.prior_points = tracker.options().point_prior_weight > 0.0 ? tracker.prior_points() : 0;
    est.quality = AssessFrame(model, tracker.observations(), data.markers, tracker.options().quality);
    est.status = FrameStatus(est.quality, lost);
    if (est.quality.lost) {
      if (!lost) frames_lost = 0;
      lost = true;
    } else {
      if (lost) before_previous.resize(0);  // no velocity across a lost stretch
      lost = false;
      last_good = f;
    }
    if (!est.held && !lost && f >= 1 && previous_status != "lost") before_previous = previous;
    if (lost) before_previous.resize(0);
    if (noise_auto && !est.held && !lost) {
      // The running estimate, for the next frames.
      noise.AddFrame(tracker.observations(), data.markers);
      m_per_px = MetresPerPixel(take.rig, est.q.head<3>());
      tracker.SetNoisePx(noise.px(), m_per_px);
    }
    previous = est.q;
    previous_status = est.status;
    recent.push_back({est.fitness, est.held, f == 0});
    if (static_cast<int>(recent.size()) > kRecoveryWindow) recent.pop_front();
    if (stream) {
      stream->sink(std::move(est), data.markers);
    } else {
      out.poses.frames.push_back(f);
      out.poses.q.push_back(est.q);
      out.markers.frames.push_back(f);
      out.markers.positions.push_back(Eigen::Matrix3Xd(data.markers));
      out.frames.push_back(std::move(est));
    }
    if (progress) progress(f + 1, n);
  }
  out.noise_px = tracker.noise_px();
  out.noise_options = tracker.options();
  return out;
}

}  // namespace swarmcap
