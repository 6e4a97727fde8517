#include "swarmcap/body/body_model.h"

#include <random>
#include <set>

#include <gtest/gtest.h>

#include "swarmcap/body/body_test_util.h"
#include "swarmcap/body/builtin_skeleton.h"
#include "swarmcap/body/kinematics.h"
#include "swarmcap/body/source_markers.h"
#include "swarmcap/geometry/rotation.h"
#include "swarmcap/util/error.h"

namespace swarmcap {
namespace {

BodyModelOptions RestOptions() {
  BodyModelOptions o;
  o.lock_rule = LockRule::kRest;
  return o;
}

// The source joints the model rotates.
std::set<std::string> ModelJointNames(const BodyModel& model, const Skeleton& s) {
  std::set<std::string> out;
  for (int k = 0; k < kNumModelJoints; ++k) out.insert(s.joints[model.source_joint(k)].name);
  return out;
}

double MaxMarkerError(const Eigen::Matrix<double, 3, kNumMarkers>& a, const Eigen::Matrix3Xd& b) {
  return (a - b).colwise().norm().maxCoeff();
}

std::vector<Skeleton> AllVariants() {
  return {BuiltinSkeleton(), testing::AsfLikeSkeleton(), testing::AccadLikeSkeleton(),
          testing::MrlLikeSkeleton()};
}

TEST(BodyModel, WithMarkersCarriesAnyNumberOfMarkersOnTheirJoints) {
  const Skeleton s = BuiltinSkeleton();
  const BodyModel model = BodyModel::Build(s, MapSkeleton(s), RestOptions());
  EXPECT_TRUE(model.builtin_markers());
  EXPECT_EQ(model.num_markers(), kNumMarkers);
  EXPECT_EQ(model.marker_names()[kLKnee], "l_knee");
  // 40 markers, on every joint in turn, each at its own offset.
  std::vector<BodyMarker> markers;
  for (int i = 0; i < 40; ++i) {
    markers.push_back({"M" + std::to_string(i), i % kNumModelJoints,
                       Eigen::Vector3d(0.01 * i, -0.02 + 0.001 * i, 0.05 - 0.002 * i)});
  }
  const BodyModel custom = model.WithMarkers(markers);
  EXPECT_FALSE(custom.builtin_markers());
  EXPECT_NE(custom.id(), model.id());
  ASSERT_EQ(custom.num_markers(), 40);
  EXPECT_EQ(custom.FindMarker("M17"), 17);
  EXPECT_EQ(custom.FindMarker("l_knee"), -1);
  // The marker is the carrying joint's frame applied to its offset.
  BodyData data(custom);
  EXPECT_EQ(data.markers.cols(), 40);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.8, 0.8);
  for (int trial = 0; trial < 5; ++trial) {
    Eigen::VectorXd q = custom.RestPose();
    for (int p = 0; p < kNumBodyParams; ++p) q[p] += u(rng);
    ForwardKinematics(custom, q, &data);
    for (int i = 0; i < 40; ++i) {
      const int k = markers[i].joint;
      EXPECT_EQ(custom.marker_joint(i), k);
      const Eigen::Vector3d expected = data.joint_rotation[k] * markers[i].point + data.joint_origin[k];
      EXPECT_LT((data.markers.col(i) - expected).norm(), 1e-12) << i;
      // marker_point() is the same point in the source joint's frame.
      const Eigen::Vector3d source = SourceJointRotation(custom, data, k) * custom.marker_point(i) + data.joint_origin[k];
      EXPECT_LT((data.markers.col(i) - source).norm(), 1e-12) << i;
    }
    // The joints are the model's own: the same as the 19-marker model's.
    BodyData builtin(model);
    ForwardKinematics(model, q, &builtin);
    for (int k = 0; k < kNumModelJoints; ++k) EXPECT_LT((builtin.joint_origin[k] - data.joint_origin[k]).norm(), 1e-15);
  }
  // Each partition lists the markers its joints move.
  for (const BodyPartition& part : custom.partitions()) {
    std::vector<int> expected;
    for (int i = 0; i < 40; ++i) {
      if (part.moved_joint_mask & (1u << markers[i].joint)) expected.push_back(i);
    }
    EXPECT_EQ(part.markers, expected) << part.name;
  }
  EXPECT_EQ(custom.partitions()[0].markers.size(), 40u);
  // The Jacobian has a row triple per marker and matches central differences.
  Eigen::VectorXd q = custom.RestPose();
  for (int p = 3; p < kNumBodyParams; ++p) q[p] = 0.3 * std::sin(p);
  ForwardKinematics(custom, q, &data);
  Eigen::MatrixXd jac;
  MarkerJacobian(custom, data, &jac);
  ASSERT_EQ(jac.rows(), 120);
  BodyData plus(custom), minus(custom);
  for (int p = 0; p < kNumBodyParams; ++p) {
    Eigen::VectorXd qp = q, qm = q;
    qp[p] += 1e-6;
    qm[p] -= 1e-6;
    ForwardKinematics(custom, qp, &plus);
    ForwardKinematics(custom, qm, &minus);
    const Eigen::Matrix3Xd d = (plus.markers - minus.markers) / 2e-6;
    for (int i = 0; i < 40; ++i) EXPECT_LT((jac.block<3, 1>(3 * i, p) - d.col(i)).norm(), 1e-6) << p << " " << i;
  }
}

TEST(BodyModel, WithMarkersRejectsABadList) {
  const Skeleton s = BuiltinSkeleton();
  const BodyModel model = BodyModel::Build(s, MapSkeleton(s), RestOptions());
  EXPECT_THROW(model.WithMarkers({}), InputError);
  EXPECT_THROW(model.WithMarkers({{"A", 0, Eigen::Vector3d::Zero()}, {"A", 1, Eigen::Vector3d::Zero()}}), InputError);
  EXPECT_THROW(model.WithMarkers({{"A", kNumModelJoints, Eigen::Vector3d::Zero()}}), InputError);
  EXPECT_THROW(model.WithMarkers({{"", 0, Eigen::Vector3d::Zero()}}), InputError);
  std::vector<BodyMarker> many(kMaxMarkers + 1);
  for (int i = 0; i <= kMaxMarkers; ++i) many[i] = {"M" + std::to_string(i), 0, Eigen::Vector3d::Zero()};
  EXPECT_THROW(model.WithMarkers(many), InputError);
  many.pop_back();
  EXPECT_EQ(model.WithMarkers(many).num_markers(), kMaxMarkers);
}

TEST(BodyModel, ParametersAndPartitionsAreLaidOutByStage) {
  const Skeleton s = BuiltinSkeleton();
  const BodyModel model = BodyModel::Build(s, MapSkeleton(s), RestOptions());
  EXPECT_EQ(model.num_params(), 45);
  const auto& parts = model.partitions();
  ASSERT_EQ(parts.size(), 6u);
  const char* names[] = {"torso", "left_arm", "right_arm", "left_leg", "right_leg", "head"};
  const int first[] = {0, 6, 15, 24, 33, 42};
  const int count[] = {6, 9, 9, 9, 9, 3};
  for (int p = 0; p < 6; ++p) {
    EXPECT_EQ(parts[p].name, names[p]);
    EXPECT_EQ(model.PartitionIndex(names[p]), p);
    ASSERT_EQ(static_cast<int>(parts[p].params.size()), count[p]);
    for (int i = 0; i < count[p]; ++i) EXPECT_EQ(parts[p].params[i], first[p] + i);
  }
  EXPECT_EQ(parts[0].markers.size(), 19u);
  EXPECT_EQ(parts[0].moved_joints.size(), 14u);
  EXPECT_EQ(parts[1].joints, (std::vector<int>{kLShoulderJoint, kLElbowJoint, kLWristJoint}));
  EXPECT_EQ(parts[1].markers, (std::vector<int>{kLShoulder, kLElbow, kLWrist, kLHand}));
  EXPECT_EQ(parts[4].markers, (std::vector<int>{kRHip, kRKnee, kRAnkle, kRToe}));
  EXPECT_EQ(parts[5].joints, (std::vector<int>{kNeckJoint}));
  EXPECT_EQ(parts[5].markers, (std::vector<int>{kNeck, kHeadTop}));

  const auto& pn = model.param_names();
  ASSERT_EQ(pn.size(), 45u);
  EXPECT_EQ(pn[0], "root_tx");
  EXPECT_EQ(pn[3], "root_ry");
  EXPECT_EQ(pn[4], "root_rx");
  EXPECT_EQ(pn[5], "root_rz");
  // Built-in limbs hang along -Y: twist (Y) is the middle axis.
  EXPECT_EQ(pn[6], "l_shoulder_rx");
  EXPECT_EQ(pn[7], "l_shoulder_ry");
  EXPECT_EQ(pn[FirstParam(kLKneeJoint)], "l_knee_rx");
  EXPECT_EQ(pn[44], "neck_rz");
  EXPECT_EQ(model.ParamIndex("l_elbow_rz"), FirstParam(kLElbowJoint) + 2);
  EXPECT_EQ(model.ParamIndex("nope"), -1);
  for (int p = 0; p < 45; ++p) {
    const int k = model.param_joint(p);
    EXPECT_GE(p, FirstParam(k));
    EXPECT_LT(p, FirstParam(k) + (k == 0 ? 6 : 3));
  }
}

TEST(BodyModel, MiddleEulerAxisFollowsTheBone) {
  // T-pose arms: the arm bones lie along X, so X is their middle axis.
  Skeleton s = BuiltinSkeleton();
  for (const char* side : {"Left", "Right"}) {
    const double x = std::string(side) == "Left" ? 1.0 : -1.0;
    for (const char* j : {"ForeArm", "Hand", "FingerBase", "HandIndex1"}) {
      auto& joint = s.joints[s.FindJoint(std::string(side) + j)];
      joint.offset = Eigen::Vector3d(x * joint.offset.norm(), 0, 0);
    }
    auto& index = s.joints[s.FindJoint(std::string(side) + "HandIndex1")];
    index.end_site = Eigen::Vector3d(x * 0.04, 0, 0);
  }
  const BodyModel model = BodyModel::Build(s, MapSkeleton(s), RestOptions());
  for (int k : {kLShoulderJoint, kLElbowJoint, kLWristJoint, kRShoulderJoint, kRWristJoint}) {
    EXPECT_EQ(model.axis_order(k)[1], 0) << ModelJointName(k);
  }
  for (int k : {kLHipJoint, kLKneeJoint, kRAnkleJoint, kNeckJoint}) {
    EXPECT_NE(model.axis_order(k)[1], 0) << ModelJointName(k);
  }
  EXPECT_EQ(model.axis_order(kRAnkleJoint)[1], 2);  // the foot points +Z... mostly
  EXPECT_EQ(model.axis_order(kNeckJoint)[1], 1);
  EXPECT_EQ(model.axis_order(kRootJoint), (std::array<int, 3>{1, 0, 2}));

  // ASF: the axis is chosen in the joint's `axis` frame.
  const Skeleton asf = testing::AsfLikeSkeleton();
  const BodyModel m2 = BodyModel::Build(asf, MapSkeleton(asf), RestOptions());
  for (int k = 1; k < kNumModelJoints; ++k) {
    const Eigen::Vector3d b = (m2.euler_frame(k).transpose() * m2.bone(k)).cwiseAbs();
    const int mid = m2.axis_order(k)[1];
    EXPECT_GE(b[mid], b.maxCoeff()) << ModelJointName(k);
    std::array<int, 3> sorted = m2.axis_order(k);
    std::sort(sorted.begin(), sorted.end());
    EXPECT_EQ(sorted, (std::array<int, 3>{0, 1, 2}));
  }
}

TEST(BodyModel, RestPoseReproducesTheSourceRestPose) {
  for (const Skeleton& s : AllVariants()) {
    SCOPED_TRACE(s.name);
    const JointMapping mapping = MapSkeleton(s);
    const BodyModel model = BodyModel::Build(s, mapping, RestOptions());
    EXPECT_EQ(model.lock_rule(), LockRule::kRest);
    BodyData data(model);
    ForwardKinematics(model, model.RestPose(), &data);
    const Eigen::Matrix3Xd truth =
        SourceMarkerSet::Make(s, mapping).Compute(s, Eigen::VectorXd::Zero(s.num_channels));
    EXPECT_LT(MaxMarkerError(data.markers, truth), 1e-12);
    // Joint origins are the source joint origins too.
    std::vector<Eigen::Isometry3d> w;
    SkeletonForwardKinematics(s, Eigen::VectorXd::Zero(s.num_channels), &w);
    for (int k = 0; k < kNumModelJoints; ++k) {
      EXPECT_LT((data.joint_origin[k] - w[model.source_joint(k)].translation()).norm(), 1e-12);
      EXPECT_TRUE(SourceJointRotation(model, data, k).isApprox(w[model.source_joint(k)].linear(), 1e-12));
    }
  }
}

// The brief's exactness test, decomposing by hand (independent of
// ModelPoseFromSourceFrame).
TEST(BodyModel, MatchesSourceFkWhenOnlyModelJointsMove) {
  std::mt19937 rng(42);
  for (const Skeleton& s : AllVariants()) {
    SCOPED_TRACE(s.name);
    const JointMapping mapping = MapSkeleton(s);
    const BodyModel model = BodyModel::Build(s, mapping, RestOptions());
    const SourceMarkerSet truth_set = SourceMarkerSet::Make(s, mapping);
    const std::set<std::string> moving = ModelJointNames(model, s);
    BodyData data(model);
    for (int trial = 0; trial < 20; ++trial) {
      const Eigen::VectorXd frame = testing::RandomFrame(s, moving, &rng);
      std::vector<Eigen::Isometry3d> w;
      SkeletonForwardKinematics(s, frame, &w);
      Eigen::VectorXd q(45);
      const Eigen::Isometry3d& pelvis = w[model.source_joint(0)];
      q.head<3>() = pelvis.translation();
      const int root_order[3] = {1, 0, 2};
      MatrixToEuler(pelvis.linear(), root_order, q.data() + 3);
      for (int k = 1; k < kNumModelJoints; ++k) {
        const SkeletonJoint& j = s.joints[model.source_joint(k)];
        const Eigen::Matrix3d local = JointLocalTransform(j, frame).linear();
        MatrixToEuler(j.axis.transpose() * local * j.axis, model.axis_order(k).data(),
                      q.data() + FirstParam(k));
      }
      ForwardKinematics(model, q, &data);
      EXPECT_LT(MaxMarkerError(data.markers, truth_set.Compute(s, frame)), 1e-9);
      EXPECT_TRUE(q.isApprox(ModelPoseFromSourceFrame(model, s, frame), 1e-12));
    }
  }
}

TEST(BodyModel, LockedJointsMakeTheModelDifferFromTheSource) {
  // The converse: a source frame that bends a locked joint (Spine) is not
  // reproduced by the model, so the test above can fail.
  const Skeleton s = BuiltinSkeleton();
  const JointMapping mapping = MapSkeleton(s);
  const BodyModel model = BodyModel::Build(s, mapping, RestOptions());
  Eigen::VectorXd frame = Eigen::VectorXd::Zero(s.num_channels);
  frame[s.joints[s.FindJoint("Spine")].first_channel + 2] = 0.5;
  BodyData data(model);
  ForwardKinematics(model, ModelPoseFromSourceFrame(model, s, frame), &data);
  EXPECT_GT(MaxMarkerError(data.markers, SourceMarkerSet::Make(s, mapping).Compute(s, frame)), 0.05);
  std::set<std::string> locked;
  for (const auto& l : model.locked_joints()) locked.insert(l.name);
  EXPECT_EQ(locked, (std::set<std::string>{"LHipJoint", "RHipJoint", "LowerBack", "Spine",
                                           "Spine1", "Neck1", "Head", "LeftShoulder",
                                           "RightShoulder", "LeftFingerBase", "LeftHandIndex1",
                                           "RightFingerBase", "RightHandIndex1", "LeftToeBase",
                                           "RightToeBase"}));
}

// A clip whose locked joints hold a constant pose (plus frame 0, a T-pose
// with other values), and whose model joints move at random.
Motion ClipWithConstantLocks(const Skeleton& s, const BodyModel& ref, int frames, std::mt19937* rng) {
  const std::set<std::string> moving = ModelJointNames(ref, s);
  Eigen::VectorXd locks = Eigen::VectorXd::Zero(s.num_channels);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  for (const auto& j : s.joints) {
    if (j.parent < 0 || moving.count(j.name)) continue;
    for (size_t c = 0; c < j.channels.size(); ++c) locks[j.first_channel + static_cast<int>(c)] = u(*rng);
  }
  Motion motion;
  motion.values.resize(frames, s.num_channels);
  for (int f = 0; f < frames; ++f) {
    Eigen::VectorXd frame = testing::RandomFrame(s, moving, rng, 0.8);
    frame += f == 0 ? Eigen::VectorXd(-2.0 * locks) : locks;
    motion.values.row(f) = frame.transpose();
  }
  return motion;
}

TEST(BodyModel, ClipMeanLocksReproduceAClipWithConstantLockedJoints) {
  std::mt19937 rng(5);
  for (const Skeleton& s : AllVariants()) {
    SCOPED_TRACE(s.name);
    const JointMapping mapping = MapSkeleton(s);
    const BodyModel ref = BodyModel::Build(s, mapping, RestOptions());
    const Motion motion = ClipWithConstantLocks(s, ref, 12, &rng);
    BodyModelOptions options;
    options.skip_first_frame = true;
    const BodyModel mean = BodyModel::Build(s, mapping, options, &motion);
    EXPECT_EQ(mean.lock_rule(), LockRule::kClipMean);
    EXPECT_EQ(mean.num_lock_frames(), 11);
    options.skip_first_frame = false;
    const BodyModel with_tpose = BodyModel::Build(s, mapping, options, &motion);
    EXPECT_EQ(with_tpose.num_lock_frames(), 12);
    const BodyModel rest = BodyModel::Build(s, mapping, RestOptions(), &motion);
    EXPECT_EQ(rest.lock_rule(), LockRule::kRest);

    const SourceMarkerSet truth_set = SourceMarkerSet::Make(s, mapping);
    BodyData d_mean(mean), d_tpose(with_tpose), d_rest(rest);
    double worst_mean = 0, best_tpose = 1e9, best_rest = 1e9;
    for (int f = 1; f < motion.num_frames(); ++f) {
      const Eigen::VectorXd frame = motion.values.row(f).transpose();
      const Eigen::Matrix3Xd truth = truth_set.Compute(s, frame);
      ForwardKinematics(mean, ModelPoseFromSourceFrame(mean, s, frame), &d_mean);
      ForwardKinematics(with_tpose, ModelPoseFromSourceFrame(with_tpose, s, frame), &d_tpose);
      ForwardKinematics(rest, ModelPoseFromSourceFrame(rest, s, frame), &d_rest);
      worst_mean = std::max(worst_mean, MaxMarkerError(d_mean.markers, truth));
      best_tpose = std::min(best_tpose, MaxMarkerError(d_tpose.markers, truth));
      best_rest = std::min(best_rest, MaxMarkerError(d_rest.markers, truth));
    }
    EXPECT_LT(worst_mean, 1e-9);
    EXPECT_GT(best_tpose, 1e-3);
    EXPECT_GT(best_rest, 1e-2);
  }
}

TEST(BodyModel, ChordalMeanOfOppositeTurnsIsNoTurn) {
  const Skeleton s = BuiltinSkeleton();
  const int c = s.joints[s.FindJoint("LeftShoulder")].first_channel;  // Zrotation
  Motion motion;
  motion.values = Eigen::MatrixXd::Zero(3, s.num_channels);
  motion.values(0, c) = 0.6;
  motion.values(1, c) = -0.6;
  motion.values(2, c + 1) = 0.0;
  BodyModelOptions options;
  const BodyModel model = BodyModel::Build(s, MapSkeleton(s), options, &motion);
  for (const LockedJoint& l : model.locked_joints()) {
    EXPECT_NEAR(l.angle_rad, 0.0, 1e-12) << l.name;
  }
  motion.values.row(2) = motion.values.row(0);  // two of +0.6, one of -0.6
  const BodyModel m2 = BodyModel::Build(s, MapSkeleton(s), options, &motion);
  for (const LockedJoint& l : m2.locked_joints()) {
    if (l.name != "LeftShoulder") continue;
    // The chordal mean of angles {a, a, -a} about one axis: atan(sin a / 3 / ((2 cos a + cos a) / 3)).
    EXPECT_NEAR(l.angle_rad, std::atan2(std::sin(0.6) / 3.0, std::cos(0.6)), 1e-9);
  }
}

TEST(BodyModel, FallsBackToRestWithoutUsableFrames) {
  const Skeleton s = BuiltinSkeleton();
  BodyModelOptions options;
  EXPECT_EQ(options.lock_rule, LockRule::kClipMean);
  EXPECT_EQ(BodyModel::Build(s, MapSkeleton(s), options).lock_rule(), LockRule::kRest);
  const MotionClip clip = BuiltinRestClip();
  options.skip_first_frame = true;
  const BodyModel m = BodyModel::Build(s, MapSkeleton(s), options, &clip.motion);
  EXPECT_EQ(m.lock_rule(), LockRule::kRest);
  EXPECT_EQ(m.num_lock_frames(), 0);
  MotionClip tpose = clip;
  tpose.info.first_frame_is_tpose = true;
  EXPECT_EQ(BuildBodyModel(tpose, MapSkeleton(s)).lock_rule(), LockRule::kRest);
  tpose.info.first_frame_is_tpose = false;
  const BodyModel from_clip = BuildBodyModel(tpose, MapSkeleton(s));
  EXPECT_EQ(from_clip.lock_rule(), LockRule::kClipMean);
  EXPECT_EQ(std::string(LockRuleName(from_clip.lock_rule())), "clip-mean");
}

TEST(BodyModel, RestPoseHoldsThePelvisPosition) {
  const MotionClip clip = BuiltinRestClip();
  const JointMapping mapping = MapSkeleton(clip.skeleton);
  const BodyModel model = BuildBodyModel(clip, mapping);
  // BVH root: position channels replace the OFFSET, so the rest (zero
  // channels) pelvis is at the origin; the clip mean lifts it.
  const BodyModel rest = BodyModel::Build(clip.skeleton, mapping, RestOptions());
  EXPECT_TRUE(rest.RestPose().isZero(0.0));
  EXPECT_NEAR(model.RestPose()[1], kBuiltinPelvisHeightM, 1e-12);
  const Eigen::VectorXd q = ModelPoseFromSourceFrame(model, clip.skeleton, clip.motion.values.row(0).transpose());
  EXPECT_TRUE(q.isApprox(model.RestPose(), 1e-12));
}

TEST(BodyModel, OptionsValidation) {
  BodyModelOptions o;
  std::string error = "x";
  EXPECT_TRUE(o.IsValid(&error));
  EXPECT_TRUE(error.empty());
  EXPECT_TRUE(o.IsValid(nullptr));
  o.limits_path = "tests/data/body/no_such_limits.json";
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("no_such_limits"), std::string::npos);
  o = {};
  o.lock_rule = static_cast<LockRule>(9);
  EXPECT_FALSE(o.IsValid(&error));
  const Skeleton s = BuiltinSkeleton();
  EXPECT_THROW(BodyModel::Build(s, MapSkeleton(s), o), InputError);
}

TEST(BodyModel, BadInputThrows) {
  const Skeleton s = BuiltinSkeleton();
  Motion wrong;
  wrong.values = Eigen::MatrixXd::Zero(2, s.num_channels - 3);
  EXPECT_THROW(BodyModel::Build(s, MapSkeleton(s), {}, &wrong), InputError);
  JointMapping bad = MapSkeleton(s);
  bad.source.erase("neck");
  try {
    BodyModel::Build(s, bad);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("neck"), std::string::npos);
  }
  EXPECT_THROW(SourceMarkerSet::Make(s, bad), InputError);
}

}  // namespace
}  // namespace swarmcap
