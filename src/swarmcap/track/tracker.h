// The paper's tracker (section III): per frame, a zero-velocity Gaussian
// motion model (eq. 1) centres the search on the previous estimate, and six
// stages search the body model's partitions in order (torso, left arm,
// right arm, left leg, right leg, head), each a Minimize of a stochastic
// optimizer (annealed PSO by default) over that stage's parameters. In
// stages 2-6 the root's six parameters are searched again with sigma scaled
// by root_refine_factor (1/10) around the current root (III, last
// paragraph), which makes those stages move every marker.
//
// Motion model. P0 = diag(sigma^2) with sigma = sigma_angle_rad (0.1 rad,
// the paper's II.B) for every rotation and sigma_translation_m for the root
// translation. The paper leaves the translation sigma unstated; we use
// 0.05 m at 25 fps: the pelvis of the shared walk clips moves 0.045-0.06 m
// per frame at 25 fps and that of the runs up to 0.18 m, and an annealed
// swarm of 10 iterations reaches about 3 sigma from its centre (the random
// part of the velocity is drawn every iteration with variance a_n P0, sum
// a_n = 6.4 for 10 iterations). Precision: since a_n >= 0.2, the random
// step never falls below 0.45 sigma, and a stage's best of 800 samples in
// its 9-15 dimensions lands about 1 cm from the optimum (one frame of the
// base configuration started exactly at the truth of a clean take ends
// 13 mm away on average; halving sigma halves that). That, not the
// likelihood, is the floor of this tracker's error on clean data.
// At low frame rates the paper doubles P0 (IV.C, 12 fps): with p0_scale = 0
// (automatic) P0 is multiplied by 2 when fps <= 12.5 and by 1 otherwise;
// "doubled" is read literally as the covariance matrix, so every sigma
// grows by sqrt(2). A p0_scale > 0 replaces the rule.
//
// Randomness and threads. Stage s of frame f draws from the stream
// DeriveSeed(seed, {f, s}) (util/random.h); the optimizer derives its own
// per-(iteration, particle) streams from that and evaluates particles on
// `threads` OpenMP threads, each with its own StageEvaluator (a per-thread
// BodyData and score cache). A run therefore depends on the seed only,
// never on the thread count.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "swarmcap/body/body_model.h"
#include "swarmcap/camera/rig.h"
#include "swarmcap/io/take.h"
#include "swarmcap/io/take_files.h"
#include "swarmcap/likelihood/likelihood.h"
#include "swarmcap/likelihood/noise.h"
#include "swarmcap/likelihood/point_prior.h"
#include "swarmcap/optim/optimizer.h"
#include "swarmcap/track/init.h"
#include "swarmcap/track/limb_motion.h"
#include "swarmcap/track/presets.h"
#include "swarmcap/track/quality.h"
#include "swarmcap/track/refine.h"

namespace swarmcap {

class StageEvaluator;

// The stage names, in search order (the partitions of body_model.h).
inline constexpr std::array<const char*, kNumPartitions> kStageNames = {
    "torso", "left_arm", "right_arm", "left_leg", "right_leg", "head"};

// The name of stage `stage` of a search in `num_stages` stages: kStageNames,
// or "all" for the one stage of an unstaged algorithm.
inline const char* StageName(int num_stages, int stage) { return num_stages == 1 ? "all" : kStageNames[stage]; }

// A search the tracker can run (TrackerOptions::algorithm).
struct TrackerAlgorithm {
  const char* name;       // what --algorithm takes
  const char* optimizer;  // the MakeOptimizer() name behind it
  bool staged;            // the six stages, or one stage over all 45 parameters
  // An unstaged algorithm's split of the configuration's budget: this many
  // iterations (layers, generations) of budget / iterations particles.
  int unstaged_iterations;
  // Keeps a particle set from frame to frame (pf, apf): no recovery sweeps,
  // which would advance it.
  bool keeps_particles;
  // An outside peer through pagmo2: only in a build with it (HavePagmo()).
  bool needs_pagmo;
};

// Every algorithm, in the order `--algorithm` lists them:
//   "apso"         the paper's annealed PSO in six stages (the default)
//   "classic-pso"  classic global-best PSO in the same six stages
//   "pso"          the annealed PSO over all 45 parameters at once (what
//                  the partitioning buys)
//   "pf", "apf", "pa"  the particle filter, annealed particle filter and
//                  parametric annealing (optim/baselines.h) over all 45
//                  parameters at once
//   "pagmo-pso", "pagmo-cmaes"  pagmo2's particle swarm and CMA-ES in the
//                  six stages (optim/pagmo/pagmo_peers.h; a build with
//                  -DSWARMCAP_WITH_PAGMO=ON, see HavePagmo())
//   "pagmo-pso-unstaged", "pagmo-cmaes-unstaged"  the same over all 45
//                  parameters at once
// The unstaged ones spend the configuration's whole budget (4300
// evaluations per frame for base) in one stage: pso and the pagmo peers as
// 10 iterations (pagmo-cmaes then re-splits it into its own generations),
// apf and pa as 5 layers, pf as one population (UnstagedBudget()).
const std::vector<TrackerAlgorithm>& TrackerAlgorithms();
// The entry named `name`, or null.
const TrackerAlgorithm* FindTrackerAlgorithm(const std::string& name);
// "apso, classic-pso, ..." (every name, available or not).
std::string TrackerAlgorithmNames();
// Whether this build can run it (the pagmo ones need pagmo2).
bool TrackerAlgorithmAvailable(const TrackerAlgorithm& algorithm);

// Upper bounds of the tracker's settings (docs/FORMATS.md, "Numeric
// arguments"), checked by TrackerOptions::IsValid.
inline constexpr int kMaxThreads = 256;
inline constexpr int kMaxParticles = 10000;
inline constexpr int kMaxIterations = 10000;
inline constexpr long kMaxEvaluationsPerFrame = 10000000;

// What the tracker observes (TrackerOptions::input).
//  - kDetections: the take's 2-D detections (the paper's input).
//  - kPoints (not in the paper; issue 11): the take's 3-D points (a
//    marker system's reconstruction, points.csv: every point of the frame,
//    labelled or not; Take::points), scored by the 3-D nearest-point
//    likelihood (LikelihoodOptions type "points", the robust kernel in
//    metres). The rest of the tracker is the same: the point prior and
//    the re-centring use the frame's points themselves (no
//    triangulation), the refinement is articulated ICP on them
//    (FitPoseToPoints, kPointRefineRounds rounds within the likelihood's
//    gate, kept when the cost does not get worse), the quality record
//    matches markers to points within quality.match_m (a marker matched =
//    supported), and the automatic (re-)initialisation takes the points as
//    its triangulated points. The detection-noise model is off (noise_px
//    is ignored: the thresholds are those set).
enum class TrackInput { kDetections, kPoints };
// "detections" / "points".
const char* TrackInputName(TrackInput input);

// ICP rounds of the refinement on 3-D points (TrackInput::kPoints).
inline constexpr int kPointRefineRounds = 3;

struct TrackerOptions {
  TrackInput input = TrackInput::kDetections;
  // The search: a name of TrackerAlgorithms() that this build can run.
  std::string algorithm = "apso";
  LikelihoodOptions likelihood;    // "robust" (ours) or "epipolar" (the paper's)
  std::string config = "base";     // a preset of presets.h
  // Per-stage overrides of the preset (stage order); 0 keeps the preset's.
  std::array<int, kNumPartitions> particles{};
  std::array<int, kNumPartitions> iterations{};

  double sigma_angle_rad = 0.1;      // motion-model sd of every rotation at 25 fps; > 0
  double sigma_translation_m = 0.05;  // motion-model sd of the root translation at 25 fps; > 0
  double p0_scale = 0.0;             // 0: automatic (x2 when fps <= 12.5); > 0: P0 multiplied by this

  // Where each frame's search is centred. "zero-velocity": at the previous
  // estimate (the paper's eq. 1). "constant-velocity" (not in the paper):
  // at previous + velocity_factor (previous - the one before), clamped
  // into the joint limits, from the third frame on; the swarm then only
  // has to cover the change of velocity, which matters for fast motion
  // (runs, jumps) whose root moves up to 0.18 m a frame at 25 fps (3.6
  // motion-model sigmas).
  // Default: constant velocity at half the last velocity, which measured
  // better than both the zero-velocity model and the full velocity
  // (overshoot when a wave or a jump reverses; docs/RESULTS.md).
  std::string prediction = "constant-velocity";
  double velocity_factor = 0.5;  // in [0, 1]

  bool refine_root = true;           // search the root again in stages 2-6
  double root_refine_factor = 0.1;   // its sigma factor there; (0, 1]
  // Particle 0 of every stage starts at the stage's centre
  // (OptimizerOptions::include_center), so a stage never makes the estimate
  // worse; false samples every particle, as the paper does.
  bool include_center = true;

  // Not in the paper: every frame's detections are triangulated (init.h)
  // and Tracker::SetPointPrior asks each point to be explained by a model
  // marker, with this weight (0: off, the paper's tracker) and scale. It
  // keeps a limb from settling on another limb's detections (legs crossing
  // in a walk), which the likelihoods alone do not prevent.
  double point_prior_weight = 1.0;    // >= 0
  double point_prior_scale_m = 0.02;  // > 0
  // The prior is a mean over the frame's points, but over at least this
  // many: with fewer points each keeps 1 / point_prior_full_points of the
  // weight, so that one or two points (under noise the triangulation finds
  // few, some of them cross-matches of two markers) cannot carry a limb
  // (docs/LIKELIHOOD.md, "The noise model"). 1: a plain mean. >= 1.
  double point_prior_full_points = 10.0;

  // Not in the paper (issue 10 part 5): before the stages, the search's
  // centre is re-centred on the frame's triangulated points (the point
  // prior's): articulated ICP (init.h FitPoseToPoints, one-to-one matches
  // within recenter_max_pair_m, recenter_iterations rounds) from the
  // prediction, clamped into the joint limits, replaces the prediction
  // when it costs less. It follows motion faster than the motion model
  // (12 fps, runs) and pulls a limb back onto its own points. Needs the
  // point prior and at least recenter_min_points points.
  bool recenter = false;
  // The same fit as a proposal (issue 10, opt-in): after the frame's search,
  // the estimate fitted to the frame's triangulated points (FitPoseToPoints
  // from the estimate, as recenter, at least recenter_min_points points),
  // clamped, refined when refine is on, replaces the estimate when it costs
  // less than 0.9 x its cost (FrameEstimate::proposal_won).
  bool point_fit_proposal = false;
  // TrackTake's proposals (track --subject on 2-D: the labeller's poses)
  // first: on a frame with a proposal, the proposal is refined and, when
  // it can be trusted without a search, kept, and the frame is not
  // searched (FrameEstimate::searched false). Trusted: the body and every
  // limb supported (quality.h) and its cost no jump over the last frames'
  // (at most recovery_ratio x their lowest + recovery_margin, the
  // recovery's rule). Otherwise the frame is searched and the proposal
  // offered after, as without this. Not for the filters (their particle
  // set carries between frames).
  bool proposals_first = false;
  int recenter_min_points = 8;         // >= 1
  int recenter_iterations = 4;         // >= 1
  double recenter_max_pair_m = 0.15;   // > 0

  // Not in the paper (issue 10 part 5, limb_motion.h and
  // limb_hypotheses.h): against limbs that swap. The limb stages add a
  // term asking each limb's markers to continue their own velocity (the
  // markers' constant-velocity prediction from the last two estimates,
  // motion_velocity_factor of the last velocity) with this weight (0: off)
  // and Cauchy scale (raised with the noise); and after a frame's search
  // each limb the quality record flags, or whose markers jumped away from
  // their prediction, is searched again from its own constant-velocity
  // prediction, the alternative kept when its cost plus the motion term is
  // lower (limb_hypotheses false: off).
  // Off by default: on 12 fps and 20 mm-noise takes they remove most leg
  // swaps, but they changed clean 25 fps takes by more than 0.3 mm
  // (docs/LIKELIHOOD.md, "The limb motion term"); opt in with
  // --motion-prior 1 --limb-hypotheses.
  double motion_prior_weight = 0.0;      // >= 0 (1: the measured setting)
  double motion_prior_scale_m = 0.1;     // > 0
  double motion_velocity_factor = 1.0;   // in [0, 1]
  bool limb_hypotheses = false;

  // Not in the paper: the observation model follows the detections' noise
  // (issue 10 part 2). noise_px < 0 (kNoiseAuto, the default): estimated
  // from the take as it is tracked (likelihood/noise.h: the residuals of
  // each tracked frame's pose, a running median over `noise.window`
  // frames); > 0: that sd (px per image axis); 0: off, every threshold as
  // set here (the paper's tracker). Each frame is searched with
  // NoiseScaledOptions(*this, noise): the kernel scale, the gates, the
  // triangulation thresholds, the refinement's gate and kernel, the point
  // prior's scale and the quality match radius grow with the noise, never
  // below the values set here (tuned on clean takes, which they leave as
  // they were).
  double noise_px = -1.0;
  NoiseEstimatorOptions noise;

  // Not in the paper (its section V names it as future work): after the
  // six stages, a gradient refinement (refine.h: Levenberg-Marquardt on
  // Cauchy-weighted reprojection residuals) polishes the swarm's result,
  // whose precision is limited by the annealed noise floor described
  // above. The refined pose is clamped into the joint limits and kept only
  // when the tracker's own cost (likelihood + point prior) does not get
  // worse, so it never trades the likelihood for the reprojection error.
  // false: the paper's tracker.
  bool refine = true;
  RefineOptions refine_options;

  // Not in the paper: recovery. When a frame's cost exceeds
  // recovery_ratio x the lowest cost of the last 10 frames (frame 0, whose
  // search starts at the initialisation, not among them) +
  // recovery_margin (a limb
  // jumped to other detections, or the motion outran the prediction), up
  // to recovery_sweeps extra sweeps run, with every sigma multiplied by
  // recovery_sigma_scale, from the previous estimate (zero velocity) and
  // then from the best so far; the best pose wins (refined as above). The
  // extra evaluations count in the frame's total. 0 sweeps: off (the
  // paper's fixed budget). Never for pf and apf, whose particle set
  // carries between frames.
  int recovery_sweeps = 2;            // >= 0
  double recovery_ratio = 1.5;        // >= 1
  double recovery_margin = 0.05;      // >= 0, in cost units
  double recovery_sigma_scale = 2.0;  // > 0

  // Not in the paper: knowing when it fails (quality.h). Every frame is
  // assessed from the detections; a frame whose views are all empty is not
  // searched (the last pose is held, flagged lost). While the body is lost,
  // no recovery sweeps run around the wrong pose: on the first frame with
  // detections, and every reinit_interval frames after while still lost,
  // the automatic initialisation (init.h) runs on that frame and its pose
  // replaces the tracked one when it costs less; the frame on which support
  // returns is `recovered`. reinit false: never re-initialise.
  QualityOptions quality;
  bool reinit = true;
  int reinit_interval = 5;  // >= 1

  int threads = 1;     // >= 1
  uint64_t seed = 1;
  std::string init = "truth";  // "truth" | "auto" (init.h) | "pose" (init_pose)
  // init "pose": the pose the first frame starts from (kNumBodyParams
  // finite values), found by the caller (track --subject --init auto: the
  // subject's labelling of the first frame's triangulated points, fitted).
  Eigen::VectorXd init_pose;
  AutoInitOptions auto_init;

  // The paper's tracker: zero-velocity model, every starting particle
  // sampled, no point prior, no refinement, no recovery, no
  // re-initialisation (frames are still assessed); everything else
  // as `base`. The defaults above are swarmcap's tracker (the paper's plus
  // those five).
  static TrackerOptions Paper(TrackerOptions base);
  static TrackerOptions Paper();
  static constexpr double kNoiseAuto = -1.0;
  bool NoiseAuto() const { return noise_px < 0.0; }

  bool IsValid(std::string* error) const;
  // The upper ends of the ranges (part of IsValid).
  bool CheckUpperBounds(std::string* error) const;
  // The preset's budgets with the overrides applied (the options must be valid).
  StageBudgets Budgets() const;
  // Whether the algorithm searches the six stages (apso, classic-pso,
  // pagmo-pso, pagmo-cmaes).
  bool Staged() const;
  // The one stage's budget of an unstaged algorithm: the total of
  // Budgets() split as described at `algorithm`; particles[0] and
  // iterations[0], when set, replace it.
  StageBudget UnstagedBudget() const;
  // The optimizer (MakeOptimizer) behind the algorithm.
  std::string OptimizerName() const;
  // The factor applied to P0 at this frame rate.
  double P0Scale(double fps) const;
};

// One frame's estimate.
struct FrameEstimate {
  int frame = 0;
  Eigen::VectorXd q;          // the pose (kNumBodyParams)
  double fitness = 0.0;       // its cost (1/M) sum_m s_m, lower is better
  long evaluations = 0;       // likelihood evaluations spent on the frame
  double ms = 0.0;            // wall time of the frame
  std::array<double, kNumPartitions> stage_ms{};
  double refine_ms = 0.0;     // wall time of the refinement (0 when off)
  bool refined = false;       // the refinement was kept
  int recovery_sweeps = 0;    // extra sweeps run by the recovery
  bool recovered = false;     // one of them won
  // Quality (quality.h), set by TrackTake.
  FrameQuality quality;
  std::string status = "tracked";  // tracked | uncertain | lost | recovered
  bool reinitialised = false;      // the re-initialisation ran (and *q is its pose when it won)
  bool held = false;               // no detection at all: not searched, the last pose held
  bool recentered = false;         // the search started at the re-centred pose (TrackerOptions::recenter)
  double noise_px = 0.0;           // the noise the frame was searched with (0: none, the options as set)
  int prior_points = 0;            // triangulated points of the point prior
  int limb_hypotheses = 0;         // limbs searched again from their own prediction (limb_hypotheses.h)
  bool limb_hypothesis_won = false;  // that alternative replaced the estimate
  bool proposal_won = false;         // the frame's proposed pose (TrackTake's proposals) replaced the estimate
  bool searched = true;              // false: the trusted proposal was kept unsearched (proposals_first)
};

// One pass of the six stages.
struct SweepResult {
  Eigen::VectorXd q;
  double cost = 0.0;
  long evaluations = 0;
  std::array<double, kNumPartitions> stage_ms{};
  std::array<double, kNumPartitions> stage_cost{};
};

class Tracker {
 public:
  // `model` and `rig` must outlive the tracker. Throws UsageError for
  // invalid options and InputError for a rig without cameras.
  Tracker(const BodyModel& model, const Rig& rig, double fps, const TrackerOptions& options);
  ~Tracker();
  Tracker(const Tracker&) = delete;
  Tracker& operator=(const Tracker&) = delete;

  // Prepares frame `frame` of `detections` (its views must match the rig;
  // InputError otherwise); with options().point_prior_weight > 0 it also
  // triangulates the frame's detections and sets them as the point prior
  // (SetPointPrior may replace it afterwards).
  void SetFrame(const Detections& detections, int frame);
  // The same for a frame of 3-D points (3 x P, world, metres;
  // TrackInput::kPoints): the point prior's points are `points`.
  void SetFrame(const Eigen::Matrix3Xd& points, int frame);
  // The cost of q on the current frame (a full evaluation).
  double Cost(const Eigen::VectorXd& q);
  // The six stages once, from `start`, on the current frame, with every
  // sigma multiplied by sigma_scale; stage s draws from
  // DeriveSeed(seed, {stream, s}).
  SweepResult Sweep(const Eigen::VectorXd& start, double sigma_scale, uint64_t stream);
  // One stage of a sweep: searches stage `stage` (0-5) around *q and
  // replaces *q by the result; returns its cost and adds the evaluations
  // spent to *evaluations (when given).
  double SearchStage(int stage, double sigma_scale, uint64_t stream, Eigen::VectorXd* q, long* evaluations);
  // Refines *q on the current frame (TrackerOptions::refine); returns
  // true and replaces *q (and *cost, its cost) when the refined pose costs
  // no more than *cost.
  bool Refine(Eigen::VectorXd* q, double* cost);
  // The recovery (TrackerOptions::recovery_sweeps) on the current frame:
  // extra sweeps from `previous` and from est->q; updates *est when one
  // of them costs less.
  void Recover(const Eigen::VectorXd& previous, FrameEstimate* est);
  // TrackerOptions::recenter on the current frame: replaces *center by its
  // fit to the point prior's points when that costs less; true then. The
  // two costs compared are added to *evaluations (when given).
  bool Recenter(Eigen::VectorXd* center, long* evaluations = nullptr);
  // TrackerOptions::point_fit_proposal on the current frame: the fit of
  // est->q to the frame's triangulated points replaces it when it costs
  // less than 0.9 x est->fitness; true then.
  bool ProposePointFit(FrameEstimate* est);
  // A pose from elsewhere (ProposePointFit, TrackTake's proposals) on the
  // current frame: clamped, refined when the options refine, and put in
  // *est when it costs less than ratio x est->fitness; true then.
  bool OfferProposal(Eigen::VectorXd q, double ratio, FrameEstimate* est);
  // SetFrame + Recenter + Sweep(center, 1, frame) + Refine when enabled,
  // timed: the tracker's step.
  FrameEstimate TrackFrame(const Detections& detections, int frame, const Eigen::VectorXd& previous);
  FrameEstimate TrackFrame(const Eigen::Matrix3Xd& points, int frame, const Eigen::VectorXd& previous);
  // The same step on the frame the last SetFrame set (its ms from t0).
  FrameEstimate TrackCurrentFrame(int frame, const Eigen::VectorXd& previous,
                                  std::chrono::steady_clock::time_point t0);

  // An extra cost term for the automatic initialisation (init.h): every
  // point of `points` (3 x P, world, metres) should be explained by a model
  // marker; weight * mean_p log(1 + (d_p / scale_m)^2), d_p the distance of
  // point p to its nearest model marker, is added to every cost. The
  // likelihoods only ask every model marker to be explained by a detection,
  // so a pose with two limbs on the same detections scores as well as the
  // right one; this term tells them apart. weight <= 0 or no point: off.
  void SetPointPrior(const Eigen::Matrix3Xd& points, double scale_m, double weight);
  int prior_points() const { return prior_.num_points(); }

  // The limb motion term (limb_motion.h) of the following searches: every
  // marker's predicted position (3 x M, world); weight and scale are
  // options()' (TrackerOptions::motion_prior_weight). Off until set and
  // after ClearMotionPrior.
  void SetMotionPrior(const Eigen::Matrix3Xd& predicted);
  void ClearMotionPrior() { motion_prior_.Clear(); }
  const LimbMotionPrior& motion_prior() const { return motion_prior_; }
  // The markers stage `stage`'s term looks at (LimbMotionMarkers; empty
  // for the torso, the head and an unstaged search).
  const std::vector<int>& motion_markers(int stage) const { return motion_markers_[stage]; }
  // The term of every limb stage for these markers (0 when off).
  double MotionCost(const Eigen::Ref<const Eigen::Matrix3Xd>& markers) const;
  // The current frame's triangulated points (TriangulateDetections on
  // observations() with options().auto_init.triangulation): the point
  // prior's when it is on (made by SetFrame), else made on the first call.
  // On a frame of 3-D points: those points (views 0, rms_px 0).
  const std::vector<TriangulatedPoint>& frame_points();

  // The detection noise (px per axis) the following frames are searched
  // with: options() becomes NoiseScaledOptions(base_options(), noise_px,
  // m_per_px) (noise_px 0: base_options() itself). Rebuilds the likelihood when its settings
  // change; the current frame's point prior is kept until the next
  // SetFrame.
  void SetNoisePx(double noise_px, double m_per_px = 0.0);
  double noise_px() const { return noise_px_; }
  // The options as constructed (options() are those in force).
  const TrackerOptions& base_options() const { return base_options_; }

  const BodyModel& model() const { return model_; }
  const Rig& rig() const { return rig_; }
  double fps() const { return fps_; }
  const TrackerOptions& options() const { return options_; }
  // The budgets of the stages searched (num_stages() of them; the rest 0).
  const StageBudgets& budgets() const { return budgets_; }
  int num_stages() const { return num_stages_; }
  // "torso" ... "head", or "all" for an unstaged algorithm.
  const char* stage_name(int stage) const { return StageName(num_stages_, stage); }
  // Forgets what a stateful optimizer (pf, apf) carries between frames; TrackTake calls it
  // before the first frame.
  void ResetOptimizer();
  double p0_scale() const { return p0_scale_; }
  // The motion model's sd of every parameter at this frame rate (P0 = diag(sigma^2)).
  const Eigen::VectorXd& sigma() const { return sigma_; }
  // The parameters searched by each stage (root refinement included) and their sds.
  const std::vector<int>& stage_params(int stage) const { return stages_[stage].params; }
  const Eigen::VectorXd& stage_sigma(int stage) const { return stages_[stage].sigma; }
  const FrameObservations& observations() const { return obs_; }
  const Likelihood& likelihood() const { return *likelihood_; }

 private:
  struct Stage {
    std::vector<int> params;
    Eigen::VectorXd sigma;
    Eigen::VectorXd lower, upper;  // empty when the model has no limits
  };
  class StageObjective;

  const BodyModel& model_;
  const Rig& rig_;
  double fps_;
  TrackerOptions base_options_;
  TrackerOptions options_;
  double noise_px_ = 0.0;
  StageBudgets budgets_;
  int num_stages_ = kNumPartitions;
  double p0_scale_ = 1.0;
  Eigen::VectorXd sigma_;
  std::array<Stage, kNumPartitions> stages_;
  std::unique_ptr<Likelihood> likelihood_;
  std::unique_ptr<Optimizer> optimizer_;
  FrameObservations obs_;
  std::vector<std::unique_ptr<StageEvaluator>> evaluators_;  // one per thread
  std::unique_ptr<BodyData> refine_data_;
  std::vector<TriangulatedPoint> frame_points_;
  bool frame_points_ready_ = false;  // frame_points_ are the current frame's
  PointPrior prior_;
  // Per thread: the prior for the current stage's evaluations (SearchStage
  // prepares it at the stage's base pose; the same cost as prior_.Cost).
  std::vector<PointPriorStage> prior_stages_;
  LimbMotionPrior motion_prior_;
  std::array<std::vector<int>, kNumPartitions> motion_markers_;
  int stage_ = 0;  // the stage being searched (SearchStage)
};

// The options for detections with noise_px of noise (px per image axis):
// every noise-dependent threshold of `base` raised to its multiple of the
// noise when that is larger (docs/LIKELIHOOD.md, "The noise model"):
//   robust kernel scale 1.25 sigma, gate 6 sigma (the miss penalty stays
//   rho(gate) when left at its default); triangulation: epipolar 4 sigma,
//   reprojection 2.5 sigma; refinement (and the smoother): gate 5 sigma,
//   kernel 1 sigma; quality match radius 3 sigma; point prior scale: the
//   noise in metres at m_per_px (a pixel's size at the subject) x 2.
// noise_px <= 0 gives `base`.
TrackerOptions NoiseScaledOptions(const TrackerOptions& base, double noise_px, double m_per_px = 0.0);

// The size (m) of one pixel at world point x, over the rig's cameras
// (mean of depth / focal length; 0 when no camera sees it).
double MetresPerPixel(const Rig& rig, const Eigen::Vector3d& x);

// The centre of a frame's search (TrackerOptions::prediction) from the
// previous estimate and the one before it (empty when there is none).
Eigen::VectorXd PredictCenter(const TrackerOptions& options, const BodyModel& model,
                              const Eigen::VectorXd& previous, const Eigen::VectorXd& before_previous);

// The whole take, in memory.
struct TrackResult {
  // The settings in force (they depend on the take's frame rate).
  double fps = 0.0;
  StageBudgets budgets{};  // of the num_stages stages searched
  int num_stages = kNumPartitions;  // StageName(num_stages, s) names them
  double p0_scale = 1.0;
  double sigma_translation_m = 0.0;  // after p0_scale
  double sigma_angle_rad = 0.0;      // after p0_scale
  InitResult init;
  // The detection noise (px per axis): the last running estimate (auto),
  // the value given, or 0 (off); and the options it gave the last frame.
  std::string noise_mode = "off";  // auto | fixed | off
  double noise_px = 0.0;
  TrackerOptions noise_options;
  // Re-initialisations of a lost body (TrackerOptions::reinit), with the
  // frame each ran on (InitResult::frame) and whether it won.
  std::vector<InitResult> reinits;
  PoseTrack poses;
  MarkerTrack markers;
  std::vector<FrameEstimate> frames;
};

// Called after every frame with (frames done, total).
using TrackProgress = std::function<void(int, int)>;

// A streaming run of TrackTake (a take too long to hold in memory): the
// frames come from `frame` and go to `sink` as they are tracked.
struct TrackStream {
  // The detections holding frame f (at least f; asked in increasing f, and
  // valid until the next call).
  std::function<const Detections&(int frame)> frame;
  // Every frame's estimate and model markers, in order; the TrackResult
  // then holds no per-frame data (poses, markers and frames stay empty).
  std::function<void(FrameEstimate&& estimate, const Eigen::Matrix3Xd& markers)> sink;
  // Optional, for a take of unknown length (swarmcap live): asked before
  // frame f (f = 0, 1, ...) whether there is one; false ends the take there
  // (at frame 0: InputError). Frames stay below take.info.num_frames.
  std::function<bool(int frame)> has_frame;
};

// Initialises at frame 0 (options.init) and tracks every frame of the take
// (of take.detections, or take.info.num_frames frames from `stream`; with
// options.input kPoints of take.points, which must hold
// take.info.num_frames frames, and no stream).
// Throws UsageError for invalid options, InputError for a take it cannot
// track (views that do not match the rig, no frame, init truth without
// truth).
// `proposals` (when given, one pose per frame of the take or an empty
// vector for none): a pose proposed for each frame from elsewhere (track
// --subject: the labeller of the frame's triangulated points). After the
// frame's search the proposal is refined (when the options refine) and
// kept when it costs less than the search's estimate
// (FrameEstimate::proposal_won); the next frame's search then starts from
// it. With options.proposals_first the proposal is tried before the search,
// which runs only when the proposal is not trusted.
TrackResult TrackTake(const Take& take, const BodyModel& model, const TrackerOptions& options,
                      const TrackProgress& progress = {}, const TrackStream* stream = nullptr,
                      const std::vector<Eigen::VectorXd>* proposals = nullptr);

}  // namespace swarmcap
