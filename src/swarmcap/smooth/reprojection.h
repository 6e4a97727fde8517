// The undistorted pinhole projection of a world point and its Jacobian:
// what every gradient method on reprojection residuals needs (the smoother
// here, the tracker's per-frame refinement in track/refine.cc).
#pragma once

#include <Eigen/Core>

#include "swarmcap/camera/camera.h"

namespace swarmcap {

// World point x (metres) -> undistorted pixel *px of projector p (its
// distortion terms ignored, as FrameObservations does), and d px / d x in
// *jac. False (outputs untouched) when x is not in front of the camera
// (z_cam <= kMinDepthM).
inline bool ProjectUndistortedWithJacobian(const CameraProjector& p, const Eigen::Vector3d& x,
                                           Eigen::Vector2d* px, Eigen::Matrix<double, 2, 3>* jac) {
  const double xc = p.r[0] * x.x() + p.r[1] * x.y() + p.r[2] * x.z() + p.t[0];
  const double yc = p.r[3] * x.x() + p.r[4] * x.y() + p.r[5] * x.z() + p.t[1];
  const double zc = p.r[6] * x.x() + p.r[7] * x.y() + p.r[8] * x.z() + p.t[2];
  if (!(zc > kMinDepthM)) return false;
  const double iz = 1.0 / zc;
  (*px) << p.fx * xc * iz + p.skew * yc * iz + p.cx, p.fy * yc * iz + p.cy;
  Eigen::Matrix<double, 2, 3> d_cam;
  d_cam << p.fx * iz, p.skew * iz, -(p.fx * xc + p.skew * yc) * iz * iz, 0.0, p.fy * iz, -p.fy * yc * iz * iz;
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> r(p.r);
  *jac = d_cam * r;
  return true;
}

}  // namespace swarmcap
