#include "swarmcap/body/joint_limits.h"

#include <random>

#include <gtest/gtest.h>

#include "swarmcap/body/body_model.h"
#include "swarmcap/body/body_test_util.h"
#include "swarmcap/body/builtin_skeleton.h"
#include "swarmcap/body/kinematics.h"
#include "swarmcap/geometry/rotation.h"
#include "swarmcap/util/error.h"
#include "tests/testing.h"

namespace swarmcap {
namespace {

BodyModel Model(const Skeleton& s, LimitsPreset preset, const std::string& path = "") {
  BodyModelOptions o;
  o.lock_rule = LockRule::kRest;
  o.limits = preset;
  o.limits_path = path;
  return BodyModel::Build(s, MapSkeleton(s), o);
}

TEST(JointLimits, DefaultIsUnbounded) {
  const BodyModel model = Model(BuiltinSkeleton(), LimitsPreset::kNone);
  EXPECT_TRUE(model.limits().IsUnbounded());
  Eigen::VectorXd q = Eigen::VectorXd::Constant(45, 1e6);
  EXPECT_TRUE(model.WithinLimits(q));
  q[7] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(model.WithinLimits(q));
}

TEST(JointLimits, AnatomicalKneesAndElbowsBendOneWay) {
  for (const Skeleton& s : {BuiltinSkeleton(), testing::AsfLikeSkeleton(), testing::MrlLikeSkeleton()}) {
    SCOPED_TRACE(s.name);
    const BodyModel model = Model(s, LimitsPreset::kAnatomical);
    const JointLimits& lim = model.limits();
    EXPECT_FALSE(lim.IsUnbounded());
    EXPECT_TRUE(model.WithinLimits(model.RestPose()));
    for (int i = 0; i < 6; ++i) {
      EXPECT_TRUE(std::isinf(lim.lower[i]) && std::isinf(lim.upper[i])) << i;
    }
    BodyData rest(model), bent(model);
    ForwardKinematics(model, model.RestPose(), &rest);
    const Eigen::Vector3d forward = Eigen::Vector3d::UnitZ();  // every variant faces +Z
    struct Case {
      int joint, child;
      double direction;  // +1: flexion moves the child forward
    };
    for (const Case c : {Case{kLKneeJoint, kLAnkleJoint, -1}, Case{kRKneeJoint, kRAnkleJoint, -1},
                         Case{kLElbowJoint, kLWristJoint, +1}, Case{kRElbowJoint, kRWristJoint, +1}}) {
      SCOPED_TRACE(ModelJointName(c.joint));
      // Exactly one parameter of the joint is one-way: [-10, 160] degrees or mirrored.
      int flex = -1;
      for (int f = 0; f < 3; ++f) {
        const int p = FirstParam(c.joint) + f;
        if (std::abs(lim.upper[p] + lim.lower[p]) > 1e-9) {
          EXPECT_NEAR(RadToDeg(lim.upper[p] - lim.lower[p]), 170.0, 1e-9);
          EXPECT_EQ(flex, -1);
          flex = p;
        }
      }
      ASSERT_GE(flex, 0);
      EXPECT_NE(flex, FirstParam(c.joint) + 1);  // not the twist
      // Bending to the middle of the long side moves the child the right way.
      const double mid = std::abs(lim.upper[flex]) > std::abs(lim.lower[flex]) ? 0.5 * lim.upper[flex]
                                                                                : 0.5 * lim.lower[flex];
      Eigen::VectorXd q = model.RestPose();
      q[flex] = mid;
      EXPECT_TRUE(model.WithinLimits(q));
      ForwardKinematics(model, q, &bent);
      const double moved = (bent.joint_origin[c.child] - rest.joint_origin[c.child]).dot(forward);
      EXPECT_GT(moved * c.direction, 0.1);
      // The other way is out of the box, and clamping brings it back.
      q[flex] = -mid;
      EXPECT_FALSE(model.WithinLimits(q));
      model.ClampToLimits(&q);
      EXPECT_TRUE(model.WithinLimits(q));
      EXPECT_NEAR(std::abs(RadToDeg(q[flex])), 10.0, 1e-9);
    }
    // Twist stays off the gimbal lock.
    for (int k = 1; k < kNumModelJoints; ++k) {
      EXPECT_LT(lim.upper[FirstParam(k) + 1], kPi / 2);
      EXPECT_GT(lim.lower[FirstParam(k) + 1], -kPi / 2);
    }
  }
}

TEST(JointLimits, ReadsAJsonFile) {
  const std::string path = swarmcap::testing::TestData("body/limits_deg.json");
  const BodyModel model = Model(BuiltinSkeleton(), LimitsPreset::kNone, path);
  const JointLimits& lim = model.limits();
  const int knee = model.ParamIndex("l_knee_rx");
  EXPECT_NEAR(lim.lower[knee], 0.0, 1e-15);
  EXPECT_NEAR(lim.upper[knee], DegToRad(150.0), 1e-15);
  const int neck_twist = FirstParam(kNeckJoint) + 1;
  EXPECT_TRUE(std::isinf(lim.lower[neck_twist]));
  EXPECT_NEAR(lim.upper[neck_twist], DegToRad(30.0), 1e-15);
  EXPECT_DOUBLE_EQ(lim.lower[1], 0.5);  // root_ty in metres
  EXPECT_DOUBLE_EQ(lim.upper[1], 1.5);
  // "preset": "anatomical" filled in the rest.
  const BodyModel anatomical = Model(BuiltinSkeleton(), LimitsPreset::kAnatomical);
  const int elbow = FirstParam(kRElbowJoint);
  EXPECT_EQ(lim.lower[elbow], anatomical.limits().lower[elbow]);
  EXPECT_TRUE(std::isfinite(lim.lower[elbow + 2]));
  // WithLimits swaps the box and keeps the geometry.
  const BodyModel none = model.WithLimits(JointLimits{});
  EXPECT_TRUE(none.limits().IsUnbounded());
  BodyData data(model);
  ForwardKinematics(none, none.RestPose(), &data);  // same BodyData layout
}

TEST(JointLimits, BadFilesNameLineAndKey) {
  struct Case {
    const char* file;
    int line;
    const char* field;
    const char* text;
  };
  const Case cases[] = {
      {"body/limits_unknown_param.json", 4, "l_knee_qq", "unknown parameter"},
      {"body/limits_inverted.json", 3, "neck_q0", "lower bound above upper bound"},
      {"body/limits_bad_units.json", 2, "units", "expected \"deg\" or \"rad\""},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.file);
    const std::string path = swarmcap::testing::TestData(c.file);
    try {
      Model(BuiltinSkeleton(), LimitsPreset::kNone, path);
      ADD_FAILURE() << "expected InputError";
    } catch (const InputError& e) {
      EXPECT_EQ(e.where().file, path);
      EXPECT_EQ(e.where().line, c.line) << e.what();
      EXPECT_EQ(e.where().field, c.field);
      EXPECT_NE(std::string(e.what()).find(c.text), std::string::npos) << e.what();
    }
  }
}

TEST(JointLimits, ClampAndContains) {
  JointLimits lim;
  lim.lower[10] = -0.5;
  lim.upper[10] = 0.25;
  Eigen::VectorXd q = Eigen::VectorXd::Zero(45);
  EXPECT_TRUE(lim.Contains(q));
  q[10] = 0.3;
  EXPECT_FALSE(lim.Contains(q));
  lim.Clamp(q);
  EXPECT_EQ(q[10], 0.25);
  q[10] = -4;
  lim.Clamp(q);
  EXPECT_EQ(q[10], -0.5);
  EXPECT_TRUE(lim.Contains(q));
}

}  // namespace
}  // namespace swarmcap
