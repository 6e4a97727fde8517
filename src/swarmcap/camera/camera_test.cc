#include "swarmcap/camera/camera.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace swarmcap {
namespace {

Camera TestCamera() {
  Camera c;
  c.name = "test";
  c.width = 704;
  c.height = 576;
  c.K << 800, 0, 350, 0, 810, 290, 0, 0, 1;
  c.dist << 0.1, 0.01, 0.001, -0.002, 0.001;
  return c;
}

TEST(Camera, ProjectMatchesHandComputation) {
  // Camera at the origin: x_cam = (0.2, -0.1, 2) -> (x, y) = (0.1, -0.05),
  // r2 = 0.0125, radial = 1 + 0.1 r2 + 0.01 r2^2 + 0.001 r2^3
  //                     = 1.001251564453125
  // x' = 0.1 radial + 0.001 (2 x y) - 0.002 (r2 + 2 x^2) = 0.1000501564453125
  // y' = -0.05 radial + 0.001 (r2 + 2 y^2) - 0.002 (2 x y) = -0.05002507822265625
  const Camera c = TestCamera();
  Eigen::Vector2d px;
  ASSERT_TRUE(c.Project({0.2, -0.1, 2.0}, &px));
  EXPECT_NEAR(px.x(), 800 * 0.1000501564453125 + 350, 1e-10);
  EXPECT_NEAR(px.y(), 810 * -0.05002507822265625 + 290, 1e-10);

  // The same point seen by a moved and rotated camera.
  Camera moved = c;
  const Eigen::Matrix3d world_from_cam =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.3, -1, 0.2).normalized()).toRotationMatrix();
  const Eigen::Vector3d centre(1.0, 2.0, -3.0);
  moved.R = world_from_cam.transpose();
  moved.t = -moved.R * centre;
  EXPECT_TRUE(moved.Center().isApprox(centre, 1e-12));
  const Eigen::Vector3d x_world = world_from_cam * Eigen::Vector3d(0.2, -0.1, 2.0) + centre;
  Eigen::Vector2d px2;
  ASSERT_TRUE(moved.Project(x_world, &px2));
  EXPECT_NEAR((px2 - px).norm(), 0.0, 1e-9);
  EXPECT_TRUE((moved.CamFromWorld() * x_world).isApprox(Eigen::Vector3d(0.2, -0.1, 2.0), 1e-12));

  // The projection matrix gives the undistorted pixel.
  Eigen::Vector2d ideal;
  ASSERT_TRUE(moved.ProjectUndistorted(x_world, &ideal));
  EXPECT_NEAR(ideal.x(), 800 * 0.1 + 350, 1e-9);
  EXPECT_NEAR(ideal.y(), 810 * -0.05 + 290, 1e-9);
  EXPECT_TRUE((moved.ProjectionMatrix() * x_world.homogeneous()).hnormalized().isApprox(ideal, 1e-12));
}

TEST(Camera, BehindTheCameraDoesNotProject) {
  const Camera c = TestCamera();
  Eigen::Vector2d px(-7, -7);
  EXPECT_FALSE(c.Project({0.1, 0.1, -1.0}, &px));
  EXPECT_FALSE(c.Project({0.1, 0.1, 0.0}, &px));
  EXPECT_FALSE(c.ProjectUndistorted({0.1, 0.1, -1.0}, &px));
  EXPECT_EQ(px, Eigen::Vector2d(-7, -7));
  const CameraProjector fast(c);
  EXPECT_FALSE(fast.Project({0.1, 0.1, -1.0}, &px));
}

TEST(Camera, FastProjectorAgreesWithProject) {
  Camera c = TestCamera();
  c.K(0, 1) = 0.5;  // skew, to cover that term too
  c.R = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  c.t << 0.1, -0.2, 4.0;
  const CameraProjector fast(c);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d x(std::sin(i * 1.3), std::cos(i * 0.7), 0.5 * std::sin(i * 2.1));
    Eigen::Vector2d a, b;
    const bool ok_a = c.Project(x, &a);
    const bool ok_b = fast.Project(x, &b);
    ASSERT_EQ(ok_a, ok_b);
    if (ok_a) {
      EXPECT_LT((a - b).norm(), 1e-10);
    }
  }
}

TEST(Camera, UndistortInvertsProject) {
  const Camera c = TestCamera();
  for (double x = -0.9; x <= 0.9; x += 0.15) {
    for (double y = -0.7; y <= 0.7; y += 0.14) {
      const Eigen::Vector3d p(x, y, 2.0);
      Eigen::Vector2d distorted, ideal;
      ASSERT_TRUE(c.Project(p, &distorted));
      ASSERT_TRUE(c.ProjectUndistorted(p, &ideal));
      const Eigen::Vector2d undistorted = c.Undistort(distorted);
      EXPECT_LT((undistorted - ideal).norm(), 1e-9) << x << " " << y;
      EXPECT_LT((c.Distort(ideal) - distorted).norm(), 1e-9);
    }
  }
  // Without distortion Undistort is the identity.
  Camera plain = c;
  plain.dist.setZero();
  EXPECT_EQ(plain.Undistort({12.5, 300.25}), Eigen::Vector2d(12.5, 300.25));
}

TEST(Camera, UndistortHandlesStrongBarrelDistortion) {
  Camera c = TestCamera();
  c.dist << -0.35, 0.12, 0.0005, -0.0003, -0.02;
  for (double x = -0.8; x <= 0.8; x += 0.2) {
    const Eigen::Vector3d p(x, 0.5 * x, 2.0);
    Eigen::Vector2d distorted, ideal;
    ASSERT_TRUE(c.Project(p, &distorted));
    ASSERT_TRUE(c.ProjectUndistorted(p, &ideal));
    EXPECT_LT((c.Undistort(distorted) - ideal).norm(), 1e-9) << x;
  }
}

TEST(Camera, InImage) {
  const Camera c = TestCamera();
  EXPECT_TRUE(c.InImage({0, 0}));
  EXPECT_TRUE(c.InImage({704, 576}));
  EXPECT_FALSE(c.InImage({-0.01, 10}));
  EXPECT_FALSE(c.InImage({10, 576.5}));
  EXPECT_TRUE(c.InImage({20, 20}, 20));
  EXPECT_FALSE(c.InImage({19, 300}, 20));
  EXPECT_FALSE(c.InImage({300, 557}, 20));
}

TEST(Camera, IsValidNamesTheField) {
  std::string error, field;
  EXPECT_TRUE(TestCamera().IsValid(&error, &field));
  auto expect_invalid = [&](Camera c, const std::string& want) {
    EXPECT_FALSE(c.IsValid(&error, &field));
    EXPECT_EQ(field, want) << error;
    EXPECT_NE(error.find(want), std::string::npos);
  };
  Camera c = TestCamera();
  c.width = 0;
  expect_invalid(c, "width");
  c = TestCamera();
  c.height = -3;
  expect_invalid(c, "height");
  c = TestCamera();
  c.K(0, 0) = -800;
  expect_invalid(c, "K");
  c = TestCamera();
  c.K(2, 2) = 2;
  expect_invalid(c, "K");
  c = TestCamera();
  c.K(1, 2) = NAN;
  expect_invalid(c, "K");
  c = TestCamera();
  c.dist[4] = INFINITY;
  expect_invalid(c, "dist");
  c = TestCamera();
  c.R(0, 1) = 0.01;
  expect_invalid(c, "R");
  c = TestCamera();
  c.R(2, 2) = -1;  // a reflection
  expect_invalid(c, "R");
  c = TestCamera();
  c.t.x() = NAN;
  expect_invalid(c, "t");
  EXPECT_TRUE(TestCamera().IsValid(nullptr));
}

TEST(Camera, LookAtRotation) {
  const Eigen::Vector3d centre(4, 2, 0), target(0, 1, 0);
  const Eigen::Matrix3d r = LookAtRotation(centre, target);
  EXPECT_TRUE((r * r.transpose()).isApprox(Eigen::Matrix3d::Identity(), 1e-12));
  EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
  EXPECT_TRUE(r.row(2).transpose().isApprox((target - centre).normalized(), 1e-12));
  EXPECT_LT(r(1, 1), 0.0);           // image down is world down
  EXPECT_NEAR(r(0, 1), 0.0, 1e-12);  // no roll: image x is horizontal
  Camera c = TestCamera();
  c.dist.setZero();
  c.R = r;
  c.t = -r * centre;
  Eigen::Vector2d px;
  ASSERT_TRUE(c.Project(target, &px));
  EXPECT_NEAR(px.x(), 350, 1e-9);
  EXPECT_NEAR(px.y(), 290, 1e-9);
  // A point above the target appears higher in the image (smaller v).
  ASSERT_TRUE(c.Project(target + Eigen::Vector3d(0, 0.5, 0), &px));
  EXPECT_LT(px.y(), 290);
}

TEST(Camera, FundamentalFromCameras) {
  Camera a = TestCamera(), b = TestCamera();
  a.R = LookAtRotation({4, 1.5, 0}, {0, 1, 0});
  a.t = -a.R * Eigen::Vector3d(4, 1.5, 0);
  b.R = LookAtRotation({0, 1.8, 4}, {0, 1, 0});
  b.t = -b.R * Eigen::Vector3d(0, 1.8, 4);
  const Eigen::Matrix3d F = FundamentalMatrix(a, b);
  for (const Eigen::Vector3d& x : {Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(0.3, 0.4, -0.2)}) {
    Eigen::Vector2d pa, pb;
    ASSERT_TRUE(a.Project(x, &pa));
    ASSERT_TRUE(b.Project(x, &pb));
    // Epipolar geometry holds for undistorted pixels.
    const Eigen::Vector2d ua = a.Undistort(pa), ub = b.Undistort(pb);
    EXPECT_NEAR(ub.homogeneous().dot(F * ua.homogeneous()), 0.0, 1e-12);
  }
}

}  // namespace
}  // namespace swarmcap
