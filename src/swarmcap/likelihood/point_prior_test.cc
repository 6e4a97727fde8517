#include "swarmcap/likelihood/point_prior.h"

#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "swarmcap/util/random.h"

namespace swarmcap {
namespace {

// weight * sum_p log1p(min_m |p - m|^2 / s^2) / max(P, full), with libm.
double Reference(const Eigen::Matrix3Xd& points, const Eigen::Matrix3Xd& markers, double scale, double weight,
                 double full) {
  double sum = 0.0;
  for (Eigen::Index p = 0; p < points.cols(); ++p) {
    double best = std::numeric_limits<double>::infinity();
    for (Eigen::Index m = 0; m < markers.cols(); ++m) best = std::min(best, (points.col(p) - markers.col(m)).squaredNorm());
    sum += std::log1p(best / (scale * scale));
  }
  return weight * sum / std::max(static_cast<double>(points.cols()), full);
}

// A body-sized cloud of markers (metres, around (x0, 0, 1)) and points
// near some of them, some of them far off (ghosts).
struct Cloud {
  Eigen::Matrix3Xd markers, points;
};
Cloud MakeCloud(int num_markers, int num_points, uint64_t seed) {
  Rng rng(seed);
  Cloud c;
  c.markers.resize(3, num_markers);
  for (int m = 0; m < num_markers; ++m) {
    c.markers.col(m) = Eigen::Vector3d(2.0 + 0.2 * rng.Normal(), 0.2 * rng.Normal(), 1.0 + 0.4 * rng.Normal());
  }
  c.points.resize(3, num_points);
  for (int p = 0; p < num_points; ++p) {
    if (p % 7 == 6) {
      c.points.col(p) = Eigen::Vector3d(2.0 + rng.Normal(), rng.Normal(), 1.0 + rng.Normal());
    } else {
      c.points.col(p) = c.markers.col(p % num_markers) + 0.01 * Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal());
    }
  }
  return c;
}

TEST(PointPrior, CostIsTheMeanLogOfTheNearestMarkerDistance) {
  const Cloud c = MakeCloud(53, 70, 1);
  PointPrior prior;
  prior.Set(c.points, 0.02, 1.5, 10.0);
  EXPECT_TRUE(prior.active());
  EXPECT_NEAR(prior.Cost(c.markers), Reference(c.points, c.markers, 0.02, 1.5, 10.0), 1e-12);
  // Fewer points than full_points: each keeps 1/full of the weight.
  const Eigen::Matrix3Xd few = c.points.leftCols(4);
  prior.Set(few, 0.02, 1.0, 10.0);
  EXPECT_NEAR(prior.Cost(c.markers), Reference(few, c.markers, 0.02, 1.0, 10.0), 1e-12);
  // No point: off.
  prior.Set(Eigen::Matrix3Xd(3, 0), 0.02, 1.0, 10.0);
  EXPECT_FALSE(prior.active());
  EXPECT_EQ(prior.Cost(c.markers), 0.0);
}

// The stage's cost equals the full scan's bit for bit, for markers that
// move freely, rigidly (a little or a lot) or not at all, and for any free
// set.
TEST(PointPriorStage, EqualsTheFullScanExactly) {
  const Cloud c = MakeCloud(53, 61, 2);
  PointPrior prior;
  prior.Set(c.points, 0.02, 1.0, 10.0);
  Rng rng(3);
  const std::vector<std::vector<int>> free_sets = {{}, {3, 4, 5, 6, 7, 8, 9, 10}, {0, 52, 17}, [] {
                                                     std::vector<int> all;
                                                     for (int m = 0; m < 53; ++m) all.push_back(m);
                                                     return all;
                                                   }()};
  PointPriorStage stage;
  int compared = 0;
  for (const std::vector<int>& free : free_sets) {
    stage.SetBase(prior, c.markers, free);
    EXPECT_EQ(stage.Cost(prior, c.markers), prior.Cost(c.markers));  // at the base: delta = 0
    for (const double angle : {1e-4, 0.01, 0.1, 1.0}) {
      for (int trial = 0; trial < 20; ++trial) {
        // A rigid motion about the cloud's centre, then the free markers anywhere near.
        const Eigen::Vector3d axis = Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal()).normalized();
        const Eigen::Matrix3d r = Eigen::AngleAxisd(angle * rng.Normal(), axis).toRotationMatrix();
        const Eigen::Vector3d centre(2.0, 0.0, 1.0);
        const Eigen::Vector3d t = 0.5 * angle * Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal());
        Eigen::Matrix3Xd moved(3, c.markers.cols());
        for (Eigen::Index m = 0; m < c.markers.cols(); ++m) moved.col(m) = r * (c.markers.col(m) - centre) + centre + t;
        for (const int m : free) moved.col(m) += 0.3 * Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal());
        EXPECT_EQ(stage.Cost(prior, moved), prior.Cost(moved)) << "angle " << angle << " trial " << trial;
        ++compared;
      }
    }
    // Only free markers moved: the non-free ones are exactly at the base.
    Eigen::Matrix3Xd moved = c.markers;
    for (const int m : free) moved.col(m).x() += 0.05;
    EXPECT_EQ(stage.Cost(prior, moved), prior.Cost(moved));
    // A marker put exactly onto a point, and ties between markers.
    moved = c.markers;
    moved.col(20) = c.points.col(0);
    moved.col(21) = c.points.col(0);
    EXPECT_EQ(stage.Cost(prior, moved), prior.Cost(moved));
  }
  EXPECT_EQ(compared, 4 * 4 * 20);
}

TEST(PointPriorStage, NonFiniteMarkersGiveTheFullScansValue) {
  const Cloud c = MakeCloud(19, 25, 4);
  PointPrior prior;
  prior.Set(c.points, 0.02, 1.0, 10.0);
  PointPriorStage stage;
  stage.SetBase(prior, c.markers, std::vector<int>{1, 2});
  Eigen::Matrix3Xd bad = c.markers;
  bad(0, 7) = std::numeric_limits<double>::quiet_NaN();
  const double full = prior.Cost(bad);
  const double staged = stage.Cost(prior, bad);
  EXPECT_TRUE(full == staged || (std::isnan(full) && std::isnan(staged)));
  bad(0, 7) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(stage.Cost(prior, bad), prior.Cost(bad));
}

TEST(PointPriorStageDeathTest, APreparedStageIsRequired) {
  const Cloud c = MakeCloud(19, 25, 5);
  PointPrior prior;
  prior.Set(c.points, 0.02, 1.0, 10.0);
  PointPriorStage stage;
  EXPECT_DEATH(stage.Cost(prior, c.markers), "SetBase");
  stage.SetBase(prior, c.markers, std::vector<int>{});
  prior.Set(c.points, 0.03, 1.0, 10.0);  // a new prior: the stage is stale
  EXPECT_DEATH(stage.Cost(prior, c.markers), "SetBase");
}

}  // namespace
}  // namespace swarmcap
