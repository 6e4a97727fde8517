// A frame's 3-D points indexed for nearest-point queries within a radius
// (the 3-D likelihood's gate, the quality match, the labelling): a uniform
// grid of cells at least as large as the radius, so that every point
// within the radius of a query lies in the 3 x 3 x 3 cells around the
// query's cell. Exact: the same answer as a brute-force scan, ties to the
// lowest index (a test checks). Built once per frame; queries allocate
// nothing and are thread-safe (const).
#pragma once

#include <vector>

#include <Eigen/Core>

namespace swarmcap {

class PointGrid {
 public:
  // Indexes `points` (3 x P, metres) for queries of radius up to
  // `radius_m` (> 0; larger radii scan every point). Buffers are reused
  // between frames.
  void Build(const Eigen::Matrix3Xd& points, double radius_m);

  int size() const { return static_cast<int>(points_.cols()); }
  const Eigen::Matrix3Xd& points() const { return points_; }
  double radius_m() const { return radius_; }

  // The point nearest to x within radius_m (squared distance <= radius^2):
  // its index and squared distance (m^2); -1 and +inf when none.
  int NearestWithin(const double* x, double radius_m, double* dist2) const;
  int NearestWithin(const Eigen::Vector3d& x, double radius_m, double* dist2) const {
    return NearestWithin(x.data(), radius_m, dist2);
  }

 private:
  int Scan(const double* x, double radius2, double* dist2) const;

  Eigen::Matrix3Xd points_;
  double radius_ = 0.0;
  double cell_ = 1.0, inv_cell_ = 1.0;
  double origin_[3] = {0.0, 0.0, 0.0};
  int dims_[3] = {0, 0, 0};
  std::vector<int> start_;    // dims_[0] * dims_[1] * dims_[2] + 1 (cells x-fastest)
  std::vector<int> index_;    // point ids by cell
  std::vector<double> xyz_;   // their coordinates, interleaved
  std::vector<int> cell_of_;  // scratch: each point's cell
  std::vector<int> fill_;     // scratch: each cell's next slot
};

}  // namespace swarmcap
