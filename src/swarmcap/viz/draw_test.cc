#include "swarmcap/viz/draw.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "swarmcap/body/markers.h"
#include "swarmcap/camera/rig.h"

namespace swarmcap::viz {
namespace {

// A standing stick figure: markers spread over a 1.7 m tall, 0.5 m wide
// body around x = 0.6 (off the optical axis, where distortion is large).
Eigen::Matrix3Xd Figure() {
  Eigen::Matrix3Xd x(3, kNumMarkers);
  for (int m = 0; m < kNumMarkers; ++m) {
    const double side = (m % 2 == 0) ? -1.0 : 1.0;
    x.col(m) = Eigen::Vector3d(0.6 + side * 0.02 * m, 0.1 + 1.6 * m / (kNumMarkers - 1.0), 0.05 * side);
  }
  return x;
}

Camera TestCamera(double k1) {
  Camera c;
  c.name = "test";
  c.width = 704;
  c.height = 576;
  c.K << 610, 0, 351.5, 0, 610, 287.5, 0, 0, 1;
  const Eigen::Vector3d centre(0.0, 1.0, 2.5);
  c.R = LookAtRotation(centre, Eigen::Vector3d(0.0, 0.9, 0.0));
  c.t = -c.R * centre;
  c.dist << k1, 0, 0, 0, 0;
  return c;
}

cv::Vec3b Bgr(const cv::Scalar& s) {
  return {static_cast<uchar>(s[0]), static_cast<uchar>(s[1]), static_cast<uchar>(s[2])};
}

cv::Vec3b At(const cv::Mat& image, const Eigen::Vector2d& px) {
  return image.at<cv::Vec3b>(static_cast<int>(std::lround(px.y())), static_cast<int>(std::lround(px.x())));
}

TEST(DrawCameraView, ProjectsTheSkeletonWithTheLensDistortion) {
  const Camera camera = TestCamera(-0.35);
  const Eigen::Matrix3Xd truth = Figure();
  const DrawStyle style;
  const cv::Mat image = DrawCameraView(camera, Eigen::Matrix2Xd(2, 0), &truth, nullptr, Caption{});
  ASSERT_EQ(image.cols, 704);
  ASSERT_EQ(image.rows, 576);
  int far_apart = 0;
  for (int m = 0; m < kNumMarkers; ++m) {
    Eigen::Vector2d distorted, ideal;
    ASSERT_TRUE(camera.Project(truth.col(m), &distorted));
    ASSERT_TRUE(camera.ProjectUndistorted(truth.col(m), &ideal));
    ASSERT_TRUE(camera.InImage(distorted, 4.0));
    EXPECT_EQ(At(image, distorted), Bgr(style.view_truth)) << MarkerName(m);
    if ((distorted - ideal).norm() > 6.0) {
      ++far_apart;
      EXPECT_NE(At(image, ideal), Bgr(style.view_truth)) << MarkerName(m);
    }
  }
  EXPECT_GE(far_apart, 5);  // the distortion is strong enough to tell
}

TEST(DrawCameraView, SkipsAbsentMarkersAndMarkersBehindTheCamera) {
  const Camera camera = TestCamera(0.0);
  Eigen::Matrix3Xd estimate = Figure();
  estimate.col(kLHand).setConstant(std::numeric_limits<double>::quiet_NaN());
  estimate.col(kRHand) = camera.Center() + 0.5 * (camera.Center() - Eigen::Vector3d(0, 0.9, 0));  // behind
  const Eigen::Matrix2Xd px = ProjectSkeleton(camera, estimate);
  EXPECT_TRUE(std::isnan(px(0, kLHand)));
  EXPECT_TRUE(std::isnan(px(0, kRHand)));
  EXPECT_TRUE(px.col(kPelvis).allFinite());
  const DrawStyle style;
  const cv::Mat image = DrawCameraView(camera, Eigen::Matrix2Xd(2, 0), nullptr, &estimate, Caption{});
  EXPECT_EQ(At(image, px.col(kPelvis)), Bgr(style.view_estimate));
  EXPECT_EQ(At(image, px.col(kHeadTop)), Bgr(style.view_estimate));
}

TEST(DrawScene, LooksAtBothSkeletonsWithTruthOnTop) {
  const Eigen::Matrix3Xd truth = Figure();
  Eigen::Matrix3Xd estimate = truth;
  estimate.row(2).array() += 0.4;
  const SceneCamera scene;
  const Eigen::Vector3d target = SceneTarget(&truth, &estimate);
  EXPECT_NEAR(target.z(), truth.row(2).mean() + 0.2, 1e-12);
  const Camera camera = scene.MakeCamera(target);
  EXPECT_NEAR((camera.Center() - target).norm(), scene.distance_m, 1e-9);
  EXPECT_GT(camera.Center().y(), target.y());  // from above
  const DrawStyle style;
  const cv::Mat image = DrawScene(&truth, &estimate, Caption{}, scene);
  EXPECT_EQ(image.cols, scene.width);
  EXPECT_EQ(image.rows, scene.height);
  const Eigen::Matrix2Xd t = ProjectSkeleton(camera, truth), e = ProjectSkeleton(camera, estimate);
  int estimate_visible = 0;
  for (int m = 0; m < kNumMarkers; ++m) {
    ASSERT_TRUE(camera.InImage(t.col(m)) && camera.InImage(e.col(m)));
    EXPECT_EQ(At(image, t.col(m)), Bgr(style.scene_truth)) << MarkerName(m);
    estimate_visible += At(image, e.col(m)) == Bgr(style.scene_estimate) ? 1 : 0;
  }
  EXPECT_GE(estimate_visible, kNumMarkers / 2);
  EXPECT_EQ(SceneTarget(nullptr, nullptr), Eigen::Vector3d(0, 1, 0));
}

TEST(DrawStyle, RejectsNonPositiveSizes) {
  DrawStyle s;
  std::string error;
  EXPECT_TRUE(s.IsValid(&error)) << error;
  s.truth_thickness_px = 0;
  EXPECT_FALSE(s.IsValid(&error));
  SceneCamera c;
  EXPECT_TRUE(c.IsValid(&error)) << error;
  c.elevation_deg = 90;
  EXPECT_FALSE(c.IsValid(&error));
}

}  // namespace
}  // namespace swarmcap::viz
