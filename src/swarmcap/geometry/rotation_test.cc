#include "swarmcap/geometry/rotation.h"

#include <gtest/gtest.h>

namespace swarmcap {
namespace {

TEST(Rotation, EulerRoundTripsForAllOrders) {
  const int orders[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  const double angles[3] = {0.3, -0.7, 1.2};
  for (const auto& order : orders) {
    Eigen::Matrix3d r = EulerToMatrix(order, angles);
    double back[3];
    MatrixToEuler(r, order, back);
    EXPECT_TRUE(EulerToMatrix(order, back).isApprox(r, 1e-12));
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(back[k], angles[k], 1e-12);
  }
}

}  // namespace
}  // namespace swarmcap
