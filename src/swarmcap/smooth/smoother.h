// Smoothing of tracked poses over time (issue 10, part 3): the per-frame
// search throws away that bodies move smoothly; the smoother puts it back.
//
// For a window of frames t = 0 .. T-1 (a whole take, or the last lag + 1
// frames of a live one) it minimises, over the 45 x T pose parameters,
//
//   E(Q) = 1/2 sum_t sum_m sum_v rho(min(d_tmv^2, gate^2))        reprojection
//        + 1/2 sum_t || W_cv (q_{t-1} - 2 q_t + q_{t+1}) ||^2      constant velocity
//        + 1/2 sum_t || w_a (q_t - qhat_t) ||^2                    anchor
//
// d_tmv: the distance (undistorted px) from model marker m's projection in
// view v to its nearest detection; rho(s) = k^2 log(1 + s / k^2), the
// Cauchy kernel of scale k = kernel_px (Ceres' CauchyLoss). A (marker,
// view) with no detection within the gate, or a marker with fewer than
// min_views such views, costs rho(gate^2) per view: a constant, so the
// cost is continuous at the gate and an unexplained marker pays, never
// gains. qhat_t is the tracker's pose. The constant-velocity prior (zero
// acceleration) covers every t whose neighbours are both in the problem
// (frames before a fixed-lag window enter as constants).
//
// Weights, in "px-equivalent": one unit of the residual weighs as one
// pixel of one marker in one view. W_cv = diag(w) with w = the translation
// weight (px per metre of second difference) for q[0..2], the root
// rotation weight (px per radian) for q[3..5] and the joint weight for
// q[6..44], given at 25 fps and multiplied by (fps / 25)^1.5: a white-noise
// acceleration of spectral density s gives second differences of variance
// about s dt^3, so the same motion prior needs weights proportional to
// dt^-1.5. The anchor weight (px per radian or metre, not scaled) is weak:
// it only holds directions that no marker and no neighbour constrains (a
// wrist twist) where the tracker put them.
//
// Solve. Association = each marker's nearest detection within the gate in
// every view, at the current poses; with it fixed, Ceres minimises the
// robust least-squares problem (one CauchyLoss residual block per
// (frame, marker, view) pair, Jacobian = the pinhole's chained with the
// body model's analytic marker Jacobian; one block per frame for the
// anchor, one per frame triple for the prior) by Levenberg-Marquardt with
// SPARSE_NORMAL_CHOLESKY, the joint limits as bounds. Then the pairs are
// re-associated at the new poses and the problem solved again, up to
// outer_iterations times. The association's cost bounds E from above and
// equals it where it was made, so each outer step can only lower E, except
// where a marker drops under min_views; a step that raises E is rejected
// and ends the solve, so E never rises (SmootherSolveSummary).
//
// Determinism: Ceres runs on one thread (its multi-threaded evaluation
// sums in an order that depends on the thread count), so the result
// depends on the inputs only.
#pragma once

#include <memory>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "swarmcap/body/body_model.h"
#include "swarmcap/camera/rig.h"
#include "swarmcap/io/take_files.h"
#include "swarmcap/likelihood/likelihood.h"

namespace swarmcap {

enum class SmoothMode {
  kOff,       // the tracker's poses as they are
  kFixedLag,  // online: frame t is final once frame t + lag is tracked
  kOffline,   // the whole take in one solve, after tracking it
};

struct SmootherOptions {
  SmoothMode mode = SmoothMode::kOff;
  // kFixedLag: the delay in frames; after frame t is tracked the window
  // [t - lag, t] is solved and frame t - lag is emitted. >= 1.
  int lag = 5;

  // Observations (the tracker's refinement uses the same defaults,
  // RefineOptions).
  double gate_px = 20.0;   // association radius (undistorted px); > 0
  double kernel_px = 4.0;  // Cauchy kernel scale (px); > 0
  int min_views = 2;       // a marker gated in fewer views is left out; >= 1

  // Constant-velocity prior at 25 fps (scaled by (fps / 25)^1.5, above):
  // px-equivalent per metre / radian of second difference. >= 0. Chosen
  // on the built-in walk, jog, jump and wave (40 frames, exact detections
  // at the truth, and 20 mm noise / DR 0.9 / FP 20 % from jittered
  // poses): the translation weight is the one that matters for clean
  // takes; 2000 px/m moved a clean jog's markers 20 mm off the truth
  // (its pelvis bounces: the robust data term saturates at a few pixels,
  // the quadratic prior does not), 200 px/m 1.8 mm, 50 px/m 0.26 mm. The
  // rotation weights (30, 5) cost under 0.2 mm clean and take the noisy
  // takes' error from 38-42 mm to 16-19 mm.
  double velocity_weight_translation = 50.0;
  double velocity_weight_root_rotation = 30.0;
  double velocity_weight_joint = 5.0;
  // Towards the tracker's pose: px per radian (or metre). >= 0.
  double anchor_weight = 0.5;

  // kOffline on a long take: a take of at most offline_window frames is
  // solved as one problem (the whole take); a longer one in windows of
  // offline_window frames, one after the other: each window's first
  // offline_window - offline_margin frames become final, the last
  // offline_margin frames (the margin: they still lack their future) start
  // the next window from their solved poses, and the last two final poses
  // enter the next window's velocity prior as fixed poses. Memory is then
  // bounded by the window, whatever the length of the take (the solve
  // holds about 0.5 MB per frame). offline_window >= 3, 0 <= offline_margin
  // < offline_window - 1.
  int offline_window = 1000;
  int offline_margin = 100;

  int outer_iterations = 3;  // associate + solve rounds; >= 1
  int max_iterations = 8;    // Ceres iterations per round (20 gave the same error); >= 1

  bool IsValid(std::string* error) const;
};

// "off", "lag:N" or "offline" (what --smooth takes) into options->mode and
// options->lag; false with a message in *error otherwise.
bool ParseSmoothMode(const std::string& text, SmootherOptions* options, std::string* error);
// The inverse: "off", "lag:5", "offline".
std::string SmoothModeString(const SmootherOptions& options);

// The prior's weight of every parameter at this frame rate (diag of W_cv).
Eigen::VectorXd VelocityWeights(const SmootherOptions& options, double fps);

// One window: the frames' observations (prepared with SetRig / SetFrame),
// the tracker's poses, and up to two fixed poses that precede the window
// (oldest first; they enter the velocity prior only).
struct SmootherWindow {
  std::vector<const FrameObservations*> obs;
  std::vector<Eigen::VectorXd> tracked;
  std::vector<Eigen::VectorXd> before;
};

struct SmootherSolveSummary {
  double initial_cost = 0.0;  // E at the starting poses
  double final_cost = 0.0;    // E at the result; <= initial_cost
  int outer_iterations = 0;   // rounds whose step was kept
  int solver_iterations = 0;  // Ceres iterations, all rounds
  int pairs = 0;              // (frame, marker, view) pairs of the last round
};

// E(poses) for the window (the objective above).
double SmoothingCost(const BodyModel& model, double fps, const SmootherOptions& options,
                     const SmootherWindow& window, std::span<const Eigen::VectorXd> poses);

// Minimises E over *poses (one per window frame; in: the start, clamped
// into the joint limits; out: the result). Options must be valid (checked).
SmootherSolveSummary SolveSmoothingWindow(const BodyModel& model, double fps, const SmootherOptions& options,
                                          const SmootherWindow& window, std::vector<Eigen::VectorXd>* poses);

// The linear solver the solve uses, as "SPARSE_NORMAL_CHOLESKY (SUITE_SPARSE)".
std::string SmootherLinearSolverName();

struct SmoothedFrame {
  int frame = 0;
  Eigen::VectorXd q;
};

// The online smoother of SmoothMode::kFixedLag: feed it every frame as the
// tracker finishes it; each Push returns the frames that became final
// (none while the first lag frames come in, then frame t - lag).
class FixedLagSmoother {
 public:
  // `model` and `rig` must outlive it. options.lag is the delay (the mode
  // is not read). UsageError for invalid options.
  FixedLagSmoother(const BodyModel& model, const Rig& rig, double fps, const SmootherOptions& options);
  ~FixedLagSmoother();
  FixedLagSmoother(const FixedLagSmoother&) = delete;
  FixedLagSmoother& operator=(const FixedLagSmoother&) = delete;

  // Frame `frame` of `detections` (frames must come in order) and its tracked pose.
  std::vector<SmoothedFrame> Push(const Detections& detections, int frame, const Eigen::VectorXd& tracked);
  // The end of the take: the frames still in the window, as last solved.
  std::vector<SmoothedFrame> Finish();

  int solves() const { return solves_; }
  int solver_iterations() const { return solver_iterations_; }

 private:
  struct Entry;
  const BodyModel& model_;
  const Rig& rig_;
  double fps_;
  SmootherOptions options_;
  std::vector<std::unique_ptr<Entry>> window_;  // oldest first
  std::vector<std::unique_ptr<FrameObservations>> spare_;
  std::vector<Eigen::VectorXd> final_;  // the last (up to) two emitted poses
  int solves_ = 0;
  int solver_iterations_ = 0;
};

// What smoothing a take did (summary.json's "smooth").
struct SmoothSummary {
  std::string mode = "off";
  int lag = 0;                // kFixedLag only
  int frames = 0;
  int solves = 0;             // Ceres problems solved (one per frame for lag, one per window for offline)
  int solver_iterations = 0;  // over all solves
  // E of the whole take (the offline objective) at the tracker's poses and
  // at the smoothed ones: the same function for both modes.
  double cost_before = 0.0;
  double cost_after = 0.0;
  double ms = 0.0;            // the smoothing alone, all frames
  double ms_per_frame = 0.0;
  nlohmann::json ToJson(const SmootherOptions& options, double fps) const;
};

// The smoothing of a take fed frame by frame as it is tracked (frames 0,
// 1, ..., num_frames - 1, in order): what SmoothTrackedPoses does, holding
// a bounded number of frames (offline: one window, lag: lag + 1 frames and
// offline_window frames for the objective E). Each Push and Finish return
// the frames that became final, in order; summary() is complete after
// Finish. The result equals SmoothTrackedPoses's, bit for bit.
class StreamingSmoother {
 public:
  // `model` and `rig` must outlive it. UsageError for invalid options.
  StreamingSmoother(const BodyModel& model, const Rig& rig, double fps, const SmootherOptions& options,
                    int num_frames);
  ~StreamingSmoother();
  StreamingSmoother(const StreamingSmoother&) = delete;
  StreamingSmoother& operator=(const StreamingSmoother&) = delete;

  // Frame `frame` of `detections` (the next frame) and its tracked pose.
  std::vector<SmoothedFrame> Push(const Detections& detections, int frame, const Eigen::VectorXd& tracked);
  // After the last frame: the rest.
  std::vector<SmoothedFrame> Finish();
  // Raises the residuals' gate and kernel (the tracker's noise estimate,
  // issue 10) for the frames still buffered and every later solve of the
  // offline mode; lag:N keeps the options it was made with.
  void RaiseResidualScales(double gate_px, double kernel_px);
  const SmootherOptions& options() const { return options_; }
  const SmoothSummary& summary() const { return summary_; }

 private:
  struct Entry;
  // The first `count` buffered frames as a window (no frames before it) and
  // their current poses in *poses.
  SmootherWindow BufferedWindow(int count, std::vector<Eigen::VectorXd>* poses) const;
  // Solves the buffered window (offline) and makes its first `count` frames final.
  void SolveWindow(int count, std::vector<SmoothedFrame>* out);
  // Adds E of the first `count` buffered frames (all final) to the summary and drops them.
  void Account(int count);
  const BodyModel& model_;
  const Rig& rig_;
  double fps_;
  SmootherOptions options_;
  int num_frames_;
  bool whole_;  // the take fits one window: the objective is summed once, at the end, as SmoothTrackedPoses did
  std::vector<std::unique_ptr<Entry>> buffer_;  // oldest first
  int finals_in_buffer_ = 0;                    // the buffer's leading final frames
  std::vector<Eigen::VectorXd> before_tracked_, before_smoothed_;  // the last two dropped frames' poses
  std::unique_ptr<FixedLagSmoother> lag_;
  int next_frame_ = 0;
  double ms_ = 0.0;
  SmoothSummary summary_;
};

// Smooths a tracked take (poses of frames 0 .. n-1 of `detections`, in
// order) as options.mode says; kOff returns them as they are. InputError
// when the detections' views do not match the rig; UsageError for invalid
// options.
PoseTrack SmoothTrackedPoses(const BodyModel& model, const Rig& rig, const Detections& detections, double fps,
                             const PoseTrack& tracked, const SmootherOptions& options,
                             SmoothSummary* summary = nullptr);

}  // namespace swarmcap
