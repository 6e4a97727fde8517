// Kinematics of the 45-parameter body model: free functions over an
// immutable BodyModel and a per-thread BodyData, as in pinocchio. None of
// them allocates (MarkerJacobian only sizes its output on first use).
#pragma once

#include <span>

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

// d markers / d q at the pose of the last forward pass (3 kNumMarkers x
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
