#include "swarmcap/synth/resample.h"

#include <gtest/gtest.h>

#include "swarmcap/geometry/rotation.h"

namespace swarmcap {
namespace {

// Two joints: a root with 3 positions + ZYX rotations, a child with ZYX.
Skeleton TwoJoints() {
  Skeleton s;
  SkeletonJoint root;
  root.name = "root";
  root.channels = {Channel::kXposition, Channel::kYposition, Channel::kZposition,
                   Channel::kZrotation, Channel::kYrotation, Channel::kXrotation};
  root.rotation_order = {3, 4, 5};
  SkeletonJoint child;
  child.name = "child";
  child.parent = 0;
  child.offset = Eigen::Vector3d(0, 0.5, 0);
  child.channels = {Channel::kZrotation, Channel::kYrotation, Channel::kXrotation};
  child.rotation_order = {0, 1, 2};
  child.first_channel = 6;
  s.joints = {root, child};
  s.num_channels = 9;
  return s;
}

TEST(Resample, SameRateReproducesTheFrames) {
  const Skeleton s = TwoJoints();
  Motion m;
  m.frame_time_s = 1.0 / 25.0;
  m.values = Eigen::MatrixXd::Random(10, 9) * 0.5;
  ClipInfo info;
  ResampleOptions o;
  o.fps = 25.0;
  const Motion r = ResampleMotion(s, m, info, o);
  ASSERT_EQ(r.num_frames(), 10);
  EXPECT_TRUE(r.values.isApprox(m.values, 1e-9));
}

TEST(Resample, MidpointIsTheSlerpAndPositionsAreLinear) {
  const Skeleton s = TwoJoints();
  Motion m;
  m.frame_time_s = 1.0 / 50.0;
  m.values = Eigen::MatrixXd::Zero(3, 9);
  m.values.row(0) << 0, 1, 0, 0.2, -0.4, 0.1, 0.3, 0.2, -0.5;
  m.values.row(2) << 1, 1, 2, 1.0, 0.3, -0.6, -0.4, 0.9, 0.2;
  m.values.row(1) = m.values.row(2);  // frame 1 == frame 2; output at 25 fps uses frames 0 and 2
  ClipInfo info;
  ResampleOptions o;
  o.fps = 100.0;  // output frame 1 is halfway between source frames 0 and 1
  const Motion r = ResampleMotion(s, m, info, o);
  ASSERT_EQ(r.num_frames(), 5);
  const int order[3] = {2, 1, 0};
  for (int joint = 0; joint < 2; ++joint) {
    const int c = joint == 0 ? 3 : 6;
    const double a0[3] = {m.values(0, c), m.values(0, c + 1), m.values(0, c + 2)};
    const double a1[3] = {m.values(1, c), m.values(1, c + 1), m.values(1, c + 2)};
    const Eigen::Quaterniond q0(EulerToMatrix(order, a0)), q1(EulerToMatrix(order, a1));
    const double am[3] = {r.values(1, c), r.values(1, c + 1), r.values(1, c + 2)};
    EXPECT_TRUE(EulerToMatrix(order, am).isApprox(q0.slerp(0.5, q1).toRotationMatrix(), 1e-12)) << joint;
  }
  EXPECT_NEAR(r.values(1, 0), 0.5, 1e-12);
  EXPECT_NEAR(r.values(1, 2), 1.0, 1e-12);
}

TEST(Resample, SkipsATposeFrameAndCoversTheClip) {
  const Skeleton s = TwoJoints();
  Motion m;
  m.frame_time_s = 0.008333;  // as files store 120 fps
  m.values = Eigen::MatrixXd::Zero(121, 9);
  for (int f = 0; f < 121; ++f) m.values(f, 0) = f;  // x = source frame index
  ClipInfo info;
  info.first_frame_is_tpose = true;
  ResampleOptions o;
  o.fps = 25.0;
  const Motion r = ResampleMotion(s, m, info, o);
  // 120 used frames span 119/120 s: output frames at t = 0, 0.04, ..., 0.96.
  ASSERT_EQ(r.num_frames(), 25);
  EXPECT_NEAR(r.values(0, 0), 1.0, 1e-9);          // frame 0 was skipped
  EXPECT_NEAR(r.values(5, 0), 1.0 + 24.0, 1e-6);   // 0.2 s later = 24 source frames
}

}  // namespace
}  // namespace swarmcap
