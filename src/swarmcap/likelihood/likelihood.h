// Likelihoods: how well a body pose explains one frame's 2D detections.
// One small interface; implementations are made by MakeLikelihood().
//
// Convention: a likelihood gives every model marker m a score s_m >= 0
// (lower is better). The pose's cost is the mean over the M = 19 markers,
//   cost = (1/M) sum_m s_m,
// and its weight (the paper's eq. 7) is w = exp(-cost / temperature).
// PSO only ranks costs; particle filters use the weight.
//
// Everything works on undistorted pixels: FrameObservations undistorts the
// detections once per frame, and markers are projected with the ideal
// pinhole of each camera (same K, no distortion terms). See
// docs/LIKELIHOOD.md for the two likelihoods and how the defaults were
// chosen.
#pragma once

#include <limits>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "swarmcap/body/body_model.h"
#include "swarmcap/camera/camera.h"
#include "swarmcap/camera/rig.h"
#include "swarmcap/io/take_files.h"

namespace swarmcap {

// The most views a likelihood handles (per-call scratch is on the stack).
inline constexpr int kMaxLikelihoodViews = 32;

// One frame's detections, prepared once per frame (undistorted, indexed for
// nearest-neighbour queries) and then shared read-only by every thread.
class FrameObservations {
 public:
  // Prepares the cameras (projectors, fundamental matrices of every view
  // pair). Call once per take. Throws InputError (field "cameras") for an
  // empty rig or one with more than kMaxLikelihoodViews cameras.
  void SetRig(const Rig& rig);
  // Prepares frame `frame` of `detections` (views must match the rig:
  // InputError, field "views", otherwise; the frame must be in range).
  // Buffers are reused between frames: the grids never reallocate once
  // they have seen the largest frame, the undistorted matrices only when a
  // view's detection count changes.
  void SetFrame(const Detections& detections, int frame);

  int num_views() const { return static_cast<int>(projectors_.size()); }
  const CameraProjector& projector(int view) const { return projectors_[view]; }
  const Camera& camera(int view) const { return cameras_[view]; }
  // F_ij: x_j^T F_ij x_i = 0 for undistorted pixels x_i (view i), x_j (view j).
  // Unit Frobenius norm; zero on the diagonal (i == j).
  const Eigen::Matrix3d& fundamental(int i, int j) const { return fundamental_[i * num_views() + j]; }
  // Undistorted detections of a view (2 x K, pixels of the ideal pinhole with the same K).
  const Eigen::Matrix2Xd& undistorted(int view) const { return undistorted_[view]; }
  int num_detections(int view) const { return static_cast<int>(undistorted_[view].cols()); }

  // The detection of `view` nearest to the undistorted pixel `px`: its
  // index (-1 when the view has none) and squared distance (px^2; +inf
  // when none). Exact: the same answer as a brute-force scan, ties going
  // to the lowest index (a ring search over the grid with a safe stopping
  // bound).
  int Nearest(int view, const Eigen::Vector2d& px, double* dist2) const;
  // As Nearest, but only within `radius_px` (squared distance <= radius^2);
  // -1 (and +inf) when none is that close. Scans only the grid cells the
  // disc overlaps.
  int NearestWithin(int view, const Eigen::Vector2d& px, double radius_px, double* dist2) const;

  // Grid cell size (px) for the following SetFrame calls; 0 (the default)
  // picks one per view from the detections' spread (about one detection per
  // cell, at least 8 px). For tests and tuning.
  void set_grid_cell_px(double cell_px) { grid_cell_px_ = cell_px; }

 private:
  // A uniform grid per view for nearest-neighbour queries, over the
  // bounding box of the view's detections. Cells are numbered row-major, so
  // the cells of a row segment are contiguous in `xy`/`index`.
  struct Grid {
    double cell_px = 32.0;
    double inv_cell = 1.0 / 32.0;
    int cols = 0, rows = 0;
    double origin_u = 0.0, origin_v = 0.0;
    std::vector<int> start;   // cols*rows+1 offsets into index
    std::vector<int> index;   // detection ids, grouped by cell
    std::vector<double> xy;   // their undistorted pixels, interleaved u, v (same order)
    std::vector<int> cell_of; // scratch: the cell of each detection
  };
  void BuildGrid(const Eigen::Matrix2Xd& points, Grid* grid) const;

  std::vector<Camera> cameras_;
  std::vector<CameraProjector> projectors_;  // undistorted projection (no distortion terms)
  std::vector<Eigen::Matrix3d> fundamental_;
  std::vector<Eigen::Matrix2Xd> undistorted_;
  std::vector<Grid> grids_;
  double grid_cell_px_ = 0.0;
};

class Likelihood {
 public:
  virtual ~Likelihood() = default;
  Likelihood(const Likelihood&) = delete;
  Likelihood& operator=(const Likelihood&) = delete;

  virtual std::string name() const = 0;
  // Writes scores[m] for every marker m in `markers`, from the marker
  // positions of `data` (after forward kinematics). `scores` is indexed by
  // marker id (kNumMarkers entries); other entries are left untouched, and
  // a marker's score does not depend on which other markers are asked for.
  // Thread-safe (const): any per-call scratch lives on the stack. No heap
  // allocation.
  virtual void MarkerScores(const FrameObservations& obs, const BodyData& data,
                            std::span<const int> markers, double* scores) const = 0;

  // The cost (1/M) sum_m s_m of every marker of `data`, summed in marker
  // order (StageEvaluator sums the same way, so the two agree exactly).
  double Cost(const FrameObservations& obs, const BodyData& data) const;

 protected:
  Likelihood() = default;
};

struct LikelihoodOptions {
  std::string type = "robust";  // "epipolar" (the paper's) or "robust" (ours)

  // epipolar: s_m = epipolar_scale * d_se(T_m) (px). PSO ignores the scale;
  // it sets the temperature of particle-filter weights.
  double epipolar_scale = 0.1;  // 1 / px, > 0

  // robust: per view, the reprojection distance d (px) of the marker to the
  // nearest detection within gate_px, through the kernel
  // rho(d) = scale^2 log(1 + (d / scale)^2) (Cauchy); a view with no
  // detection inside the gate (or where the marker is behind the camera)
  // contributes miss_penalty_px2. The marker's score is the mean over all
  // views, divided by scale^2 (unitless), plus epipolar_weight times the
  // epipolar score (epipolar_scale * d_se) of the gated detections.
  //
  // Defaults (docs/LIKELIHOOD.md): the noise of the experiments reaches
  // sigma = 40 mm per axis in 3D, about 5 px per image axis at 5 m with
  // f = 610 px, so a true detection lies within 3.7 sigma = 18 px of its
  // marker's projection 99.9 % of the time; the gate (25 px, ~200 mm at
  // 5 m) keeps those and still gives the swarm a basin of a few motion-model
  // sigmas; the kernel scale (4 px) keeps the kernel nearly quadratic
  // over the clean-data and 20 mm range and
  // flattens beyond 2-3 sigma of the worst noise, so a wrong detection
  // costs little more than a miss. Missing views cost rho(gate), the same
  // as the farthest gated match, so the cost is continuous at the gate.
  double gate_px = 25.0;          // > 0
  double kernel_scale_px = 4.0;   // > 0
  double miss_penalty_px2 = -1;   // < 0: rho(gate_px); else >= 0
  double epipolar_weight = 0.0;   // >= 0

  bool IsValid(std::string* error) const;
};

// Throws UsageError for an unknown type or invalid options.
std::unique_ptr<Likelihood> MakeLikelihood(const LikelihoodOptions& options);

}  // namespace swarmcap
