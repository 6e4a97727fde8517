// The pinhole camera with OpenCV's 5-coefficient distortion, as a plain
// struct (colmap style), plus an allocation-free projector for hot loops.
//
// Conventions: world in metres, x_cam = R x_world + t (cam_from_world), the
// camera looks along +z_cam with x_cam to the right and y_cam down in the
// image. Pixel coordinates follow OpenCV: (0, 0) is the centre of the
// top-left pixel, u to the right, v down.
//
// Projection (exactly cv::projectPoints with 5 coefficients, plus the skew
// term K(0,1) that OpenCV ignores; it is 0 in every format we read):
//   (x, y) = (X_c / Z_c, Y_c / Z_c),  r2 = x^2 + y^2
//   radial = 1 + k1 r2 + k2 r2^2 + k3 r2^3
//   x' = x radial + 2 p1 x y + p2 (r2 + 2 x^2)
//   y' = y radial + p1 (r2 + 2 y^2) + 2 p2 x y
//   u = fx x' + s y' + cx,  v = fy y' + cy
#pragma once

#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "swarmcap/geometry/triangulation.h"

namespace swarmcap {

// k1, k2, p1, p2, k3 (OpenCV's order).
using Distortion = Eigen::Matrix<double, 5, 1>;

// Points closer to the image plane than this (metres, along z_cam) do not
// project.
inline constexpr double kMinDepthM = 1e-9;

// OpenCV's distortion of normalized image coordinates (z = 1 plane).
inline Eigen::Vector2d DistortNormalized(const Distortion& d, const Eigen::Vector2d& xn) {
  const double x = xn.x(), y = xn.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
  const double xy2 = 2.0 * x * y;
  return {x * radial + d[2] * xy2 + d[3] * (r2 + 2.0 * x * x),
          y * radial + d[2] * (r2 + 2.0 * y * y) + d[3] * xy2};
}

// The inverse of DistortNormalized by Newton's method with backtracking,
// started at the distorted point; converges to ~1e-15 for the distortion of
// real lenses (the image of the undistorted point is within 1e-9 px).
// Where the distortion is not invertible (strong barrel distortion folding
// over, far outside the image) it returns the best point found.
Eigen::Vector2d UndistortNormalized(const Distortion& d, const Eigen::Vector2d& xd);

struct Camera {
  std::string name;
  int width = 0;   // pixels
  int height = 0;  // pixels
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  Distortion dist = Distortion::Zero();
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // cam_from_world rotation
  Eigen::Vector3d t = Eigen::Vector3d::Zero();      // cam_from_world translation, metres

  Eigen::Isometry3d CamFromWorld() const;
  // The camera centre in world coordinates: -R^T t.
  Eigen::Vector3d Center() const { return -R.transpose() * t; }
  // The optical axis (+z_cam) in world coordinates.
  Eigen::Vector3d ViewDirection() const { return R.row(2).transpose(); }
  // P = K [R | t], for undistorted pixels.
  Matrix34d ProjectionMatrix() const;
  bool HasDistortion() const { return !(dist.array() == 0.0).all(); }

  // World point -> distorted pixel. False (px untouched) when the point is
  // not in front of the camera (z_cam <= kMinDepthM).
  inline bool Project(const Eigen::Vector3d& x_world, Eigen::Vector2d* px) const;
  // World point -> pixel of the ideal (distortion-free) pinhole with the
  // same K. False behind the camera.
  inline bool ProjectUndistorted(const Eigen::Vector3d& x_world, Eigen::Vector2d* px) const;
  // Distorted pixel -> pixel of the ideal pinhole with the same K (like
  // cv::undistortPoints with P = K), iteratively.
  Eigen::Vector2d Undistort(const Eigen::Vector2d& px) const;
  // Ideal-pinhole pixel -> distorted pixel (the inverse of Undistort).
  Eigen::Vector2d Distort(const Eigen::Vector2d& px_undistorted) const;

  // Inside the rectangle [margin, width - margin] x [margin, height - margin].
  bool InImage(const Eigen::Vector2d& px, double margin_px = 0.0) const {
    return px.x() >= margin_px && px.x() <= width - margin_px && px.y() >= margin_px &&
           px.y() <= height - margin_px;
  }

  // Finite values, width and height > 0, K upper triangular with fx, fy > 0
  // and K(2,2) = 1, R orthonormal (|R^T R - I| <= kRotationTolerance
  // elementwise) with det +1. On failure fills *error (if given) and *field
  // (if given; "width", "height", "K", "dist", "R" or "t").
  bool IsValid(std::string* error, std::string* field = nullptr) const;

  static constexpr double kRotationTolerance = 1e-6;
};

// A compact, trivially copyable copy of a camera's projection parameters for
// hot loops (no allocation, no string, 22 doubles).
struct CameraProjector {
  double r[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};  // row-major R
  double t[3] = {0, 0, 0};
  double fx = 1, skew = 0, cx = 0, fy = 1, cy = 0;
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;
  bool distorted = false;

  CameraProjector() = default;
  explicit CameraProjector(const Camera& camera);

  // World point -> distorted pixel; false behind the camera.
  inline bool Project(double x, double y, double z, double* u, double* v) const;
  inline bool Project(const Eigen::Vector3d& x_world, Eigen::Vector2d* px) const {
    return Project(x_world.x(), x_world.y(), x_world.z(), &px->x(), &px->y());
  }
};

// ---- implementation of the inline functions ----

inline bool CameraProjector::Project(double x, double y, double z, double* u, double* v) const {
  const double zc = r[6] * x + r[7] * y + r[8] * z + t[2];
  if (!(zc > kMinDepthM)) return false;
  const double inv_z = 1.0 / zc;
  double xn = (r[0] * x + r[1] * y + r[2] * z + t[0]) * inv_z;
  double yn = (r[3] * x + r[4] * y + r[5] * z + t[1]) * inv_z;
  if (distorted) {
    const double r2 = xn * xn + yn * yn;
    const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
    const double xy2 = 2.0 * xn * yn;
    const double xd = xn * radial + p1 * xy2 + p2 * (r2 + 2.0 * xn * xn);
    const double yd = yn * radial + p1 * (r2 + 2.0 * yn * yn) + p2 * xy2;
    xn = xd;
    yn = yd;
  }
  *u = fx * xn + skew * yn + cx;
  *v = fy * yn + cy;
  return true;
}

inline bool Camera::ProjectUndistorted(const Eigen::Vector3d& x_world, Eigen::Vector2d* px) const {
  const Eigen::Vector3d xc = R * x_world + t;
  if (!(xc.z() > kMinDepthM)) return false;
  const Eigen::Vector2d xn = xc.head<2>() / xc.z();
  *px = {K(0, 0) * xn.x() + K(0, 1) * xn.y() + K(0, 2), K(1, 1) * xn.y() + K(1, 2)};
  return true;
}

inline bool Camera::Project(const Eigen::Vector3d& x_world, Eigen::Vector2d* px) const {
  const Eigen::Vector3d xc = R * x_world + t;
  if (!(xc.z() > kMinDepthM)) return false;
  const Eigen::Vector2d xd = DistortNormalized(dist, xc.head<2>() / xc.z());
  *px = {K(0, 0) * xd.x() + K(0, 1) * xd.y() + K(0, 2), K(1, 1) * xd.y() + K(1, 2)};
  return true;
}

// The fundamental matrix F_ij (x~_j^T F_ij x~_i = 0) between the
// undistorted pixels of camera i and camera j; see geometry/epipolar.h.
Eigen::Matrix3d FundamentalMatrix(const Camera& camera_i, const Camera& camera_j);

// A camera-frame basis looking from `centre` towards `target`, with the
// image's down direction as close to -up_world as possible: the rows of the
// returned cam_from_world rotation are x_cam, y_cam, z_cam in world
// coordinates. `target` must differ from `centre` and the view direction
// must not be parallel to `up_world` (checked).
Eigen::Matrix3d LookAtRotation(const Eigen::Vector3d& centre, const Eigen::Vector3d& target,
                               const Eigen::Vector3d& up_world = Eigen::Vector3d::UnitY());

}  // namespace swarmcap
