#include "swarmcap/geometry/epipolar.h"

#include <algorithm>

#include <Eigen/LU>

namespace swarmcap {

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0.0, -v.z(), v.y(),  //
      v.z(), 0.0, -v.x(),   //
      -v.y(), v.x(), 0.0;
  return s;
}

Eigen::Matrix3d EssentialFromPoses(const Eigen::Matrix3d& R_i, const Eigen::Vector3d& t_i,
                                   const Eigen::Matrix3d& R_j, const Eigen::Vector3d& t_j) {
  // x_cam_j = R_ji x_cam_i + t_ji.
  const Eigen::Matrix3d R_ji = R_j * R_i.transpose();
  const Eigen::Vector3d t_ji = t_j - R_ji * t_i;
  return Skew(t_ji) * R_ji;
}

Eigen::Matrix3d FundamentalFromCameras(const Eigen::Matrix3d& K_i, const Eigen::Matrix3d& R_i,
                                       const Eigen::Vector3d& t_i, const Eigen::Matrix3d& K_j,
                                       const Eigen::Matrix3d& R_j, const Eigen::Vector3d& t_j) {
  // Coincident centres (up to rounding) leave no epipolar constraint.
  const Eigen::Vector3d c_i = -R_i.transpose() * t_i;
  const Eigen::Vector3d c_j = -R_j.transpose() * t_j;
  const double scale = std::max({1.0, c_i.norm(), c_j.norm()});
  if ((c_j - c_i).norm() <= 1e-12 * scale) return Eigen::Matrix3d::Zero();
  const Eigen::Matrix3d E = EssentialFromPoses(R_i, t_i, R_j, t_j);
  Eigen::Matrix3d F = K_j.inverse().transpose() * E * K_i.inverse();
  const double norm = F.norm();
  if (norm > 0.0) F /= norm;
  return F;
}

}  // namespace swarmcap
