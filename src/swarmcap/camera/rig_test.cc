#include "swarmcap/camera/rig.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "swarmcap/geometry/rotation.h"
#include "swarmcap/util/error.h"

namespace swarmcap {
namespace {

TEST(Rig, Pear16RigGeometry) {
  const RigPreset preset;
  const Rig rig = Pear16Rig(preset);
  ASSERT_EQ(rig.num_cameras(), 16);
  std::string error;
  EXPECT_TRUE(rig.IsValid(&error)) << error;
  const double f = 352.0 / std::tan(DegToRad(30.0));
  for (int k = 0; k < 16; ++k) {
    const Camera& c = rig.cameras[k];
    EXPECT_EQ(c.name, k < 10 ? "cam0" + std::to_string(k) : "cam" + std::to_string(k));
    EXPECT_EQ(c.width, 704);
    EXPECT_EQ(c.height, 576);
    EXPECT_NEAR(c.K(0, 0), f, 1e-9);
    EXPECT_NEAR(c.K(1, 1), f, 1e-9);
    EXPECT_EQ(c.K(0, 2), 352.0);
    EXPECT_EQ(c.K(1, 2), 288.0);
    const Eigen::Vector3d centre = c.Center();
    const double theta = DegToRad(22.5 * k);
    EXPECT_NEAR(centre.x(), 4.5 * std::cos(theta), 1e-12);
    EXPECT_NEAR(centre.z(), 4.5 * std::sin(theta), 1e-12);
    EXPECT_NEAR(centre.y(), 2.0, 1e-12);
    // Looks at the volume centre, tilted down by atan(1 / 4.5).
    Eigen::Vector2d px;
    ASSERT_TRUE(c.Project(preset.volume_center, &px));
    EXPECT_NEAR(px.x(), 352.0, 1e-9);
    EXPECT_NEAR(px.y(), 288.0, 1e-9);
    EXPECT_NEAR(std::asin(-c.ViewDirection().y()), std::atan(1.0 / 4.5), 1e-12);
    // No roll: the image x axis is horizontal, image down is world down.
    EXPECT_NEAR(c.R(0, 1), 0.0, 1e-12);
    EXPECT_LT(c.R(1, 1), 0.0);
    // A standing person (feet at 0, head at 1.8 m) at the centre is in view.
    for (double y : {0.0, 1.8}) {
      ASSERT_TRUE(c.Project({0.0, y, 0.0}, &px));
      EXPECT_TRUE(c.InImage(px, 20)) << k << " " << y;
    }
  }
}

TEST(Rig, PresetValidation) {
  RigPreset p;
  p.num_cameras = 0;
  EXPECT_THROW(Pear16Rig(p), UsageError);
  p = RigPreset();
  p.horizontal_fov_deg = 180;
  EXPECT_THROW(Pear16Rig(p), UsageError);
  p = RigPreset();
  p.radius_m = 0;
  EXPECT_THROW(Pear16Rig(p), UsageError);
  p = RigPreset();
  p.num_cameras = 5;
  p.first_angle_deg = 10;
  const Rig rig = Pear16Rig(p);
  ASSERT_EQ(rig.num_cameras(), 5);
  const Eigen::Vector3d c1 = rig.cameras[1].Center();
  EXPECT_NEAR(std::atan2(c1.z(), c1.x()), DegToRad(10 + 72), 1e-12);
}

TEST(Rig, SelectViews) {
  const Rig rig = Pear16Rig();
  const Rig four = SelectViews(rig, {0, 4, 8, 12});
  ASSERT_EQ(four.num_cameras(), 4);
  EXPECT_EQ(four.cameras[1].name, "cam04");
  EXPECT_EQ(four.cameras[3].R, rig.cameras[12].R);
  EXPECT_EQ(SelectViews(rig, {15, 3}).cameras[0].name, "cam15");
  for (const std::vector<int>& bad : {std::vector<int>{16}, std::vector<int>{-1},
                                      std::vector<int>{1, 2, 1}}) {
    try {
      SelectViews(rig, bad);
      ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
      EXPECT_EQ(e.where().field, "views");
    }
  }
}

TEST(Rig, ParseViewList) {
  EXPECT_EQ(ParseViewList("0,4,8,12"), (std::vector<int>{0, 4, 8, 12}));
  EXPECT_EQ(ParseViewList(" 3 , 1 "), (std::vector<int>{3, 1}));
  EXPECT_EQ(ParseViewList("0-3,8"), (std::vector<int>{0, 1, 2, 3, 8}));
  EXPECT_EQ(ParseViewList("7"), (std::vector<int>{7}));
  for (const char* bad : {"", " ", "0,,4", "a", "1,2x", "-1", "3-1", "1,1", "0-2,2", "1.5",
                          "4-", "99999999999"}) {
    EXPECT_THROW(ParseViewList(bad), UsageError) << "'" << bad << "'";
  }
}

// A walking subject: 15 markers from the feet to the head, along a 4 m
// straight line in X with a slight sway in Z.
Eigen::Matrix3Xd WalkingCloud() {
  const int frames = 60, markers = 15;
  Eigen::Matrix3Xd points(3, frames * markers);
  for (int f = 0; f < frames; ++f) {
    const double s = -2.0 + 4.0 * f / (frames - 1) + 0.5;  // x in [-1.5, 2.5]
    for (int m = 0; m < markers; ++m) {
      const double y = 0.05 + 1.75 * m / (markers - 1);
      const double side = (m % 2 ? 0.2 : -0.2) + 0.05 * std::sin(0.3 * f);
      const double swing = 0.3 * std::sin(0.4 * f + m) * (y < 1.0 ? 1.0 - y : 0.3);
      points.col(f * markers + m) = Eigen::Vector3d(s + swing, y, 1.0 + side);
    }
  }
  return points;
}

TEST(Rig, FitRigToWalkingCloud) {
  const Eigen::Matrix3Xd points = WalkingCloud();
  const double margin = 15.0;
  const RigPreset fitted = FitRigPresetToPoints(RigPreset(), points, margin);
  EXPECT_NEAR(fitted.volume_center.x(), points.row(0).mean(), 1e-12);
  EXPECT_NEAR(fitted.volume_center.z(), points.row(2).mean(), 1e-12);
  EXPECT_NEAR(fitted.volume_center.y(),
              0.5 * (points.row(1).minCoeff() + points.row(1).maxCoeff()), 1e-12);
  EXPECT_EQ(fitted.camera_height_m, fitted.volume_center.y());
  // A 4 m walk needs a radius larger than 2 m; a 60 deg fov does it under 10 m.
  EXPECT_GT(fitted.radius_m, 2.0);
  EXPECT_LT(fitted.radius_m, 10.0);

  const Rig rig = FitRigToPoints(RigPreset(), points, margin);
  ASSERT_EQ(rig.num_cameras(), 16);
  auto all_visible = [&](const Rig& r, double m) {
    for (const Camera& c : r.cameras) {
      for (Eigen::Index i = 0; i < points.cols(); ++i) {
        Eigen::Vector2d px;
        if (!c.Project(points.col(i), &px) || !c.InImage(px, m)) return false;
      }
    }
    return true;
  };
  EXPECT_TRUE(all_visible(rig, margin));
  // Tight: 2 cm closer and some point leaves some image.
  RigPreset closer = fitted;
  closer.radius_m -= 0.02;
  EXPECT_FALSE(all_visible(Pear16Rig(closer), margin));
  // A larger margin needs a larger ring.
  EXPECT_GT(FitRigPresetToPoints(RigPreset(), points, 100.0).radius_m, fitted.radius_m);
}

TEST(Rig, FitRigRejectsBadInput) {
  try {
    FitRigToPoints(RigPreset(), Eigen::Matrix3Xd(3, 0), 10);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.where().field, "points");
  }
  Eigen::Matrix3Xd nan_points = WalkingCloud();
  nan_points(1, 7) = NAN;
  EXPECT_THROW(FitRigToPoints(RigPreset(), nan_points, 10), InputError);
  try {
    FitRigToPoints(RigPreset(), WalkingCloud(), 288);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.where().field, "margin_px");
  }
  EXPECT_THROW(FitRigToPoints(RigPreset(), WalkingCloud(), -1), InputError);
  // A single point works too.
  Eigen::Matrix3Xd one(3, 1);
  one << 1, 1, 1;
  const Rig rig = FitRigToPoints(RigPreset(), one, 10);
  Eigen::Vector2d px;
  ASSERT_TRUE(rig.cameras[3].Project(one.col(0), &px));
  EXPECT_NEAR(px.x(), 352, 1e-9);
}

}  // namespace
}  // namespace swarmcap
