// The point prior: a cost term asking every triangulated point of a frame
// to be explained by a model marker (Tracker::SetPointPrior, issue 11),
//   weight * sum_p log(1 + d_p^2 / scale^2) / max(P, full_points),
// d_p the distance of point p to its nearest model marker.
//
// Cost() compares every point with every marker: P x M distances, which is
// what made it the quadratic part of an evaluation (53 markers, ~53 points:
// 2,809 distances, 30 % of a 53-marker frame). PointPriorStage gives the
// same value bit for bit with far fewer: the optimizer's evaluations of one
// stage move a few markers freely (the stage's chain) and the others only
// rigidly with the root, a little (the root refinement) or not at all. At
// the stage's base pose it sorts, per point, the other markers by their
// distance; per evaluation it scans the free markers in full, bounds the
// displacement delta of every other marker from its base position, and
// scans each point's sorted list only while base distance - delta can still
// beat the best distance found (the triangle inequality; a margin far above
// rounding keeps the minimum exactly the full scan's). The minimum of the
// same computed squared distances is the same number whatever order they
// are visited in, and the points' logs are summed in point order: the cost
// is Cost()'s exactly, for any markers (a test checks), only faster when
// the non-free markers stay near their base positions.
#pragma once

#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace swarmcap {

class PointPrior {
 public:
  // points: 3 x P (world, metres); scale_m > 0; weight >= 0 (0, or no
  // point: off); full_points >= 1 (a mean over at least this many points).
  void Set(const Eigen::Matrix3Xd& points, double scale_m, double weight, double full_points);
  bool active() const { return weight_ > 0.0; }
  int num_points() const { return static_cast<int>(points_.cols()); }
  const Eigen::Matrix3Xd& points() const { return points_; }
  // The term for markers (3 x M, world) by the full scan. No allocation.
  double Cost(const Eigen::Matrix3Xd& markers) const;
  // Incremented by every Set (PointPriorStage checks it is current).
  uint64_t version() const { return version_; }

 private:
  friend class PointPriorStage;
  // The term from each point's squared distance to its nearest marker.
  double Sum(const double* best_d2) const;

  Eigen::Matrix3Xd points_;
  std::vector<double> soa_;  // points_ by axis (x of every point, then y, then z)
  double inv_scale2_ = 0.0;
  double weight_ = 0.0;
  double full_points_ = 1.0;
  uint64_t version_ = 0;
};

// One thread's workspace for the evaluations of one stage (see above).
class PointPriorStage {
 public:
  // base_markers: 3 x M, the stage's base pose; free_markers: the markers
  // the stage moves freely (the others are expected to stay near their base
  // positions: only then does Cost save work). Allocates only when a
  // larger frame or model than before is seen.
  void SetBase(const PointPrior& prior, const Eigen::Matrix3Xd& base_markers, std::span<const int> free_markers);
  // PointPrior::Cost(markers), bit for bit. markers: 3 x M like the base's.
  // No allocation.
  double Cost(const PointPrior& prior, const Eigen::Matrix3Xd& markers);

 private:
  uint64_t version_ = 0;
  bool ready_ = false;
  int num_markers_ = 0;
  int num_points_ = 0;
  std::vector<int> free_;        // free markers
  std::vector<int> rest_;        // the others
  std::vector<double> rest_base_;  // their base positions, 3 per marker
  // Per point p: rest_ sorted by base distance: order_[p * R + k] (an index
  // into rest_) and that distance dist_[p * R + k] (m).
  std::vector<int> order_;
  std::vector<double> dist_;
  std::vector<double> rest_best_;  // per point: min squared base distance over rest_ (+inf: none)
  std::vector<double> best_;       // per point scratch
  std::vector<std::pair<double, int>> sort_scratch_;
  std::vector<char> is_free_;
  double slack_m_ = 0.0;  // margin of the bound (m), far above rounding
};

}  // namespace swarmcap
