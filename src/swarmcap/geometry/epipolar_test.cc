#include "swarmcap/geometry/epipolar.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

namespace swarmcap {
namespace {

struct TestCam {
  Eigen::Matrix3d K, R;
  Eigen::Vector3d t;
  Eigen::Vector2d Project(const Eigen::Vector3d& x) const {
    const Eigen::Vector3d p = K * (R * x + t);
    return p.hnormalized();
  }
};

// A camera at `centre` looking at `target`, Y up in the world.
TestCam LookAt(const Eigen::Vector3d& centre, const Eigen::Vector3d& target, double f,
               double cx, double cy) {
  const Eigen::Vector3d z = (target - centre).normalized();
  const Eigen::Vector3d x = Eigen::Vector3d(0, -1, 0).cross(z).normalized();
  const Eigen::Vector3d y = z.cross(x);
  TestCam c;
  c.R.row(0) = x;
  c.R.row(1) = y;
  c.R.row(2) = z;
  c.t = -c.R * centre;
  c.K << f, 0, cx, 0, f * 1.01, cy, 0, 0, 1;
  return c;
}

TEST(Epipolar, FundamentalAnnihilatesCorrespondences) {
  const TestCam a = LookAt({4, 1.5, 0}, {0, 1, 0}, 800, 352, 288);
  const TestCam b = LookAt({-1, 2.0, 3.5}, {0, 1, 0.2}, 650, 340, 290);
  const Eigen::Matrix3d F = FundamentalFromCameras(a.K, a.R, a.t, b.K, b.R, b.t);
  EXPECT_NEAR(F.norm(), 1.0, 1e-12);
  EXPECT_NEAR(F.determinant(), 0.0, 1e-12);
  const Eigen::Vector3d pts[] = {{0, 1, 0}, {0.3, 0.2, -0.4}, {-0.5, 1.8, 0.6}, {0.7, 0.9, 0.1}};
  for (const auto& x : pts) {
    const Eigen::Vector2d pa = a.Project(x), pb = b.Project(x);
    EXPECT_NEAR(pb.homogeneous().dot(F * pa.homogeneous()), 0.0, 1e-12);
    EXPECT_LT(SymmetricEpipolarDistance(F, pa, pb), 1e-9);
    EXPECT_LT(PointLineDistance(F * pa.homogeneous(), pb), 1e-9);
    // The reverse direction uses F^T.
    const Eigen::Matrix3d F_ba = FundamentalFromCameras(b.K, b.R, b.t, a.K, a.R, a.t);
    EXPECT_LT(SymmetricEpipolarDistance(F_ba, pb, pa), 1e-9);
    EXPECT_TRUE(F_ba.isApprox(F.transpose(), 1e-9) || F_ba.isApprox(-F.transpose(), 1e-9));
  }
}

TEST(Epipolar, DistanceGrowsWithDisplacement) {
  const TestCam a = LookAt({4, 1.5, 0}, {0, 1, 0}, 800, 352, 288);
  const TestCam b = LookAt({0, 1.6, 4}, {0, 1, 0}, 800, 352, 288);
  const Eigen::Matrix3d F = FundamentalFromCameras(a.K, a.R, a.t, b.K, b.R, b.t);
  const Eigen::Vector3d x(0.1, 1.1, -0.2);
  const Eigen::Vector2d pa = a.Project(x), pb = b.Project(x);
  // Move perpendicular to the epipolar line in b: the distance in b equals
  // the displacement, and d_se grows monotonically.
  const Eigen::Vector3d l = F * pa.homogeneous();
  const Eigen::Vector2d normal = l.head<2>().normalized();
  double previous = 0.0;
  for (double step : {0.5, 1.0, 2.0, 5.0, 20.0}) {
    const Eigen::Vector2d moved = pb + step * normal;
    EXPECT_NEAR(PointLineDistance(l, moved), step, 1e-9);
    const double d = SymmetricEpipolarDistance(F, pa, moved);
    EXPECT_GT(d, previous);
    EXPECT_GE(d, step - 1e-9);
    previous = d;
  }
  // Moving along the epipolar line keeps the distance to it at zero.
  const Eigen::Vector2d along(-normal.y(), normal.x());
  EXPECT_LT(PointLineDistance(l, pb + 30.0 * along), 1e-9);
}

TEST(Epipolar, PointLineDistanceByHand) {
  // Line x = 3: (1, 0, -3).
  EXPECT_DOUBLE_EQ(PointLineDistance({1, 0, -3}, {5, 7}), 2.0);
  // Scale invariant, and a 3-4-5 line.
  EXPECT_DOUBLE_EQ(PointLineDistance({-6, -8, 0}, {3, 4}), 5.0);
  EXPECT_EQ(PointLineDistance({0, 0, 0}, {1, 2}), 0.0);
  EXPECT_TRUE(std::isinf(PointLineDistance({0, 0, 1}, {1, 2})));
}

TEST(Epipolar, CoincidentCentresGiveZeroMatrix) {
  const TestCam a = LookAt({4, 1.5, 0}, {0, 1, 0}, 800, 352, 288);
  const TestCam b = LookAt({4, 1.5, 0}, {0, 2, 1}, 700, 352, 288);
  const Eigen::Matrix3d F = FundamentalFromCameras(a.K, a.R, a.t, b.K, b.R, b.t);
  EXPECT_LT(F.norm(), 1e-12);
}

}  // namespace
}  // namespace swarmcap
