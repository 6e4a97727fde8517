#include "swarmcap/likelihood/point_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace swarmcap {
namespace {

// At most this many cells (the grid grows its cells beyond the radius
// instead): a few frames' worth of clutter in a large box stays cheap.
constexpr long kMaxCells = 1L << 18;

bool Better(double d2, int id, double best_d2, int best_id) {
  return d2 < best_d2 || (d2 == best_d2 && id < best_id);
}

}  // namespace

void PointGrid::Build(const Eigen::Matrix3Xd& points, double radius_m) {
  points_ = points;
  radius_ = radius_m > 0.0 && std::isfinite(radius_m) ? radius_m : 0.0;
  const int n = static_cast<int>(points.cols());
  index_.resize(n);
  xyz_.resize(3 * static_cast<size_t>(n));
  cell_of_.resize(n);
  if (n == 0 || radius_ <= 0.0 || !points.allFinite()) {
    dims_[0] = dims_[1] = dims_[2] = 0;
    start_.assign(1, 0);
    return;
  }
  const Eigen::Vector3d lo = points.rowwise().minCoeff(), hi = points.rowwise().maxCoeff();
  // Cells a little larger than the radius: a point within the radius of a
  // query then differs from it by less than one cell on every axis, also
  // after the rounding of the binning, so it is in the 27 cells around.
  cell_ = radius_ * (1.0 + 1e-6) + 1e-9;
  for (;;) {
    long cells = 1;
    for (int a = 0; a < 3; ++a) {
      // One empty layer below and above (queries just outside still bin
      // next to the points).
      dims_[a] = static_cast<int>(std::floor((hi[a] - lo[a]) / cell_)) + 3;
      cells *= dims_[a];
    }
    if (cells <= kMaxCells) break;
    cell_ *= 1.5;
  }
  inv_cell_ = 1.0 / cell_;
  for (int a = 0; a < 3; ++a) origin_[a] = lo[a] - cell_;
  const size_t num_cells = static_cast<size_t>(dims_[0]) * dims_[1] * dims_[2];
  start_.assign(num_cells + 1, 0);
  for (int k = 0; k < n; ++k) {
    int c[3];
    for (int a = 0; a < 3; ++a) {
      c[a] = std::clamp(static_cast<int>((points(a, k) - origin_[a]) * inv_cell_), 0, dims_[a] - 1);
    }
    cell_of_[k] = (c[2] * dims_[1] + c[1]) * dims_[0] + c[0];
    ++start_[cell_of_[k] + 1];
  }
  for (size_t c = 0; c < num_cells; ++c) start_[c + 1] += start_[c];
  // Fill in point order (ids ascending within a cell).
  fill_.assign(start_.begin(), start_.end() - 1);  // each cell's next slot
  for (int k = 0; k < n; ++k) {
    const int slot = fill_[cell_of_[k]]++;
    index_[slot] = k;
    for (int a = 0; a < 3; ++a) xyz_[3 * static_cast<size_t>(slot) + a] = points(a, k);
  }
}

int PointGrid::Scan(const double* x, double radius2, double* dist2) const {
  double best_d2 = std::numeric_limits<double>::infinity();
  int best = -1;
  for (int k = 0; k < size(); ++k) {
    const double dx = points_(0, k) - x[0], dy = points_(1, k) - x[1], dz = points_(2, k) - x[2];
    const double d2 = dx * dx + dy * dy + dz * dz;
    if (d2 <= radius2 && Better(d2, k, best_d2, best)) {
      best_d2 = d2;
      best = k;
    }
  }
  *dist2 = best_d2;
  return best;
}

int PointGrid::NearestWithin(const double* x, double radius_m, double* dist2) const {
  *dist2 = std::numeric_limits<double>::infinity();
  if (!(radius_m >= 0.0) || size() == 0) return -1;
  const double radius2 = radius_m * radius_m;
  if (!(radius_m <= radius_) || dims_[0] == 0) return Scan(x, radius2, dist2);
  int c[3];
  for (int a = 0; a < 3; ++a) {
    const double f = (x[a] - origin_[a]) * inv_cell_;
    // Farther than a cell outside the grid (or NaN): nothing within the radius.
    if (!(f >= -1.0 && f < dims_[a] + 1.0)) return -1;
    c[a] = static_cast<int>(std::floor(f));
  }
  double best_d2 = std::numeric_limits<double>::infinity();
  int best = -1;
  const int z0 = std::max(c[2] - 1, 0), z1 = std::min(c[2] + 1, dims_[2] - 1);
  const int y0 = std::max(c[1] - 1, 0), y1 = std::min(c[1] + 1, dims_[1] - 1);
  const int x0 = std::max(c[0] - 1, 0), x1 = std::min(c[0] + 1, dims_[0] - 1);
  for (int z = z0; z <= z1; ++z) {
    for (int y = y0; y <= y1; ++y) {
      const int row = (z * dims_[1] + y) * dims_[0];
      const int end = start_[row + x1 + 1];
      for (int s = start_[row + x0]; s < end; ++s) {
        const double* p = &xyz_[3 * static_cast<size_t>(s)];
        const double dx = p[0] - x[0], dy = p[1] - x[1], dz = p[2] - x[2];
        const double d2 = dx * dx + dy * dy + dz * dz;
        if (d2 <= radius2 && Better(d2, index_[s], best_d2, best)) {
          best_d2 = d2;
          best = index_[s];
        }
      }
    }
  }
  *dist2 = best_d2;
  return best;
}

}  // namespace swarmcap
