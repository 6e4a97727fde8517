#include "swarmcap/body/kinematics.h"

#include <cmath>
#include <vector>

#include "swarmcap/body/fast_sincos.h"
#include "swarmcap/geometry/rotation.h"
#include "swarmcap/util/error.h"

namespace swarmcap {
namespace {

// m = m * R_axis(angle), touching the two columns that change.
inline void RotateColumns(Eigen::Matrix3d& m, int axis, double angle) {
  const int j = axis == 2 ? 0 : axis + 1;
  const int k = axis == 0 ? 2 : axis - 1;
  double s, c;
  internal::SinCos(angle, &s, &c);
  const Eigen::Vector3d cj = m.col(j);
  const Eigen::Vector3d ck = m.col(k);
  m.col(j) = c * cj + s * ck;
  m.col(k) = c * ck - s * cj;
}

// Joint k's Euler frame, axes (kAxes: only Jacobians read them) and origin
// from its parent's (already computed).
template <bool kAxes = true>
inline void ComputeJoint(const BodyModel& model, const double* q, int k, BodyData* data) {
  Eigen::Matrix3d& m = data->joint_rotation[k];
  const double* angles;
  if (k == 0) {
    data->joint_origin[0] = Eigen::Vector3d(q[0], q[1], q[2]);
    m.setIdentity();
    angles = q + 3;
  } else {
    const int p = model.parent(k);
    const Eigen::Matrix3d& rp = data->joint_rotation[p];
    data->joint_origin[k] = data->joint_origin[p] + rp * model.euler_offset(k);
    m.noalias() = rp * model.euler_pre(k);
    angles = q + FirstParam(k);
  }
  const std::array<int, 3>& order = model.axis_order(k);
  Eigen::Matrix3d& axes = data->joint_axes[k];
  for (int f = 0; f < 3; ++f) {
    if constexpr (kAxes) axes.col(f) = m.col(order[f]);
    RotateColumns(m, order[f], angles[f]);
  }
}

inline void ComputeMarker(const BodyModel& model, int m, BodyData* data) {
  const int k = model.marker_joint(m);
  data->markers.col(m).noalias() =
      data->joint_rotation[k] * model.euler_marker_point(m) + data->joint_origin[k];
}

template <bool kAxes = true>
void ForwardKinematicsMask(const BodyModel& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                           uint32_t mask, BodyData* data) {
  model.Check(*data);
  SWARMCAP_CHECK(q.size() == kNumBodyParams);
  const double* qd = q.data();
  for (int k = 0; k < kNumModelJoints; ++k) {
    if (mask & (1u << k)) ComputeJoint<kAxes>(model, qd, k, data);
  }
  const int num_markers = model.num_markers();
  for (int m = 0; m < num_markers; ++m) {
    if (mask & (1u << model.marker_joint(m))) ComputeMarker(model, m, data);
  }
}

}  // namespace

void ForwardKinematics(const BodyModel& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                       BodyData* data) {
  model.Check(*data);
  SWARMCAP_CHECK(q.size() == kNumBodyParams);
  const double* qd = q.data();
  for (int k = 0; k < kNumModelJoints; ++k) ComputeJoint(model, qd, k, data);
  const int num_markers = model.num_markers();
  for (int m = 0; m < num_markers; ++m) ComputeMarker(model, m, data);
}

void ForwardKinematicsPartition(const BodyModel& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                                int partition, BodyData* data) {
  SWARMCAP_CHECK(partition >= 0 && partition < static_cast<int>(model.partitions().size()));
  ForwardKinematicsMask(model, q, model.partitions()[partition].moved_joint_mask, data);
}

void ForwardKinematicsChanged(const BodyModel& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                              std::span<const int> changed_params, BodyData* data) {
  uint32_t mask = 0;
  for (int p : changed_params) {
    SWARMCAP_CHECK(p >= 0 && p < kNumBodyParams);
    mask |= model.subtree_mask(model.param_joint(p));
  }
  ForwardKinematicsMask(model, q, mask, data);
}

void ForwardKinematicsJoints(const BodyModel& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                             uint32_t joint_mask, BodyData* data) {
  ForwardKinematicsMask<false>(model, q, joint_mask, data);
}

void PrepareRigidRoot(const BodyModel& model, const BodyData& base, uint32_t chain_mask, RigidRoot* rigid) {
  model.Check(base);
  SWARMCAP_CHECK((chain_mask & 1u) == 0);
  rigid->chain_mask = chain_mask;
  const Eigen::Matrix3d rt = base.joint_rotation[0].transpose();
  const Eigen::Vector3d& o = base.joint_origin[0];
  rigid->num_support = 0;
  for (int k = 1; k < kNumModelJoints; ++k) {
    const int p = model.parent(k);
    if (!(chain_mask & (1u << k)) || p == 0 || (chain_mask & (1u << p))) continue;
    bool listed = false;
    for (int i = 0; i < rigid->num_support; ++i) listed = listed || rigid->support[i] == p;
    if (listed) continue;
    const int i = rigid->num_support++;
    rigid->support[i] = p;
    rigid->support_rotation[i] = rt * base.joint_rotation[p];
    rigid->support_origin[i] = rt * (base.joint_origin[p] - o);
  }
  rigid->num_rigid = 0;
  if (static_cast<int>(rigid->rigid_markers.size()) != model.num_markers()) {
    rigid->rigid_markers.resize(model.num_markers());
    rigid->local.resize(model.num_markers());
  }
  for (int m = 0; m < model.num_markers(); ++m) {
    if (chain_mask & (1u << model.marker_joint(m))) continue;
    const int i = rigid->num_rigid++;
    rigid->rigid_markers[i] = m;
    rigid->local[i] = rt * (base.markers.col(m) - o);
  }
}

void ForwardKinematicsRigidRoot(const BodyModel& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                                const RigidRoot& rigid, BodyData* data) {
  model.Check(*data);
  SWARMCAP_CHECK(q.size() == kNumBodyParams);
  const double* qd = q.data();
  ComputeJoint<false>(model, qd, 0, data);
  const Eigen::Matrix3d& r = data->joint_rotation[0];
  const Eigen::Vector3d& o = data->joint_origin[0];
  for (int i = 0; i < rigid.num_support; ++i) {
    const int k = rigid.support[i];
    data->joint_rotation[k].noalias() = r * rigid.support_rotation[i];
    data->joint_origin[k].noalias() = r * rigid.support_origin[i] + o;
  }
  const uint32_t chain = rigid.chain_mask;
  for (int k = 1; k < kNumModelJoints; ++k) {
    if (chain & (1u << k)) ComputeJoint<false>(model, qd, k, data);
  }
  const int num_markers = model.num_markers();
  for (int m = 0; m < num_markers; ++m) {
    if (chain & (1u << model.marker_joint(m))) ComputeMarker(model, m, data);
  }
  for (int i = 0; i < rigid.num_rigid; ++i) {
    data->markers.col(rigid.rigid_markers[i]).noalias() = r * rigid.local[i] + o;
  }
}

void MarkerJacobian(const BodyModel& model, const BodyData& data, Eigen::MatrixXd* jac) {
  model.Check(data);
  if (jac->rows() != 3 * model.num_markers() || jac->cols() != kNumBodyParams) {
    jac->resize(3 * model.num_markers(), kNumBodyParams);
  }
  jac->setZero();
  for (int m = 0; m < model.num_markers(); ++m) {
    const Eigen::Vector3d x = data.markers.col(m);
    jac->block<3, 3>(3 * m, 0).setIdentity();
    for (int j = model.marker_joint(m); j >= 0; j = model.parent(j)) {
      const Eigen::Vector3d r = x - data.joint_origin[j];
      const int first = j == 0 ? 3 : FirstParam(j);
      for (int f = 0; f < 3; ++f) {
        jac->block<3, 1>(3 * m, first + f) = data.joint_axes[j].col(f).cross(r);
      }
    }
  }
}

Eigen::Matrix3d SourceJointRotation(const BodyModel& model, const BodyData& data, int joint) {
  return data.joint_rotation[joint] * model.euler_post(joint);
}

Eigen::VectorXd ModelPoseFromSourceFrame(const BodyModel& model, const Skeleton& skeleton,
                                         const Eigen::VectorXd& frame) {
  SWARMCAP_CHECK(frame.size() == skeleton.num_channels);
  std::vector<Eigen::Isometry3d> world_from_joint;
  SkeletonForwardKinematics(skeleton, frame, &world_from_joint);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(kNumBodyParams);
  const Eigen::Isometry3d& pelvis = world_from_joint[model.source_joint(0)];
  q.head<3>() = pelvis.translation();
  const Eigen::Matrix3d root = pelvis.linear() * model.root_rest_rotation().transpose();
  MatrixToEuler(root, model.axis_order(0).data(), q.data() + 3);
  for (int k = 1; k < kNumModelJoints; ++k) {
    const SkeletonJoint& j = skeleton.joints[model.source_joint(k)];
    const Eigen::Matrix3d local = JointLocalTransform(j, frame).linear();
    const Eigen::Matrix3d& a = model.euler_frame(k);
    MatrixToEuler(a.transpose() * local * a, model.axis_order(k).data(), q.data() + FirstParam(k));
  }
  return q;
}

}  // namespace swarmcap
