// Kinematics of the 45-parameter body model: free functions over an
// immutable BodyModel and a per-thread BodyData, as in pinocchio. None of
// them allocates (MarkerJacobian only sizes its output on first use).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "swarmcap/body/body_model.h"
#include "swarmcap/body/skeleton.h"

namespace swarmcap {

// Full forward kinematics: every joint frame, Euler axis and marker of
// pose q (kNumBodyParams values, see body_model.h) into *data.
void ForwardKinematics(const BodyModel& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                       BodyData* data);

// Recomputes only what the partition's parameters move (its joints, their
// model descendants and the markers they carry). *data must hold a full FK
// of a pose that differs from q only in that partition's parameters; the
// result then equals ForwardKinematics(q).
void ForwardKinematicsPartition(const BodyModel& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                                int partition, BodyData* data);

// The same for any set of changed parameter indices.
void ForwardKinematicsChanged(const BodyModel& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                              std::span<const int> changed_params, BodyData* data);

// The hot path of stage-local evaluation: recomputes the joints of
// `joint_mask` (a model joint's bit set means it and, when the mask comes
// from BodyModel::subtree_mask, its descendants) and the markers they
// carry, as ForwardKinematicsChanged, but leaves joint_axes as they were
// (only Jacobians read them).
void ForwardKinematicsJoints(const BodyModel& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                             uint32_t joint_mask, BodyData* data);

// A change of the root's six parameters is a rigid motion of everything
// the other changed parameters do not move (issue 13): for a stage that
// searches the root and `chain_mask`'s joints (a union of subtree masks
// without the root), the markers off the chain are kept in the root's
// frame of a base pose, and moved with the root instead of by FK.
struct RigidRoot {
  uint32_t chain_mask = 0;
  // Joints off the chain whose frames the chain hangs from (other than
  // the root), in the root's frame.
  int num_support = 0;
  std::array<int, kNumModelJoints> support{};
  std::array<Eigen::Matrix3d, kNumModelJoints> support_rotation;
  std::array<Eigen::Vector3d, kNumModelJoints> support_origin;
  // The markers off the chain, in the root's frame.
  // (Sized to the model's markers by the first PrepareRigidRoot.)
  int num_rigid = 0;
  std::vector<int> rigid_markers;
  std::vector<Eigen::Vector3d> local;
};
// Fills *rigid from a full FK of the base pose.
void PrepareRigidRoot(const BodyModel& model, const BodyData& base, uint32_t chain_mask, RigidRoot* rigid);
// Every marker of q, which differs from the base pose of PrepareRigidRoot
// only in the root and the chain's parameters: the root and the chain by
// FK, the other markers by the root's motion. Equal to ForwardKinematics'
// markers up to rounding (~1e-16 m), not bit for bit. The frames of joints
// off the chain (except the root and the support) and every joint_axes are
// left as they were.
void ForwardKinematicsRigidRoot(const BodyModel& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                                const RigidRoot& rigid, BodyData* data);

// d markers / d q at the pose of the last forward pass (3 num_markers() x
// kNumBodyParams; rows 3m..3m+2 are marker m's x, y, z). Analytic: each
// Euler factor contributes axis x (marker - joint origin). *jac is resized
// when its size differs.
void MarkerJacobian(const BodyModel& model, const BodyData& data, Eigen::MatrixXd* jac);

// The world rotation of a model joint's source joint frame after a forward
// pass (BodyData::joint_rotation is the Euler frame).
Eigen::Matrix3d SourceJointRotation(const BodyModel& model, const BodyData& data, int joint);

// The model pose closest to one frame of the source skeleton it was built
// from: the root takes the pelvis's world pose and each model joint its
// source joint's local rotation (Euler angles of A^T L A). Exact (the
// model's markers equal the source markers) when the frame's locked joints
// are at their locked values.
Eigen::VectorXd ModelPoseFromSourceFrame(const BodyModel& model, const Skeleton& skeleton,
                                         const Eigen::VectorXd& frame);

}  // namespace swarmcap
