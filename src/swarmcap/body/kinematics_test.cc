#include "swarmcap/body/kinematics.h"

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <random>

#include <gtest/gtest.h>

#include "swarmcap/body/body_test_util.h"
#include "swarmcap/body/builtin_skeleton.h"
#include "swarmcap/geometry/rotation.h"

#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

// Counts heap allocations, to show that the kinematics do not allocate.
namespace {
std::atomic<long> g_allocations{0};
}  // namespace
void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace swarmcap {
namespace {

BodyModel MakeModel(const Skeleton& s) {
  BodyModelOptions o;
  o.lock_rule = LockRule::kRest;
  return BodyModel::Build(s, MapSkeleton(s), o);
}

// A model with non-trivial locks: clip-mean over a random clip, so that
// every fixed rotation and marker point is generic.
BodyModel MakeGenericModel(const Skeleton& s, std::mt19937* rng) {
  std::set<std::string> all;
  for (const auto& j : s.joints) all.insert(j.name);
  Motion motion;
  motion.values.resize(4, s.num_channels);
  for (int f = 0; f < 4; ++f) motion.values.row(f) = testing::RandomFrame(s, all, rng, 0.4).transpose();
  return BodyModel::Build(s, MapSkeleton(s), {}, &motion);
}

Eigen::VectorXd RandomPose(std::mt19937* rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd q(kNumBodyParams);
  for (int i = 0; i < kNumBodyParams; ++i) q[i] = (i < 3 ? 1.0 : 1.5) * u(*rng);
  return q;
}

void ExpectSameData(const BodyData& a, const BodyData& b, double tol) {
  for (int k = 0; k < kNumModelJoints; ++k) {
    EXPECT_LE((a.joint_rotation[k] - b.joint_rotation[k]).cwiseAbs().maxCoeff(), tol) << k;
    EXPECT_LE((a.joint_origin[k] - b.joint_origin[k]).cwiseAbs().maxCoeff(), tol) << k;
    EXPECT_LE((a.joint_axes[k] - b.joint_axes[k]).cwiseAbs().maxCoeff(), tol) << k;
  }
  EXPECT_LE((a.markers - b.markers).cwiseAbs().maxCoeff(), tol);
}

TEST(Kinematics, PartitionFkEqualsFullFk) {
  std::mt19937 rng(3);
  for (const Skeleton& s : {BuiltinSkeleton(), testing::AsfLikeSkeleton()}) {
    const BodyModel model = MakeGenericModel(s, &rng);
    BodyData full(model), partial(model);
    for (int trial = 0; trial < 10; ++trial) {
      Eigen::VectorXd q = RandomPose(&rng);
      ForwardKinematics(model, q, &partial);
      for (int p = 0; p < kNumPartitions; ++p) {
        const Eigen::VectorXd other = RandomPose(&rng);
        for (int i : model.partitions()[p].params) q[i] = other[i];
        ForwardKinematicsPartition(model, q, p, &partial);
        ForwardKinematics(model, q, &full);
        ExpectSameData(partial, full, 0.0);
      }
    }
    // And the partial pass really skips the rest: a stale joint stays stale.
    Eigen::VectorXd q = RandomPose(&rng);
    ForwardKinematics(model, q, &partial);
    const Eigen::Vector3d knee = partial.joint_origin[kLKneeJoint];
    q[FirstParam(kLHipJoint)] += 0.3;
    ForwardKinematicsPartition(model, q, model.PartitionIndex("right_arm"), &partial);
    EXPECT_EQ(partial.joint_origin[kLKneeJoint], knee);
    ForwardKinematicsPartition(model, q, model.PartitionIndex("left_leg"), &partial);
    EXPECT_NE(partial.joint_origin[kLKneeJoint], knee);
  }
}

TEST(Kinematics, ChangedParamsFkEqualsFullFk) {
  std::mt19937 rng(8);
  const BodyModel model = MakeGenericModel(testing::AsfLikeSkeleton(), &rng);
  BodyData full(model), partial(model);
  std::uniform_int_distribution<int> pick(0, kNumBodyParams - 1);
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::VectorXd q = RandomPose(&rng);
    ForwardKinematics(model, q, &partial);
    const int changed[2] = {pick(rng), pick(rng)};
    for (int p : changed) q[p] += 0.25;
    ForwardKinematicsChanged(model, q, changed, &partial);
    ForwardKinematics(model, q, &full);
    ExpectSameData(partial, full, 0.0);
  }
}

// The stage-local hot paths: ForwardKinematicsJoints gives exactly the
// markers of ForwardKinematicsChanged; ForwardKinematicsRigidRoot those of
// a full pass up to rounding, for the root alone and with each partition.
TEST(Kinematics, RigidRootAndJointsMatchFullFk) {
  std::mt19937 rng(5);
  const BodyModel model = MakeGenericModel(testing::AsfLikeSkeleton(), &rng);
  BodyData base(model), work(model), full(model);
  std::normal_distribution<double> normal(0.0, 0.2);
  for (const BodyPartition& part : model.partitions()) {
    uint32_t chain = 0;
    for (int j : part.joints) {
      if (j != 0) chain |= model.subtree_mask(j);
    }
    for (int trial = 0; trial < 10; ++trial) {
      const Eigen::VectorXd q0 = RandomPose(&rng);
      ForwardKinematics(model, q0, &base);
      RigidRoot rigid;
      PrepareRigidRoot(model, base, chain, &rigid);
      Eigen::VectorXd q = q0;
      for (int p = 0; p < 6; ++p) q[p] += normal(rng);
      for (int p : part.params) q[p] += normal(rng);
      work = base;
      ForwardKinematicsRigidRoot(model, q, rigid, &work);
      ForwardKinematics(model, q, &full);
      EXPECT_LE((work.markers - full.markers).cwiseAbs().maxCoeff(), 1e-13) << part.name;
      // Without the root: the partition's joints, bit for bit.
      Eigen::VectorXd ql = q0;
      for (int p : part.params) ql[p] += 0.1;
      if (part.name == "torso") continue;
      BodyData changed(model);
      changed = base;
      work = base;
      ForwardKinematicsChanged(model, ql, part.params, &changed);
      ForwardKinematicsJoints(model, ql, part.moved_joint_mask, &work);
      EXPECT_EQ(work.markers, changed.markers) << part.name;
    }
  }
}

TEST(Kinematics, JacobianMatchesCentralDifferences) {
  std::mt19937 rng(11);
  for (const Skeleton& s : {BuiltinSkeleton(), testing::AsfLikeSkeleton(), testing::MrlLikeSkeleton()}) {
    SCOPED_TRACE(s.name);
    const BodyModel model = MakeGenericModel(s, &rng);
    BodyData data(model), plus(model), minus(model);
    Eigen::MatrixXd jac;
    for (int trial = 0; trial < 10; ++trial) {
      const Eigen::VectorXd q = RandomPose(&rng);
      ForwardKinematics(model, q, &data);
      MarkerJacobian(model, data, &jac);
      ASSERT_EQ(jac.rows(), 57);
      ASSERT_EQ(jac.cols(), 45);
      const double h = 1e-6;
      Eigen::MatrixXd numeric(57, 45);
      for (int i = 0; i < kNumBodyParams; ++i) {
        Eigen::VectorXd qp = q, qm = q;
        qp[i] += h;
        qm[i] -= h;
        ForwardKinematics(model, qp, &plus);
        ForwardKinematics(model, qm, &minus);
        const Eigen::Matrix<double, 3, kNumMarkers> d = (plus.markers - minus.markers) / (2 * h);
        numeric.col(i) = Eigen::Map<const Eigen::VectorXd>(d.data(), 57);
      }
      EXPECT_LT((jac - numeric).cwiseAbs().maxCoeff(), 1e-6);
      // Structure: a marker does not depend on another limb's parameters.
      EXPECT_TRUE((jac.block<3, 9>(3 * kLHand, FirstParam(kRShoulderJoint)).isZero(0.0)));
      EXPECT_TRUE((jac.block<3, 3>(3 * kNeck, FirstParam(kNeckJoint)).isZero(0.0)));
      EXPECT_FALSE((jac.block<3, 3>(3 * kHeadTop, FirstParam(kNeckJoint)).isZero(1e-3)));
    }
  }
}

TEST(Kinematics, DoesNotAllocate) {
  std::mt19937 rng(1);
  const BodyModel model = MakeGenericModel(testing::AsfLikeSkeleton(), &rng);
  BodyData data(model);
  const Eigen::VectorXd q = RandomPose(&rng);
  Eigen::MatrixXd jac(57, 45);
  const int changed[1] = {20};
  const long before = g_allocations.load();
  for (int i = 0; i < 10; ++i) {
    ForwardKinematics(model, q, &data);
    ForwardKinematicsPartition(model, q, 3, &data);
    ForwardKinematicsChanged(model, q, changed, &data);
    MarkerJacobian(model, data, &jac);
  }
  EXPECT_EQ(g_allocations.load(), before);
  // The counter works.
  { auto v = std::make_unique<std::vector<int>>(3); }
  EXPECT_GT(g_allocations.load(), before);
}

// (The speed of the full forward kinematics is bench/: BM_ForwardKinematicsFull.)

TEST(Kinematics, ModelPoseFromSourceFrameRoundTripsCanonicalAngles) {
  // q -> source frame (model joints only) -> q, for q with every middle
  // Euler angle inside +-90 degrees (where the decomposition is unique).
  std::mt19937 rng(4);
  const Skeleton s = testing::AsfLikeSkeleton();
  const BodyModel model = MakeModel(s);
  for (int trial = 0; trial < 10; ++trial) {
    Eigen::VectorXd q = RandomPose(&rng);
    for (int k = 0; k < kNumModelJoints; ++k) q[(k == 0 ? 3 : FirstParam(k)) + 1] *= 0.9;
    // The source frame holding the same rotations: channels are an Euler
    // decomposition of A R A^T in the joint's own channel order.
    Eigen::VectorXd frame = Eigen::VectorXd::Zero(s.num_channels);
    for (int k = 0; k < kNumModelJoints; ++k) {
      const SkeletonJoint& j = s.joints[model.source_joint(k)];
      const int* order = model.axis_order(k).data();
      const double* a = q.data() + (k == 0 ? 3 : FirstParam(k));
      Eigen::Matrix3d local = EulerToMatrix(order, a);
      if (k > 0) local = j.axis * local * j.axis.transpose();
      // root: world rotation (root_rest = I for the source root).
      int channel_order[3];
      for (int i = 0; i < 3; ++i) channel_order[i] = ChannelAxis(j.channels[j.rotation_order[i]]);
      double c[3];
      MatrixToEuler(j.axis.transpose() * local * j.axis, channel_order, c);
      for (int i = 0; i < 3; ++i) frame[j.first_channel + j.rotation_order[i]] = c[i];
      if (k == 0) {
        for (size_t ch = 0; ch < j.channels.size(); ++ch) {
          if (!IsRotation(j.channels[ch])) frame[j.first_channel + static_cast<int>(ch)] = q[ChannelAxis(j.channels[ch])];
        }
      }
    }
    const Eigen::VectorXd back = ModelPoseFromSourceFrame(model, s, frame);
    EXPECT_LT((back - q).cwiseAbs().maxCoeff(), 1e-9);
  }
}

}  // namespace
}  // namespace swarmcap
