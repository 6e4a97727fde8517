#include "swarmcap/body/builtin_skeleton.h"

#include <gtest/gtest.h>

#include "swarmcap/body/joint_mapping.h"
#include "swarmcap/body/source_markers.h"

namespace swarmcap {
namespace {

TEST(BuiltinSkeleton, HasTheCmuCgspeedHierarchyAndChannels) {
  const Skeleton s = BuiltinSkeleton();
  ASSERT_EQ(s.joints.size(), 31u);
  EXPECT_EQ(s.num_channels, 6 + 30 * 3);
  EXPECT_EQ(s.joints[0].name, "Hips");
  EXPECT_EQ(s.joints[0].channels.size(), 6u);
  auto parent_of = [&](const char* name) {
    const int j = s.FindJoint(name);
    EXPECT_GE(j, 0) << name;
    return j < 0 || s.joints[j].parent < 0 ? std::string() : s.joints[s.joints[j].parent].name;
  };
  EXPECT_EQ(parent_of("LHipJoint"), "Hips");
  EXPECT_EQ(parent_of("LeftUpLeg"), "LHipJoint");
  EXPECT_EQ(parent_of("RightToeBase"), "RightFoot");
  EXPECT_EQ(parent_of("LowerBack"), "Hips");
  EXPECT_EQ(parent_of("Neck"), "Spine1");
  EXPECT_EQ(parent_of("Head"), "Neck1");
  EXPECT_EQ(parent_of("LeftShoulder"), "Spine1");
  EXPECT_EQ(parent_of("RightHandIndex1"), "RightFingerBase");
  EXPECT_EQ(parent_of("LThumb"), "LeftHand");
  for (size_t i = 1; i < s.joints.size(); ++i) {
    const auto& j = s.joints[i];
    ASSERT_EQ(j.channels.size(), 3u) << j.name;
    EXPECT_EQ(j.channels[0], Channel::kZrotation);
    EXPECT_EQ(j.channels[1], Channel::kYrotation);
    EXPECT_EQ(j.channels[2], Channel::kXrotation);
    EXPECT_LT(j.parent, static_cast<int>(i));
    EXPECT_EQ(j.first_channel, 6 + 3 * (static_cast<int>(i) - 1));
  }
  for (const char* end : {"Head", "LeftToeBase", "RightHandIndex1", "LThumb"}) {
    EXPECT_TRUE(s.joints[s.FindJoint(end)].end_site.has_value()) << end;
  }
}

TEST(BuiltinSkeleton, IsAPlausibleStandingAdult) {
  const MotionClip clip = BuiltinRestClip();
  EXPECT_NEAR(clip.skeleton.RestHeight(), 1.75, 0.03);
  EXPECT_EQ(clip.info.format, "builtin");
  EXPECT_EQ(clip.info.family, "builtin");
  EXPECT_DOUBLE_EQ(clip.motion.frame_time_s, 1.0 / 25.0);
  ASSERT_EQ(clip.motion.num_frames(), 1);
  ASSERT_EQ(clip.motion.values.cols(), clip.skeleton.num_channels);

  const SourceMarkerSet set = SourceMarkerSet::Make(clip.skeleton, MapSkeleton(clip.skeleton));
  const Eigen::Matrix3Xd x = set.Compute(clip.skeleton, clip.motion.values.row(0).transpose());
  const auto y = [&](int m) { return x(1, m); };
  EXPECT_NEAR(y(kHeadTop), 1.75, 0.01);
  EXPECT_NEAR(y(kLToe), 0.01, 0.011);  // on the floor
  EXPECT_NEAR(y(kPelvis), kBuiltinPelvisHeightM, 1e-12);
  EXPECT_GT(y(kNeck), y(kLShoulder) - 0.05);
  EXPECT_GT(y(kLShoulder), y(kLElbow));
  EXPECT_GT(y(kLElbow), y(kLWrist));
  EXPECT_GT(y(kLWrist), y(kLHand));
  EXPECT_GT(y(kLHip), y(kLKnee));
  EXPECT_GT(y(kLKnee), y(kLAnkle));
  // Left is +X, the toes point +Z, arms hang down.
  EXPECT_GT(x(0, kLShoulder), 0.1);
  EXPECT_LT(x(0, kRShoulder), -0.1);
  EXPECT_GT(x(2, kLToe), x(2, kLAnkle) + 0.1);
  EXPECT_NEAR(x(0, kLWrist), x(0, kLShoulder), 1e-12);
  const double arm = (x.col(kLShoulder) - x.col(kLWrist)).norm();
  const double leg = (x.col(kLHip) - x.col(kLAnkle)).norm();
  EXPECT_NEAR(arm, 0.54, 0.05);
  EXPECT_NEAR(leg, 0.83, 0.05);
  EXPECT_NEAR((x.col(kLShoulder) - x.col(kRShoulder)).norm(), 0.36, 0.04);
}

}  // namespace
}  // namespace swarmcap
