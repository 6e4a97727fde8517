#include "swarmcap/geometry/rigid.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

namespace swarmcap {
namespace {

TEST(RigidAlign, RecoversARotationAndTranslation) {
  const Eigen::Matrix3d r_true = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d t_true(0.3, -1.2, 2.0);
  Eigen::Matrix3Xd src(3, 5);
  src << 0, 1, 0, 0, 1, 0, 0, 1, 0, 1, 0, 0, 0, 1, 1;
  const Eigen::Matrix3Xd dst = (r_true * src).colwise() + t_true;
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
  RigidAlign(src, dst, &r, &t);
  EXPECT_LT((r - r_true).norm(), 1e-12);
  EXPECT_LT((t - t_true).norm(), 1e-12);
}

TEST(RigidAlign, NeverAReflection) {
  // A mirrored copy: the best proper rotation, determinant +1.
  Eigen::Matrix3Xd src(3, 4);
  src << 1, 0, 0, 1, 0, 1, 0, 1, 0, 0, 1, 1;
  Eigen::Matrix3Xd dst = src;
  dst.row(0) *= -1;
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
  RigidAlign(src, dst, &r, &t);
  EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
}

}  // namespace
}  // namespace swarmcap
