// Epipolar geometry between two pinhole cameras, on undistorted pixel
// coordinates. Cameras are given as matrices (no dependency on camera/):
// K (3x3 intrinsics) and the pose x_cam = R x_world + t (cam_from_world).
//
// F_ij maps a pixel x_i of camera i to its epipolar line l_j = F_ij x~_i in
// camera j, so that x~_j^T F_ij x~_i = 0 (x~ = [x, y, 1]). F_ji = F_ij^T.
#pragma once

#include <cmath>
#include <limits>

#include <Eigen/Core>

namespace swarmcap {

// [v]_x, so that Skew(a) * b = a.cross(b).
Eigen::Matrix3d Skew(const Eigen::Vector3d& v);

// The essential matrix E_ij (x_cam_j^T E_ij x_cam_i = 0, normalized camera
// coordinates) from the two cam_from_world poses.
Eigen::Matrix3d EssentialFromPoses(const Eigen::Matrix3d& R_i, const Eigen::Vector3d& t_i,
                                   const Eigen::Matrix3d& R_j, const Eigen::Vector3d& t_j);

// The fundamental matrix F_ij = K_j^-T E_ij K_i^-1, scaled to unit Frobenius
// norm (the scale of F is arbitrary; the distances below do not depend on
// it). Zero when the two camera centres coincide to 1e-12 relative (no epipolar
// geometry).
Eigen::Matrix3d FundamentalFromCameras(const Eigen::Matrix3d& K_i, const Eigen::Matrix3d& R_i,
                                       const Eigen::Vector3d& t_i, const Eigen::Matrix3d& K_j,
                                       const Eigen::Matrix3d& R_j, const Eigen::Vector3d& t_j);

// Distance in pixels from pixel x to the line l (l . [x, y, 1] = 0):
// |l . x~| / sqrt(l1^2 + l2^2). A degenerate line (l1 = l2 = 0, e.g. the
// epipolar line of an epipole) gives 0 when l3 = 0 too, else +infinity.
inline double PointLineDistance(const Eigen::Vector3d& l, const Eigen::Vector2d& x) {
  const double num = l.x() * x.x() + l.y() * x.y() + l.z();
  const double n2 = l.x() * l.x() + l.y() * l.y();
  if (n2 <= 0.0) return num == 0.0 ? 0.0 : std::numeric_limits<double>::infinity();
  return std::abs(num) / std::sqrt(n2);
}

// The symmetric epipolar distance in pixels between pixel a in camera i and
// pixel b in camera j: sqrt(d(F_ij a, b)^2 + d(F_ji b, a)^2) with
// F_ji = F_ij^T. 0 for a noise-free correspondence.
inline double SymmetricEpipolarDistance(const Eigen::Matrix3d& F_ij, const Eigen::Vector2d& a_i,
                                        const Eigen::Vector2d& b_j) {
  const Eigen::Vector3d a(a_i.x(), a_i.y(), 1.0);
  const Eigen::Vector3d b(b_j.x(), b_j.y(), 1.0);
  const double d_j = PointLineDistance(F_ij * a, b_j);
  const double d_i = PointLineDistance(F_ij.transpose() * b, a_i);
  return std::sqrt(d_j * d_j + d_i * d_i);
}

}  // namespace swarmcap
