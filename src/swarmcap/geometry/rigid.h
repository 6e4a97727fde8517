// Rigid alignment of point sets.
#pragma once

#include <Eigen/Core>

namespace swarmcap {

// The rotation R and translation t minimising sum_k |R src_k + t - dst_k|^2
// (Kabsch; a proper rotation, never a reflection). src and dst have the same
// number of columns (at least 3 for a unique answer).
void RigidAlign(const Eigen::Matrix3Xd& src, const Eigen::Matrix3Xd& dst, Eigen::Matrix3d* r, Eigen::Vector3d* t);

}  // namespace swarmcap
