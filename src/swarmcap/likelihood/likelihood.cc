#include "swarmcap/likelihood/likelihood.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

#include "swarmcap/geometry/epipolar.h"
#include "swarmcap/util/error.h"

namespace swarmcap {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Margin (px) on the grid's cell boundaries: a point is binned by
// floor((x - origin) / cell) in floating point, so a bound or a scan range
// is widened by this much to stay exact whatever the rounding.
constexpr double kCellEps = 1e-6;
// The grid has at most this many cells per side (a far-away detection
// grows the cells instead).
constexpr int kMaxGridSide = 256;

// The cell coordinate of f = (x - origin) * inv_cell, clamped to [0, n-1]
// (NaN goes to 0).
inline int ClampCell(double f, int n) {
  if (!(f > 0.0)) return 0;
  if (f >= n - 1) return n - 1;
  return static_cast<int>(f);
}

// Better (squared distance, index) pair: lexicographic, so that ties go to
// the lowest index whatever order the cells are visited in.
inline bool Better(double d2, int id, double best_d2, int best_id) {
  return d2 < best_d2 || (d2 == best_d2 && id < best_id);
}

// Squared symmetric epipolar distance d_se(a, b)^2 (eq. 5) between pixel a
// of view i and pixel b of view j: d(F_ij a, b)^2 + d(F_ji b, a)^2 with
// F_ji = F_ij^T. Both point-line distances share the numerator b~^T F a~.
// A degenerate line (l1 = l2 = 0) counts 0 if the point is on it, +inf
// otherwise, as PointLineDistance (geometry/epipolar.h).
inline double EpipolarDistance2(const Eigen::Matrix3d& f, const double* a, const double* b) {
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
  return kInf;
}

// The extended symmetric epipolar distance (eq. 4) of k points, one per
// view: sqrt of the sum of d_se^2 over ALL pairs a < b. (The printed limits
// of eq. 4, i <= k-2 and j <= k-1, would leave the last view out of every
// pair; we read them as all pairs, 6 for 4 views.)
inline double ExtendedEpipolarDistance(const FrameObservations& obs, int k, const int* views,
                                       const double (*pts)[2]) {
  double sum = 0.0;
  for (int a = 0; a + 1 < k; ++a) {
    for (int b = a + 1; b < k; ++b) {
      sum += EpipolarDistance2(obs.fundamental(views[a], views[b]), pts[a], pts[b]);
    }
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
    double pts[kMaxLikelihoodViews][2];
    for (const int m : markers) {
      const double* x = data.markers.col(m).data();
      int k = 0;
      for (int v = 0; v < num_views; ++v) {
        Eigen::Vector2d px;
        if (!obs.projector(v).Project(x[0], x[1], x[2], &px.x(), &px.y())) continue;
        double d2;
        const int id = obs.Nearest(v, px, &d2);
        if (id < 0) continue;
        const double* t = obs.undistorted(v).col(id).data();
        pts[k][0] = t[0];
        pts[k][1] = t[1];
        views[k] = v;
        ++k;
      }
      scores[m] = scale_ * ExtendedEpipolarDistance(obs, k, views, pts);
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
// the same number of terms), plus epipolar_weight * epipolar_scale *
// d_se of the gated detections (the views that found one).
class RobustLikelihood final : public Likelihood {
 public:
  explicit RobustLikelihood(const LikelihoodOptions& o)
      : gate_(o.gate_px),
        inv_c2_(1.0 / (o.kernel_scale_px * o.kernel_scale_px)),
        epipolar_factor_(o.epipolar_weight * o.epipolar_scale) {
    const double miss = o.miss_penalty_px2 < 0.0
                            ? o.kernel_scale_px * o.kernel_scale_px * std::log1p(o.gate_px * o.gate_px * inv_c2_)
                            : o.miss_penalty_px2;
    miss_ = miss * inv_c2_;
  }
  std::string name() const override { return "robust"; }

  void MarkerScores(const FrameObservations& obs, const BodyData& data,
                    std::span<const int> markers, double* scores) const override {
    const int num_views = obs.num_views();
    const double inv_views = 1.0 / num_views;
    int views[kMaxLikelihoodViews];
    double pts[kMaxLikelihoodViews][2];
    for (const int m : markers) {
      const double* x = data.markers.col(m).data();
      double sum = 0.0;
      int k = 0;
      for (int v = 0; v < num_views; ++v) {
        Eigen::Vector2d px;
        double d2;
        int id = -1;
        if (obs.projector(v).Project(x[0], x[1], x[2], &px.x(), &px.y())) {
          id = obs.NearestWithin(v, px, gate_, &d2);
        }
        if (id < 0) {
          sum += miss_;
          continue;
        }
        sum += std::log1p(d2 * inv_c2_);
        if (epipolar_factor_ > 0.0) {
          const double* t = obs.undistorted(v).col(id).data();
          pts[k][0] = t[0];
          pts[k][1] = t[1];
          views[k] = v;
          ++k;
        }
      }
      double s = sum * inv_views;
      if (epipolar_factor_ > 0.0) s += epipolar_factor_ * ExtendedEpipolarDistance(obs, k, views, pts);
      scores[m] = s;
    }
  }

 private:
  double gate_;
  double inv_c2_;
  double epipolar_factor_;
  double miss_;  // miss penalty / c^2
};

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
  for (const Camera& c : cameras_) {
    Camera ideal = c;
    ideal.dist.setZero();
    projectors_.emplace_back(ideal);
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
  grids_.assign(n, Grid{});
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
    BuildGrid(u, &grids_[v]);
  }
}

void FrameObservations::BuildGrid(const Eigen::Matrix2Xd& points, Grid* grid) const {
  Grid& g = *grid;
  const int n = static_cast<int>(points.cols());
  g.index.resize(n);
  g.xy.resize(2 * static_cast<size_t>(n));
  g.cell_of.resize(n);
  if (n == 0) {
    g.cols = g.rows = 0;
    g.start.assign(1, 0);
    return;
  }
  double min_u = kInf, min_v = kInf, max_u = -kInf, max_v = -kInf;
  for (int k = 0; k < n; ++k) {
    min_u = std::min(min_u, points(0, k));
    max_u = std::max(max_u, points(0, k));
    min_v = std::min(min_v, points(1, k));
    max_v = std::max(max_v, points(1, k));
  }
  const double w = max_u - min_u, h = max_v - min_v;
  double cell = grid_cell_px_;
  if (!(cell > 0.0)) {
    // About one detection per cell over the bounding box, at least 8 px.
    cell = std::max(8.0, std::sqrt(std::max(w, 1.0) * std::max(h, 1.0) / n));
  }
  cell = std::max(cell, std::max(w, h) / (kMaxGridSide - 1));
  g.cell_px = cell;
  g.inv_cell = 1.0 / cell;
  g.origin_u = min_u;
  g.origin_v = min_v;
  g.cols = std::min(kMaxGridSide, static_cast<int>(w * g.inv_cell) + 1);
  g.rows = std::min(kMaxGridSide, static_cast<int>(h * g.inv_cell) + 1);
  const int cells = g.cols * g.rows;
  g.start.assign(cells + 1, 0);
  for (int k = 0; k < n; ++k) {
    const int cx = ClampCell((points(0, k) - g.origin_u) * g.inv_cell, g.cols);
    const int cy = ClampCell((points(1, k) - g.origin_v) * g.inv_cell, g.rows);
    const int c = cy * g.cols + cx;
    g.cell_of[k] = c;
    ++g.start[c + 1];
  }
  for (int c = 0; c < cells; ++c) g.start[c + 1] += g.start[c];
  // Stable counting sort: start[c] is used as cell c's write cursor, which
  // leaves it at the end of cell c (the old start[c + 1]); shift back after.
  for (int k = 0; k < n; ++k) {
    const int pos = g.start[g.cell_of[k]]++;
    g.index[pos] = k;
    g.xy[2 * pos] = points(0, k);
    g.xy[2 * pos + 1] = points(1, k);
  }
  // start[c] now holds the old start[c + 1]: shift back.
  for (int c = cells; c > 0; --c) g.start[c] = g.start[c - 1];
  g.start[0] = 0;
}

int FrameObservations::Nearest(int view, const Eigen::Vector2d& px, double* dist2) const {
  const Grid& g = grids_[view];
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

int FrameObservations::NearestWithin(int view, const Eigen::Vector2d& px, double radius_px,
                                     double* dist2) const {
  const Grid& g = grids_[view];
  double best_d2 = kInf;
  int best_id = -1;
  *dist2 = kInf;
  if (g.index.empty()) return -1;
  const double u = px.x(), v = px.y();
  const double r2 = radius_px * radius_px;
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
  const int* start = g.start.data();
  const int* ids = g.index.data();
  const double* xy = g.xy.data();
  for (int row = r0; row <= r1; ++row) {
    const int end = start[row * cols + c1 + 1];
    for (int k = start[row * cols + c0]; k < end; ++k) {
      const double du = xy[2 * k] - u;
      const double dv = xy[2 * k + 1] - v;
      const double d2 = du * du + dv * dv;
      if (d2 <= r2 && Better(d2, ids[k], best_d2, best_id)) {
        best_d2 = d2;
        best_id = ids[k];
      }
    }
  }
  if (best_id >= 0) *dist2 = best_d2;
  return best_id;
}

// ---- Likelihood ----

double Likelihood::Cost(const FrameObservations& obs, const BodyData& data) const {
  static constexpr std::array<int, kNumMarkers> kAll = [] {
    std::array<int, kNumMarkers> a{};
    for (int m = 0; m < kNumMarkers; ++m) a[m] = m;
    return a;
  }();
  double scores[kNumMarkers];
  MarkerScores(obs, data, kAll, scores);
  double sum = 0.0;
  for (int m = 0; m < kNumMarkers; ++m) sum += scores[m];
  return sum / kNumMarkers;
}

bool LikelihoodOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& message) {
    if (error) *error = message;
    return false;
  };
  if (type != "epipolar" && type != "robust") {
    return fail("likelihood type must be epipolar or robust, got '" + type + "'");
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
  return std::make_unique<RobustLikelihood>(options);
}

}  // namespace swarmcap
