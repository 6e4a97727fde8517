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

#include <algorithm>
#include <array>
#include <cmath>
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
#include "swarmcap/likelihood/point_grid.h"

namespace swarmcap {

// The most views a likelihood handles (per-call scratch is on the stack).
inline constexpr int kMaxLikelihoodViews = 32;

// One frame's detections, prepared once per frame (undistorted, indexed for
// nearest-neighbour queries, epipolar distances of every detection pair
// tabulated) and then shared read-only by every thread.
//
// Nearest-neighbour index, per view (all exact: the same answers as a
// brute-force scan, ties to the lowest index; a test checks):
//  - a "nearest" grid over the detections' bounding box grown by three
//    cells, whose cells list every detection that can be the nearest one to
//    some point of the cell (those whose distance to the cell is at most
//    the smallest farthest-distance of any detection to it): a query scans
//    one short list. Queries outside that area fall back to a ring search
//    over a plain grid of the detections, with a safe stopping bound.
//  - a "gated" grid for one radius (set_gate_px, the robust likelihood's
//    gate): each cell lists the detections within the radius of some point
//    of the cell that can be the nearest detection to some point of it
//    (the nearest grid's rule over those), so NearestWithin(radius <=
//    gate), which is the nearest detection when that is within the radius,
//    scans one short list (the refinement's 20 px gate too). Larger radii
//    scan the plain grid's cells under the disc.
// Building all of it (and the pair table) takes about 0.15 ms per 4-view
// frame of ~20 detections per view (bench/likelihood_bench.cc).
class FrameObservations {
 public:
  // Prepares the cameras (projectors, fundamental matrices of every view
  // pair). Call once per take. Throws InputError (field "cameras") for an
  // empty rig or one with more than kMaxLikelihoodViews cameras.
  void SetRig(const Rig& rig);
  // Prepares frame `frame` of `detections` (views must match the rig:
  // InputError, field "views", otherwise; the frame must be in range).
  // Buffers are reused between frames: they stop reallocating once they
  // have seen the largest frame, except the undistorted matrices, which
  // reallocate when a view's detection count changes.
  void SetFrame(const Detections& detections, int frame);
  // Prepares a frame of 3-D points instead (3 x P, world, metres: a take's
  // points.csv, TrackerOptions::input points), indexed for nearest-point
  // queries within point_gate_m (PointGrid). The frame then has no 2-D
  // detections (every view empty) until the next SetFrame.
  void SetPoints(const Eigen::Matrix3Xd& points);
  // Whether the current frame is one of 3-D points (SetPoints).
  bool has_points() const { return has_points_; }
  // The current frame's 3-D points and their index (empty after SetFrame).
  const PointGrid& point_grid() const { return point_grid_; }
  const Eigen::Matrix3Xd& points() const { return point_grid_.points(); }
  int num_points() const { return point_grid_.size(); }
  // The radius (m) of the points' index: NearestPointWithin answers radii
  // up to it from the grid (larger ones by a scan). Set before SetPoints;
  // Likelihood::ConfigureObservations sets the 3-D likelihood's gate.
  void set_point_gate_m(double gate_m) { point_gate_m_ = gate_m; }
  double point_gate_m() const { return point_gate_m_; }
  // The point nearest to x (world, m) within radius_m: its index and
  // squared distance (m^2); -1 and +inf when none (or no points frame).
  int NearestPointWithin(const Eigen::Vector3d& x, double radius_m, double* dist2) const {
    return point_grid_.NearestWithin(x.data(), radius_m, dist2);
  }

  // The radius (px) that NearestWithin answers from its gated grid; <= 0
  // for none (every radius then takes the general path, which gives the
  // same answers, more slowly). Kept across frames; set before SetFrame, or
  // after it (the current frame's gated grid is then rebuilt).
  // Likelihood::ConfigureObservations sets it for a likelihood.
  void set_gate_px(double gate_px);
  double gate_px() const { return gate_px_; }

  // Whether SetFrame builds the nearest grid (default true). Only Nearest
  // reads it (the epipolar likelihood); without it Nearest gives the same
  // answers from the ring search over the plain grid, more slowly, and
  // SetFrame saves the grid's construction (its cells times the
  // detections, per view). Takes effect at the next SetFrame.
  // Likelihood::ConfigureObservations clears it for the likelihoods that
  // never call Nearest.
  void set_nearest_grid(bool build) { nearest_grid_ = build; }
  bool nearest_grid() const { return nearest_grid_; }

  // Cell size (px) of every grid for the following SetFrame calls; 0 (the
  // default) picks sizes from the detections' spread and the gate. For
  // tests and tuning.
  void set_grid_cell_px(double cell_px) { grid_cell_px_ = cell_px; }

  int num_views() const { return static_cast<int>(projectors_.size()); }
  // P = K [R | t] of `view` (row-major 3 x 4, undistorted pixels).
  const std::array<double, 12>& projection(int view) const { return projection_[view]; }
  // World point (metres) -> undistorted pixel of `view`, through the 3 x 4
  // matrix P = K [R | t]: the projection both likelihoods use. False (u, v
  // untouched) when the point is not in front of the camera (z_cam <=
  // kMinDepthM). projector(view) gives the same pixels up to rounding.
  inline bool Project(int view, const double* x_world, double* u, double* v) const;
  bool Project(int view, const Eigen::Vector3d& x_world, Eigen::Vector2d* px) const {
    return Project(view, x_world.data(), &px->x(), &px->y());
  }
  // The camera's projector without distortion terms.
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
  // when none).
  inline int Nearest(int view, const Eigen::Vector2d& px, double* dist2) const;
  // As Nearest, but only within `radius_px` (squared distance <= radius^2);
  // -1 (and +inf) when none is that close.
  inline int NearestWithin(int view, const Eigen::Vector2d& px, double radius_px, double* dist2) const;

  // The squared symmetric epipolar distance d_se(a, b)^2 (paper eq. 5)
  // between detection a of view i and detection b of view j, i < j: from
  // a table built by SetFrame (when all pairs of all views hold at most
  // kMaxPairTableEntries entries; computed on the fly otherwise, with the
  // same arithmetic).
  inline double PairDistance2(int i, int a, int j, int b) const;
  // d(F a, b)^2 + d(F^T b, a)^2 for undistorted pixels a (view i) and b
  // (view j) with F = F_ij; both point-line distances share the numerator
  // b~^T F a~. A degenerate line (l1 = l2 = 0) gives 0 if the point is on
  // it and +inf otherwise, as PointLineDistance (geometry/epipolar.h).
  static inline double SymmetricEpipolarDistance2(const Eigen::Matrix3d& f, const double* a, const double* b);

  static constexpr long kMaxPairTableEntries = 1L << 16;

  // One view's gated grid, for loops that query many points against the
  // gate (NearestWithin's fast path). Valid until the next SetFrame or
  // set_gate_px; with gate_px() <= 0 it finds nothing.
  struct GateGrid {
    const int* start;
    const int* index;
    const double* xy;
    double origin_u, origin_v, inv_cell;
    int cols, rows;
    double cols_f, rows_f;  // the same as doubles
    double radius2;  // gate_px^2 (NearestWithin: radius_px^2, radius_px <= gate_px)
    // As NearestWithin(view, (u, v), gate_px, dist2).
    inline int Find(double u, double v, double* dist2) const;
  };
  GateGrid gate_grid(int view) const {
    const CellLists& g = index_[view].gated;
    return {g.start.data(), g.index.data(), g.xy.data(), g.origin_u, g.origin_v, g.inv_cell,
            g.cols, g.rows, static_cast<double>(g.cols), static_cast<double>(g.rows), gate_px_ * gate_px_};
  }

 private:
  // Candidate lists over a uniform grid (cells row-major, compressed:
  // cell c's candidates are start[c] .. start[c + 1] of index / xy).
  struct CellLists {
    double origin_u = 0.0, origin_v = 0.0;
    double cell_px = 1.0, inv_cell = 1.0;
    int cols = 0, rows = 0;
    std::vector<int> start;   // cols * rows + 1
    std::vector<int> index;   // detection ids
    std::vector<double> xy;   // their pixels, interleaved u, v
  };
  struct ViewIndex {
    CellLists points;   // every detection in the one cell it lies in
    CellLists nearest;  // possible nearest detections of each cell
    CellLists gated;    // possible nearest detections within gate_px_ of each cell
    std::vector<int> scratch;
    std::vector<double> scratch_d;
  };
  void BuildIndex(int view);
  void BuildPointGrid(const Eigen::Matrix2Xd& points, ViewIndex* x) const;
  void BuildNearestLists(const Eigen::Matrix2Xd& points, ViewIndex* x) const;
  void BuildGatedLists(const Eigen::Matrix2Xd& points, ViewIndex* x) const;
  void BuildPairTable();
  // The general paths (out of line): a ring search over the plain grid,
  // and a scan of the plain grid's cells under the disc.
  int NearestRing(int view, const Eigen::Vector2d& px, double* dist2) const;
  int NearestWithinScan(int view, const Eigen::Vector2d& px, double radius_px, double* dist2) const;

  // Margin (px) on the cells' boundaries: a query is binned by
  // floor((x - origin) / cell) in floating point, so cells are widened by
  // this much when lists and stopping bounds are made, to stay exact
  // whatever the rounding.
  static constexpr double kCellEps = 1e-6;
  // The cell coordinate of f = (x - origin) * inv_cell, clamped to
  // [0, n - 1] (NaN goes to 0).
  static int ClampCell(double f, int n) {
    if (!(f > 0.0)) return 0;
    if (f >= n - 1) return n - 1;
    return static_cast<int>(f);
  }
  // Lexicographic (squared distance, index) order: ties go to the lowest
  // index whatever order the candidates are visited in.
  static bool Better(double d2, int id, double best_d2, int best_id) {
    return d2 < best_d2 || (d2 == best_d2 && id < best_id);
  }

  std::vector<Camera> cameras_;
  std::vector<CameraProjector> projectors_;  // undistorted projection (no distortion terms)
  std::vector<std::array<double, 12>> projection_;  // P = K [R | t], row-major
  std::vector<Eigen::Matrix3d> fundamental_;
  std::vector<Eigen::Matrix2Xd> undistorted_;
  std::vector<ViewIndex> index_;
  // d_se^2 of every detection pair of every view pair i < j:
  // pair_d2_[pair_offset_[i * V + j] + a * K_j + b]; empty when too large.
  std::vector<double> pair_d2_;
  std::vector<long> pair_offset_;
  bool has_frame_ = false;
  bool has_points_ = false;
  PointGrid point_grid_;
  double point_gate_m_ = 0.1;
  double gate_px_ = 0.0;
  double grid_cell_px_ = 0.0;
  bool nearest_grid_ = true;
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

  // Sets what this likelihood wants prepared in the observations it will
  // score against (the robust one: its gate, for NearestWithin's fast
  // path; the robust and points ones: no nearest grid, which they never
  // read). Optional: scores are the same without it. Call once after
  // SetRig.
  virtual void ConfigureObservations(FrameObservations* obs) const { (void)obs; }

 protected:
  Likelihood() = default;
};

struct LikelihoodOptions {
  // "epipolar" (the paper's) or "robust" (ours), on 2-D detections;
  // "points": the 3-D nearest-point likelihood, on a frame of 3-D points
  // (FrameObservations::SetPoints; the tracker picks it for
  // TrackerOptions::input points).
  std::string type = "robust";

  // epipolar: s_m = epipolar_scale * d_se(T_m) (px). PSO ignores the scale;
  // it sets the temperature of particle-filter weights.
  double epipolar_scale = 0.1;  // 1 / px, > 0

  // robust: per view, the reprojection distance d (px) of the marker to the
  // nearest detection within gate_px, through the kernel
  // rho(d) = scale^2 log(1 + (d / scale)^2) (Cauchy); a view with no
  // detection inside the gate (or where the marker is behind the camera)
  // contributes miss_penalty_px2. The marker's score is the mean over all
  // views, divided by scale^2 (unitless). With epipolar_weight > 0 it adds
  // that weight times the mean over all view pairs of rho(d_se) / scale^2
  // between the two views' gated detections, a pair missing one costing
  // the miss penalty / scale^2 (so that fewer matches never pay less).
  //
  // Defaults (docs/LIKELIHOOD.md has the study): our rigs see the subject
  // at 0.14-0.27 px per mm (the ring is fitted tightly around the motion),
  // so the experiments' 3D noise of 20 mm is 3-5 px per image axis and
  // 40 mm 6-11 px. The kernel scale (5 px) is the 20 mm noise: nearly
  // quadratic for inliers, log-flat for detections a few scales away. The
  // gate (25 px, ~100 mm at the subject, 5 sigma of the 20 mm noise, 2.5
  // sigma of the 40 mm one) is wide enough for the swarm's basin (15 px
  // lost clean walks) and no wider, since with misses (DR 0.6) a wider
  // gate lets markers latch onto their neighbours' detections (35 px was
  // worse). A missing view costs rho(gate), the same as the farthest gated
  // match, so the cost is continuous at the gate (a lower penalty tracked
  // worse). The epipolar term gave no gain and is off.
  double gate_px = 25.0;          // > 0
  double kernel_scale_px = 5.0;   // > 0
  double miss_penalty_px2 = -1;   // < 0: rho(gate_px); else >= 0
  double epipolar_weight = 0.0;   // >= 0

  // points: the same robust kernel in 3-D, metres. Per marker, d (m) = the
  // distance to the frame's nearest point within point_gate_m, through
  // rho(d) = c^2 log(1 + (d / c)^2) with c = point_kernel_scale_m; no point
  // within the gate costs rho(gate); the score is rho / c^2 (unitless, as
  // the robust one's). Points no marker is near (ghosts, clutter) cost
  // nothing. Defaults: c = 10 mm, the noise of a marker system's 3-D
  // reconstruction under the experiments' 10 mm noise (and still nearly
  // quadratic for the sub-millimetre residuals of clean points); the gate,
  // 100 mm, is the 2-D gate's size at the subject (25 px at ~4 mm per px),
  // the swarm's basin, and well below the body's extent.
  double point_gate_m = 0.1;           // > 0
  double point_kernel_scale_m = 0.01;  // > 0

  bool IsValid(std::string* error) const;
};

// Throws UsageError for an unknown type or invalid options.
std::unique_ptr<Likelihood> MakeLikelihood(const LikelihoodOptions& options);

// ---- implementation of the inline functions (the likelihoods' hot loop) ----

inline int FrameObservations::Nearest(int view, const Eigen::Vector2d& px, double* dist2) const {
  const CellLists& g = index_[view].nearest;
  const double fu = (px.x() - g.origin_u) * g.inv_cell;
  const double fv = (px.y() - g.origin_v) * g.inv_cell;
  // Inside the nearest grid (false for NaN, and for a view without
  // detections, whose grid has no cells).
  if (fu >= 0.0 && fv >= 0.0 && fu < g.cols && fv < g.rows) {
    const int c = static_cast<int>(fv) * g.cols + static_cast<int>(fu);
    const double u = px.x(), v = px.y();
    double best_d2 = std::numeric_limits<double>::infinity();
    int best_id = -1;
    const int end = g.start[c + 1];
    for (int k = g.start[c]; k < end; ++k) {
      const double du = g.xy[2 * k] - u;
      const double dv = g.xy[2 * k + 1] - v;
      const double d2 = du * du + dv * dv;
      if (Better(d2, g.index[k], best_d2, best_id)) {
        best_d2 = d2;
        best_id = g.index[k];
      }
    }
    *dist2 = best_d2;
    return best_id;
  }
  return NearestRing(view, px, dist2);
}

inline bool FrameObservations::Project(int view, const double* x, double* u, double* v) const {
  const double* p = projection_[view].data();
  const double zc = p[8] * x[0] + p[9] * x[1] + p[10] * x[2] + p[11];
  if (!(zc > kMinDepthM)) return false;
  const double inv_z = 1.0 / zc;
  *u = (p[0] * x[0] + p[1] * x[1] + p[2] * x[2] + p[3]) * inv_z;
  *v = (p[4] * x[0] + p[5] * x[1] + p[6] * x[2] + p[7]) * inv_z;
  return true;
}

inline int FrameObservations::GateGrid::Find(double u, double v, double* dist2) const {
  const double fu = (u - origin_u) * inv_cell;
  const double fv = (v - origin_v) * inv_cell;
  *dist2 = std::numeric_limits<double>::infinity();
  // The gated grid covers the detections' box grown by more than the gate:
  // outside it nothing is within the radius (a view without detections has
  // no cells).
  if (!(fu >= 0.0 && fv >= 0.0 && fu < cols_f && fv < rows_f)) return -1;
  const int c = static_cast<int>(fv) * cols + static_cast<int>(fu);
  double best_d2 = radius2;
  int best_id = -1;
  const int end = start[c + 1];
  for (int k = start[c]; k < end; ++k) {
    const double du = xy[2 * k] - u;
    const double dv = xy[2 * k + 1] - v;
    const double d2 = du * du + dv * dv;
    // Within the radius (d2 <= r^2), then the lexicographic order.
    if (d2 < best_d2 || (d2 == best_d2 && (best_id < 0 || index[k] < best_id))) {
      best_d2 = d2;
      best_id = index[k];
    }
  }
  if (best_id >= 0) *dist2 = best_d2;
  return best_id;
}

inline int FrameObservations::NearestWithin(int view, const Eigen::Vector2d& px, double radius_px,
                                            double* dist2) const {
  if (!(gate_px_ > 0.0) || !(radius_px <= gate_px_)) return NearestWithinScan(view, px, radius_px, dist2);
  // A detection within radius_px <= gate_px of the query is within the
  // gate of its cell, so it is on the cell's list: the same answer.
  GateGrid grid = gate_grid(view);
  grid.radius2 = radius_px * radius_px;
  return grid.Find(px.x(), px.y(), dist2);
}

inline double FrameObservations::SymmetricEpipolarDistance2(const Eigen::Matrix3d& f, const double* a,
                                                            const double* b) {
  const double l0 = f(0, 0) * a[0] + f(0, 1) * a[1] + f(0, 2);
  const double l1 = f(1, 0) * a[0] + f(1, 1) * a[1] + f(1, 2);
  const double l2 = f(2, 0) * a[0] + f(2, 1) * a[1] + f(2, 2);
  const double e = l0 * b[0] + l1 * b[1] + l2;
  const double m0 = f(0, 0) * b[0] + f(1, 0) * b[1] + f(2, 0);
  const double m1 = f(0, 1) * b[0] + f(1, 1) * b[1] + f(2, 1);
  const double n_j = l0 * l0 + l1 * l1;
  const double n_i = m0 * m0 + m1 * m1;
  const double e2 = e * e;
  if (n_j > 0.0 && n_i > 0.0) return e2 / n_j + e2 / n_i;
  if (e2 == 0.0) return 0.0;
  return std::numeric_limits<double>::infinity();
}

inline double FrameObservations::PairDistance2(int i, int a, int j, int b) const {
  if (!pair_d2_.empty()) {
    return pair_d2_[pair_offset_[i * num_views() + j] + static_cast<long>(a) * num_detections(j) + b];
  }
  return SymmetricEpipolarDistance2(fundamental(i, j), undistorted_[i].col(a).data(),
                                    undistorted_[j].col(b).data());
}

}  // namespace swarmcap
