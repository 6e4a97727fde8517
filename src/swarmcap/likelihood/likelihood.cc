#include "swarmcap/likelihood/likelihood.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "swarmcap/geometry/epipolar.h"
#include "swarmcap/likelihood/fast_log.h"
#include "swarmcap/util/error.h"

namespace swarmcap {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// A grid has at most this many cells per side (far-away detections grow
// the cells instead).
constexpr int kMaxGridSide = 256;
// Automatic cell sizes (px), at least kMinCellPx. The plain grid: about
// one detection per cell of the detections' box. The nearest grid: half
// that (about four cells per detection, ~2-3 candidates per cell near the
// body), at most kMaxNearestCellPx, over the box grown by
// kNearestMarginCells cells.
constexpr double kMinCellPx = 8.0;
// The gated grid: a quarter of the gate (its cells keep only the possible
// nearest detections, fewer the smaller the cell; at 25 px a cell holds
// ~1.3 of a 53-marker squat's detections, against ~2 with cells of half
// the gate), at least kMinGatedCellPx.
constexpr double kGatedCellsPerGate = 0.25;
constexpr double kMinGatedCellPx = 4.0;
constexpr double kMaxNearestCellPx = 48.0;
constexpr double kNearestMarginCells = 3.0;

// The extended symmetric epipolar distance (eq. 4) of k detections, one
// per view (views ascending): sqrt of the sum of d_se^2 over ALL pairs
// a < b. (The printed limits of eq. 4, i <= k-2 and j <= k-1, would leave
// the last view out of every pair; we read them as all pairs, 6 for 4
// views.)
inline double ExtendedEpipolarDistance(const FrameObservations& obs, int k, const int* views,
                                       const int* ids) {
  double sum = 0.0;
  for (int a = 0; a + 1 < k; ++a) {
    for (int b = a + 1; b < k; ++b) sum += obs.PairDistance2(views[a], ids[a], views[b], ids[b]);
  }
  return std::sqrt(sum);
}

// ---- epipolar: the paper's likelihood (section II.C, after Canton-Ferrer
// et al. 2010) ----
//
// For marker x_m: p_mn = P_n(x_m) in every view n (eq. 2, undistorted
// projection); t_n = the detection of view n nearest to p_mn (eq. 3, the
// arg min); T_m = {t_n}; s_m = epipolar_scale * d_se(T_m) (eq. 4-6).
// Views with no detection at all, and views where x_m is behind the camera
// (no projection), are left out of T_m; with fewer than two views left the
// sum of eq. 4 is empty and s_m = 0.
//
// As written there is no reprojection term: the pose enters only through
// WHICH detections are picked, so the cost is piecewise constant in the
// pose (a plateau around the optimum: every pose whose projections keep
// the same nearest detections scores the same), and a mutually consistent
// set of detections of the wrong marker scores as well as the right one.
// A missed detection is replaced by whatever detection is nearest, however
// far. We implement it as written and measure what it gives.
class EpipolarLikelihood final : public Likelihood {
 public:
  explicit EpipolarLikelihood(const LikelihoodOptions& o) : scale_(o.epipolar_scale) {}
  std::string name() const override { return "epipolar"; }

  void MarkerScores(const FrameObservations& obs, const BodyData& data,
                    std::span<const int> markers, double* scores) const override {
    const int num_views = obs.num_views();
    int views[kMaxLikelihoodViews];
    int ids[kMaxLikelihoodViews];
    for (const int m : markers) {
      const double* x = data.markers.col(m).data();
      int k = 0;
      for (int v = 0; v < num_views; ++v) {
        Eigen::Vector2d px;
        if (!obs.Project(v, x, &px.x(), &px.y())) continue;
        double d2;
        const int id = obs.Nearest(v, px, &d2);
        if (id < 0) continue;
        views[k] = v;
        ids[k] = id;
        ++k;
      }
      scores[m] = scale_ * ExtendedEpipolarDistance(obs, k, views, ids);
    }
  }

 private:
  double scale_;
};

// ---- robust: ours ----
//
// Per view: d = distance of the marker's projection to the nearest
// detection within the gate; the view contributes log(1 + d^2 / c^2)
// (= rho(d) / c^2, Cauchy kernel of scale c), or miss / c^2 when no
// detection is inside the gate or the marker is behind the camera. The
// score is the mean over all views (so a marker is always compared with
// the same number of terms), plus, with epipolar_weight > 0, that weight
// times the mean over ALL view pairs of log(1 + d_se^2 / c^2) between the
// two views' gated detections, a pair with a view that found none costing
// miss / c^2 like a missed view. (A plain d_se over the gated detections
// would reward poses that match fewer views: with one match left it is 0.)
class RobustLikelihood final : public Likelihood {
 public:
  explicit RobustLikelihood(const LikelihoodOptions& o)
      : gate_(o.gate_px),
        inv_c2_(1.0 / (o.kernel_scale_px * o.kernel_scale_px)),
        epipolar_weight_(o.epipolar_weight) {
    const double c2 = o.kernel_scale_px * o.kernel_scale_px;
    const double miss = o.miss_penalty_px2 < 0.0 ? c2 * std::log1p(o.gate_px * o.gate_px / c2) : o.miss_penalty_px2;
    miss_ = miss / c2;
  }
  std::string name() const override { return "robust"; }
  void ConfigureObservations(FrameObservations* obs) const override {
    obs->set_gate_px(gate_);
    obs->set_nearest_grid(false);
  }

  void MarkerScores(const FrameObservations& obs, const BodyData& data,
                    std::span<const int> markers, double* scores) const override {
    const int num_views = obs.num_views();
    const double inv_views = 1.0 / num_views;
    const bool fast = obs.gate_px() == gate_;
    // Views outer, in chunks of up to kChunk markers; d2 < 0 marks a miss.
    // The chunk's coordinates are gathered by axis once, so that each
    // view's projection of the whole chunk is one loop the compiler
    // vectorises (the same arithmetic per marker as
    // FrameObservations::Project: bit-identical pixels), then the grid
    // lookups run marker by marker.
    constexpr int kChunk = 32;
    double d2s[kChunk][kMaxLikelihoodViews];
    int ids[kChunk][kMaxLikelihoodViews];
    double xs[kChunk], ys[kChunk], zs[kChunk];
    double zc[kChunk], us[kChunk], ws[kChunk];
    for (size_t first = 0; first < markers.size(); first += kChunk) {
      const int n = static_cast<int>(std::min<size_t>(kChunk, markers.size() - first));
      for (int i = 0; i < n; ++i) {
        const double* x = data.markers.col(markers[first + i]).data();
        xs[i] = x[0];
        ys[i] = x[1];
        zs[i] = x[2];
      }
      for (int v = 0; v < num_views; ++v) {
        if (fast) {
          const std::array<double, 12> p = obs.projection(v);
          for (int i = 0; i < n; ++i) {
            // (u, w are not used where zc <= kMinDepthM.)
            zc[i] = p[8] * xs[i] + p[9] * ys[i] + p[10] * zs[i] + p[11];
            const double inv_z = 1.0 / zc[i];
            us[i] = (p[0] * xs[i] + p[1] * ys[i] + p[2] * zs[i] + p[3]) * inv_z;
            ws[i] = (p[4] * xs[i] + p[5] * ys[i] + p[6] * zs[i] + p[7]) * inv_z;
          }
          const FrameObservations::GateGrid grid = obs.gate_grid(v);
          for (int i = 0; i < n; ++i) {
            double d2 = -1.0;
            int id = -1;
            if (zc[i] > kMinDepthM) id = grid.Find(us[i], ws[i], &d2);
            d2s[i][v] = id >= 0 ? d2 : -1.0;
            ids[i][v] = id;
          }
        } else {
          for (int i = 0; i < n; ++i) {
            const double x[3] = {xs[i], ys[i], zs[i]};
            Eigen::Vector2d px;
            double d2 = -1.0;
            int id = -1;
            if (obs.Project(v, x, &px.x(), &px.y())) id = obs.NearestWithin(v, px, gate_, &d2);
            d2s[i][v] = id >= 0 ? d2 : -1.0;
            ids[i][v] = id;
          }
        }
      }
      // Then per marker the kernel of each matched view (independent: the
      // logs overlap instead of forming one chain) and the misses.
      for (int i = 0; i < n; ++i) {
        double sum = 0.0;
        int misses = 0;
        for (int v = 0; v < num_views; ++v) {
          if (d2s[i][v] < 0.0) {
            ++misses;
          } else {
            sum += internal::Log1pNonNegative(d2s[i][v] * inv_c2_);
          }
        }
        double s = (sum + misses * miss_) * inv_views;
        if (epipolar_weight_ > 0.0 && num_views > 1) {
          double pair_sum = 0.0;
          for (int a = 0; a + 1 < num_views; ++a) {
            for (int b = a + 1; b < num_views; ++b) {
              if (ids[i][a] < 0 || ids[i][b] < 0) {
                pair_sum += miss_;
              } else {
                pair_sum += internal::Log1pNonNegative(obs.PairDistance2(a, ids[i][a], b, ids[i][b]) * inv_c2_);
              }
            }
          }
          s += epipolar_weight_ * pair_sum * (2.0 / (num_views * (num_views - 1)));
        }
        scores[markers[first + i]] = s;
      }
    }
  }

 private:
  double gate_;
  double inv_c2_;
  double epipolar_weight_;
  double miss_;  // miss penalty / c^2
};

// The 3-D nearest-point likelihood (LikelihoodOptions::type "points"): the
// robust kernel on the distance (m) of each marker to the frame's nearest
// point within the gate, rho(gate) when none. One grid lookup per marker.
class PointLikelihood final : public Likelihood {
 public:
  explicit PointLikelihood(const LikelihoodOptions& o)
      : gate_(o.point_gate_m),
        inv_c2_(1.0 / (o.point_kernel_scale_m * o.point_kernel_scale_m)),
        miss_(std::log1p(o.point_gate_m * o.point_gate_m * inv_c2_)) {}
  std::string name() const override { return "points"; }
  void ConfigureObservations(FrameObservations* obs) const override {
    obs->set_point_gate_m(gate_);
    obs->set_nearest_grid(false);
  }

  void MarkerScores(const FrameObservations& obs, const BodyData& data, std::span<const int> markers,
                    double* scores) const override {
    const PointGrid& grid = obs.point_grid();
    for (int m : markers) {
      double d2 = 0.0;
      const int id = grid.NearestWithin(data.markers.col(m).data(), gate_, &d2);
      scores[m] = id >= 0 ? internal::Log1pNonNegative(d2 * inv_c2_) : miss_;
    }
  }

 private:
  double gate_;
  double inv_c2_;
  double miss_;  // rho(gate) / c^2
};

// Sizes a grid over [u0, u1] x [v0, v1] with cells of about `cell` px
// (grown so that neither side exceeds kMaxGridSide cells).
template <typename Lists>
void SizeGrid(double u0, double v0, double u1, double v1, double cell, Lists* g) {
  const double w = u1 - u0, h = v1 - v0;
  cell = std::max(cell, std::max(w, h) / (kMaxGridSide - 1));
  g->origin_u = u0;
  g->origin_v = v0;
  g->cell_px = cell;
  g->inv_cell = 1.0 / cell;
  g->cols = std::min(kMaxGridSide, static_cast<int>(w * g->inv_cell) + 1);
  g->rows = std::min(kMaxGridSide, static_cast<int>(h * g->inv_cell) + 1);
}

// The squared distance from (pu, pv) to the rectangle [x0, x1] x [y0, y1]
// (0 inside).
inline double MinDist2(double pu, double pv, double x0, double y0, double x1, double y1) {
  const double du = std::max(std::max(x0 - pu, pu - x1), 0.0);
  const double dv = std::max(std::max(y0 - pv, pv - y1), 0.0);
  return du * du + dv * dv;
}

}  // namespace

// ---- FrameObservations ----

void FrameObservations::SetRig(const Rig& rig) {
  const int n = rig.num_cameras();
  if (n < 1 || n > kMaxLikelihoodViews) {
    throw InputError("rig", 0, "cameras",
                     "a likelihood needs 1 to " + std::to_string(kMaxLikelihoodViews) +
                         " cameras, got " + std::to_string(n));
  }
  cameras_ = rig.cameras;
  projectors_.clear();
  projectors_.reserve(n);
  projection_.resize(n);
  for (int v = 0; v < n; ++v) {
    Camera ideal = cameras_[v];
    ideal.dist.setZero();
    projectors_.emplace_back(ideal);
    const Matrix34d p = ideal.ProjectionMatrix();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) projection_[v][4 * r + c] = p(r, c);
    }
  }
  fundamental_.assign(static_cast<size_t>(n) * n, Eigen::Matrix3d::Zero());
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      if (i == j) continue;
      const Camera& a = cameras_[i];
      const Camera& b = cameras_[j];
      fundamental_[i * n + j] = FundamentalFromCameras(a.K, a.R, a.t, b.K, b.R, b.t);
    }
  }
  undistorted_.assign(n, Eigen::Matrix2Xd(2, 0));
  index_.assign(n, ViewIndex{});
  pair_offset_.assign(static_cast<size_t>(n) * n, -1);
  pair_d2_.clear();
  has_frame_ = false;
  for (int v = 0; v < n; ++v) BuildIndex(v);  // empty views until SetFrame
}

void FrameObservations::SetFrame(const Detections& detections, int frame) {
  SWARMCAP_CHECK_MSG(frame >= 0 && frame < detections.num_frames(), "SetFrame: frame out of range");
  if (detections.num_views() != num_views()) {
    throw InputError("detections", 0, "views",
                     "detections have " + std::to_string(detections.num_views()) +
                         " views, the rig has " + std::to_string(num_views()));
  }
  for (int v = 0; v < num_views(); ++v) {
    const Eigen::Matrix2Xd& d = detections.At(frame, v);
    Eigen::Matrix2Xd& u = undistorted_[v];
    if (u.cols() != d.cols()) u.resize(2, d.cols());
    const Camera& cam = cameras_[v];
    if (cam.HasDistortion()) {
      for (Eigen::Index k = 0; k < d.cols(); ++k) u.col(k) = cam.Undistort(d.col(k));
    } else {
      u = d;
    }
    BuildIndex(v);
  }
  BuildPairTable();
  has_frame_ = true;
  if (has_points_) {
    point_grid_.Build(Eigen::Matrix3Xd(3, 0), point_gate_m_);
    has_points_ = false;
  }
}

void FrameObservations::SetPoints(const Eigen::Matrix3Xd& points) {
  SWARMCAP_CHECK_MSG(points.allFinite(), "SetPoints: non-finite point");
  for (int v = 0; v < num_views(); ++v) {
    if (undistorted_[v].cols() != 0) undistorted_[v].resize(2, 0);
    BuildIndex(v);
  }
  BuildPairTable();
  point_grid_.Build(points, point_gate_m_);
  has_frame_ = true;
  has_points_ = true;
}

void FrameObservations::set_gate_px(double gate_px) {
  gate_px_ = gate_px > 0.0 && std::isfinite(gate_px) ? gate_px : 0.0;
  for (int v = 0; v < num_views(); ++v) BuildGatedLists(undistorted_[v], &index_[v]);
}

void FrameObservations::BuildIndex(int view) {
  ViewIndex* x = &index_[view];
  BuildPointGrid(undistorted_[view], x);
  BuildNearestLists(undistorted_[view], x);
  BuildGatedLists(undistorted_[view], x);
}

void FrameObservations::BuildPointGrid(const Eigen::Matrix2Xd& points, ViewIndex* x) const {
  CellLists& g = x->points;
  const int n = static_cast<int>(points.cols());
  g.index.resize(n);
  g.xy.resize(2 * static_cast<size_t>(n));
  if (n == 0) {
    g.cols = g.rows = 0;
    g.start.assign(1, 0);
    return;
  }
  const double min_u = points.row(0).minCoeff(), max_u = points.row(0).maxCoeff();
  const double min_v = points.row(1).minCoeff(), max_v = points.row(1).maxCoeff();
  double cell = grid_cell_px_;
  if (!(cell > 0.0)) {
    cell = std::max(kMinCellPx, std::sqrt(std::max(max_u - min_u, 1.0) * std::max(max_v - min_v, 1.0) / n));
  }
  SizeGrid(min_u, min_v, max_u, max_v, cell, &g);
  const int cells = g.cols * g.rows;
  g.start.assign(cells + 1, 0);
  std::vector<int>& cell_of = x->scratch;
  cell_of.resize(n);
  for (int k = 0; k < n; ++k) {
    const int cx = ClampCell((points(0, k) - g.origin_u) * g.inv_cell, g.cols);
    const int cy = ClampCell((points(1, k) - g.origin_v) * g.inv_cell, g.rows);
    cell_of[k] = cy * g.cols + cx;
    ++g.start[cell_of[k] + 1];
  }
  for (int c = 0; c < cells; ++c) g.start[c + 1] += g.start[c];
  // Stable counting sort: start[c] is used as cell c's write cursor, which
  // leaves it at the end of cell c (the old start[c + 1]); shift back after.
  for (int k = 0; k < n; ++k) {
    const int pos = g.start[cell_of[k]]++;
    g.index[pos] = k;
    g.xy[2 * pos] = points(0, k);
    g.xy[2 * pos + 1] = points(1, k);
  }
  for (int c = cells; c > 0; --c) g.start[c] = g.start[c - 1];
  g.start[0] = 0;
}

void FrameObservations::BuildNearestLists(const Eigen::Matrix2Xd& points, ViewIndex* x) const {
  CellLists& g = x->nearest;
  const int n = static_cast<int>(points.cols());
  g.index.clear();
  g.xy.clear();
  if (n == 0 || !nearest_grid_) {
    g.cols = g.rows = 0;
    g.start.assign(1, 0);
    return;
  }
  // The detections' box grown by kNearestMarginCells cells: where a good
  // pose's projections fall. Queries outside it take the ring search.
  const double min_u = points.row(0).minCoeff(), max_u = points.row(0).maxCoeff();
  const double min_v = points.row(1).minCoeff(), max_v = points.row(1).maxCoeff();
  double cell = grid_cell_px_;
  if (!(cell > 0.0)) {
    cell = std::clamp(0.5 * std::sqrt(std::max(max_u - min_u, 1.0) * std::max(max_v - min_v, 1.0) / n),
                      kMinCellPx, kMaxNearestCellPx);
  }
  const double margin = kNearestMarginCells * cell;
  SizeGrid(min_u - margin, min_v - margin, max_u + margin, max_v + margin, cell, &g);
  const int cells = g.cols * g.rows;
  g.start.assign(cells + 1, 0);
  // Per cell (widened by kCellEps: a query binned there may lie that far
  // outside it): r2 = the smallest squared distance of any detection to
  // the cell's farthest point. Every point of the cell has a detection
  // within sqrt(r2), so its nearest detection is at most that far from the
  // cell: the candidates are the detections at most sqrt(r2) from it.
  // The v terms are shared by a row of cells; the loops vectorise.
  std::vector<double>& s = x->scratch_d;
  s.resize(4 * static_cast<size_t>(n));
  double* far_v2 = s.data();
  double* near_v2 = far_v2 + n;
  double* pu = near_v2 + n;
  double* pv = pu + n;
  for (int k = 0; k < n; ++k) {
    pu[k] = points(0, k);
    pv[k] = points(1, k);
  }
  for (int cy = 0; cy < g.rows; ++cy) {
    const double y0 = g.origin_v + cy * g.cell_px - kCellEps, y1 = g.origin_v + (cy + 1) * g.cell_px + kCellEps;
    for (int k = 0; k < n; ++k) {
      const double far = std::max(pv[k] - y0, y1 - pv[k]);
      const double near = std::max(std::max(y0 - pv[k], pv[k] - y1), 0.0);
      far_v2[k] = far * far;
      near_v2[k] = near * near;
    }
    for (int cx = 0; cx < g.cols; ++cx) {
      const double x0 = g.origin_u + cx * g.cell_px - kCellEps, x1 = g.origin_u + (cx + 1) * g.cell_px + kCellEps;
      double r2 = kInf;
      for (int k = 0; k < n; ++k) {
        const double far = std::max(pu[k] - x0, x1 - pu[k]);
        r2 = std::min(r2, far * far + far_v2[k]);
      }
      r2 = r2 * (1.0 + 1e-12) + 1e-12;  // rounding slack
      for (int k = 0; k < n; ++k) {
        const double near = std::max(std::max(x0 - pu[k], pu[k] - x1), 0.0);
        if (near * near + near_v2[k] <= r2) {
          g.index.push_back(k);
          g.xy.push_back(pu[k]);
          g.xy.push_back(pv[k]);
        }
      }
      g.start[cy * g.cols + cx + 1] = static_cast<int>(g.index.size());
    }
  }
}

void FrameObservations::BuildGatedLists(const Eigen::Matrix2Xd& points, ViewIndex* x) const {
  CellLists& g = x->gated;
  const int n = static_cast<int>(points.cols());
  g.index.clear();
  g.xy.clear();
  if (n == 0 || !(gate_px_ > 0.0)) {
    g.cols = g.rows = 0;
    g.start.assign(1, 0);
    return;
  }
  // The detections' box grown by the gate and a pixel: a query outside it
  // has nothing within the gate.
  const double reach = gate_px_ + 1.0;
  const double u0 = points.row(0).minCoeff() - reach, u1 = points.row(0).maxCoeff() + reach;
  const double v0 = points.row(1).minCoeff() - reach, v1 = points.row(1).maxCoeff() + reach;
  double cell = grid_cell_px_;
  if (!(cell > 0.0)) cell = std::max(kMinGatedCellPx, kGatedCellsPerGate * gate_px_);
  SizeGrid(u0, v0, u1, v1, cell, &g);
  const int cells = g.cols * g.rows;
  const double r2 = gate_px_ * gate_px_ * (1.0 + 1e-12) + 1e-12;  // rounding slack
  // Two passes over (detection, cells under its disc): count, then fill in
  // detection order.
  g.start.assign(cells + 1, 0);
  std::vector<int>& cursor = x->scratch;
  for (int pass = 0; pass < 2; ++pass) {
    if (pass == 1) {
      for (int c = 0; c < cells; ++c) g.start[c + 1] += g.start[c];
      g.index.resize(g.start[cells]);
      g.xy.resize(2 * static_cast<size_t>(g.start[cells]));
      cursor.assign(g.start.begin(), g.start.end() - 1);
    }
    for (int k = 0; k < n; ++k) {
      const double pu = points(0, k), pv = points(1, k);
      const int c0 = ClampCell((pu - gate_px_ - g.origin_u) * g.inv_cell - 1.0, g.cols);
      const int c1 = ClampCell((pu + gate_px_ - g.origin_u) * g.inv_cell + 1.0, g.cols);
      const int r0 = ClampCell((pv - gate_px_ - g.origin_v) * g.inv_cell - 1.0, g.rows);
      const int r1 = ClampCell((pv + gate_px_ - g.origin_v) * g.inv_cell + 1.0, g.rows);
      for (int cy = r0; cy <= r1; ++cy) {
        const double y0 = g.origin_v + cy * g.cell_px - kCellEps, y1 = g.origin_v + (cy + 1) * g.cell_px + kCellEps;
        for (int cx = c0; cx <= c1; ++cx) {
          const double x0 = g.origin_u + cx * g.cell_px - kCellEps, x1 = g.origin_u + (cx + 1) * g.cell_px + kCellEps;
          if (MinDist2(pu, pv, x0, y0, x1, y1) > r2) continue;
          const int c = cy * g.cols + cx;
          if (pass == 0) {
            ++g.start[c + 1];
          } else {
            const int pos = cursor[c]++;
            g.index[pos] = k;
            g.xy[2 * pos] = pu;
            g.xy[2 * pos + 1] = pv;
          }
        }
      }
    }
  }
  // Then each cell keeps only the detections that can be the nearest one
  // to some point of the cell (as the nearest grid's lists, over the
  // cell's own gated list: every point of the cell has one of them within
  // sqrt(r2), so its nearest detection, when within the gate, is on the
  // list and no farther than that from the cell). A NearestWithin(radius
  // <= gate) is the nearest detection when that is within the radius, so
  // the answers stay the same (ties too: every tied detection passes) and
  // a query scans ~1.3 candidates instead of ~2-5 (a 53-marker squat).
  // Compacted in place, in detection order.
  int write = 0;
  for (int c = 0; c < cells; ++c) {
    const int begin = g.start[c], end = g.start[c + 1];
    g.start[c] = write;
    if (end - begin <= 1) {
      for (int k = begin; k < end; ++k, ++write) {
        g.index[write] = g.index[k];
        g.xy[2 * write] = g.xy[2 * k];
        g.xy[2 * write + 1] = g.xy[2 * k + 1];
      }
      continue;
    }
    const int cy = c / g.cols, cx = c - cy * g.cols;
    const double x0 = g.origin_u + cx * g.cell_px - kCellEps, x1 = g.origin_u + (cx + 1) * g.cell_px + kCellEps;
    const double y0 = g.origin_v + cy * g.cell_px - kCellEps, y1 = g.origin_v + (cy + 1) * g.cell_px + kCellEps;
    double far2 = kInf;
    for (int k = begin; k < end; ++k) {
      const double pu = g.xy[2 * k], pv = g.xy[2 * k + 1];
      const double fu = std::max(pu - x0, x1 - pu), fv = std::max(pv - y0, y1 - pv);
      far2 = std::min(far2, fu * fu + fv * fv);
    }
    far2 = far2 * (1.0 + 1e-12) + 1e-12;  // rounding slack
    for (int k = begin; k < end; ++k) {
      const double pu = g.xy[2 * k], pv = g.xy[2 * k + 1];
      if (MinDist2(pu, pv, x0, y0, x1, y1) > far2) continue;
      g.index[write] = g.index[k];
      g.xy[2 * write] = pu;
      g.xy[2 * write + 1] = pv;
      ++write;
    }
  }
  g.start[cells] = write;
  g.index.resize(write);
  g.xy.resize(2 * static_cast<size_t>(write));
}

void FrameObservations::BuildPairTable() {
  const int n = num_views();
  long total = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) total += static_cast<long>(num_detections(i)) * num_detections(j);
  }
  if (total > kMaxPairTableEntries) {
    pair_d2_.clear();
    return;
  }
  pair_d2_.resize(total);
  long offset = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      pair_offset_[i * n + j] = offset;
      const Eigen::Matrix3d& f = fundamental(i, j);
      for (int a = 0; a < num_detections(i); ++a) {
        const double* pa = undistorted_[i].col(a).data();
        for (int b = 0; b < num_detections(j); ++b) {
          pair_d2_[offset++] = SymmetricEpipolarDistance2(f, pa, undistorted_[j].col(b).data());
        }
      }
    }
  }
  // (An empty table, e.g. a view without detections, reads as "not
  // tabulated": PairDistance2 then computes on the fly, the same way.)
}

int FrameObservations::NearestRing(int view, const Eigen::Vector2d& px, double* dist2) const {
  const CellLists& g = index_[view].points;
  double best_d2 = kInf;
  int best_id = -1;
  if (g.index.empty()) {
    *dist2 = kInf;
    return -1;
  }
  const double u = px.x(), v = px.y();
  const int cols = g.cols, rows = g.rows;
  const int cx = ClampCell((u - g.origin_u) * g.inv_cell, cols);
  const int cy = ClampCell((v - g.origin_v) * g.inv_cell, rows);
  const int* start = g.start.data();
  const int* ids = g.index.data();
  const double* xy = g.xy.data();
  // Scans the cells c0..c1 (inclusive, inside the grid) of a row.
  auto scan = [&](int row, int c0, int c1) {
    const int end = start[row * cols + c1 + 1];
    for (int k = start[row * cols + c0]; k < end; ++k) {
      const double du = xy[2 * k] - u;
      const double dv = xy[2 * k + 1] - v;
      const double d2 = du * du + dv * dv;
      if (Better(d2, ids[k], best_d2, best_id)) {
        best_d2 = d2;
        best_id = ids[k];
      }
    }
  };
  for (int r = 0;; ++r) {
    const int x0 = cx - r, x1 = cx + r, y0 = cy - r, y1 = cy + r;
    const int c0 = std::max(x0, 0), c1 = std::min(x1, cols - 1);
    if (y0 >= 0) scan(y0, c0, c1);
    if (r > 0) {
      if (y1 < rows) scan(y1, c0, c1);
      const int r0 = std::max(y0 + 1, 0), r1 = std::min(y1 - 1, rows - 1);
      for (int row = r0; row <= r1; ++row) {
        if (x0 >= 0) scan(row, x0, x0);
        if (x1 < cols) scan(row, x1, x1);
      }
    }
    // Every point not visited yet lies beyond one of the square's sides
    // that has cells behind it: a lower bound on its distance.
    double bound = kInf;
    if (x0 > 0) bound = std::min(bound, u - (g.origin_u + x0 * g.cell_px));
    if (x1 < cols - 1) bound = std::min(bound, g.origin_u + (x1 + 1) * g.cell_px - u);
    if (y0 > 0) bound = std::min(bound, v - (g.origin_v + y0 * g.cell_px));
    if (y1 < rows - 1) bound = std::min(bound, g.origin_v + (y1 + 1) * g.cell_px - v);
    if (bound == kInf) break;  // the whole grid has been visited
    bound -= kCellEps;
    if (bound > 0.0 && best_d2 < bound * bound) break;
  }
  *dist2 = best_d2;
  return best_id;
}

int FrameObservations::NearestWithinScan(int view, const Eigen::Vector2d& px, double radius_px,
                                         double* dist2) const {
  const CellLists& g = index_[view].points;
  *dist2 = kInf;
  if (g.index.empty()) return -1;
  const double u = px.x(), v = px.y();
  const double reach = radius_px + kCellEps;
  // The disc's bounding box in cell coordinates; nothing when it misses the grid.
  const double fu0 = (u - reach - g.origin_u) * g.inv_cell;
  const double fu1 = (u + reach - g.origin_u) * g.inv_cell;
  const double fv0 = (v - reach - g.origin_v) * g.inv_cell;
  const double fv1 = (v + reach - g.origin_v) * g.inv_cell;
  if (!(fu1 >= 0.0 && fv1 >= 0.0 && fu0 < g.cols && fv0 < g.rows)) return -1;
  const int cols = g.cols;
  const int c0 = ClampCell(fu0, cols), c1 = ClampCell(fu1, cols);
  const int r0 = ClampCell(fv0, g.rows), r1 = ClampCell(fv1, g.rows);
  double best_d2 = radius_px * radius_px;
  int best_id = -1;
  for (int row = r0; row <= r1; ++row) {
    const int end = g.start[row * cols + c1 + 1];
    for (int k = g.start[row * cols + c0]; k < end; ++k) {
      const double du = g.xy[2 * k] - u;
      const double dv = g.xy[2 * k + 1] - v;
      const double d2 = du * du + dv * dv;
      if (d2 < best_d2 || (d2 == best_d2 && (best_id < 0 || g.index[k] < best_id))) {
        best_d2 = d2;
        best_id = g.index[k];
      }
    }
  }
  if (best_id >= 0) *dist2 = best_d2;
  return best_id;
}

// ---- Likelihood ----

double Likelihood::Cost(const FrameObservations& obs, const BodyData& data) const {
  static constexpr std::array<int, kMaxMarkers> kAll = [] {
    std::array<int, kMaxMarkers> a{};
    for (int m = 0; m < kMaxMarkers; ++m) a[m] = m;
    return a;
  }();
  const int num_markers = static_cast<int>(data.markers.cols());
  SWARMCAP_CHECK(num_markers <= kMaxMarkers);
  double scores[kMaxMarkers];
  MarkerScores(obs, data, std::span<const int>(kAll.data(), num_markers), scores);
  double sum = 0.0;
  for (int m = 0; m < num_markers; ++m) sum += scores[m];
  return sum / num_markers;
}

bool LikelihoodOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& message) {
    if (error) *error = message;
    return false;
  };
  if (type != "epipolar" && type != "robust" && type != "points") {
    return fail("likelihood type must be epipolar, robust or points, got '" + type + "'");
  }
  if (!(point_gate_m > 0.0) || !std::isfinite(point_gate_m)) return fail("point_gate_m must be a finite number > 0");
  if (!(point_kernel_scale_m > 0.0) || !std::isfinite(point_kernel_scale_m)) {
    return fail("point_kernel_scale_m must be a finite number > 0");
  }
  if (!(epipolar_scale > 0.0) || !std::isfinite(epipolar_scale)) {
    return fail("epipolar_scale must be a finite number > 0");
  }
  if (!(gate_px > 0.0) || !std::isfinite(gate_px)) return fail("gate_px must be a finite number > 0");
  if (!(kernel_scale_px > 0.0) || !std::isfinite(kernel_scale_px)) {
    return fail("kernel_scale_px must be a finite number > 0");
  }
  if (!std::isfinite(miss_penalty_px2)) {
    return fail("miss_penalty_px2 must be finite (< 0 for the default rho(gate_px))");
  }
  if (!(epipolar_weight >= 0.0) || !std::isfinite(epipolar_weight)) {
    return fail("epipolar_weight must be a finite number >= 0");
  }
  return true;
}

std::unique_ptr<Likelihood> MakeLikelihood(const LikelihoodOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw UsageError("likelihood: " + error);
  if (options.type == "epipolar") return std::make_unique<EpipolarLikelihood>(options);
  if (options.type == "points") return std::make_unique<PointLikelihood>(options);
  return std::make_unique<RobustLikelihood>(options);
}

}  // namespace swarmcap
