#include "swarmcap/camera/camera.h"

#include <cmath>

#include <Eigen/LU>

#include "swarmcap/geometry/epipolar.h"
#include "swarmcap/util/error.h"

namespace swarmcap {

Eigen::Vector2d UndistortNormalized(const Distortion& d, const Eigen::Vector2d& xd) {
  if ((d.array() == 0.0).all()) return xd;
  Eigen::Vector2d x = xd;
  Eigen::Vector2d residual = DistortNormalized(d, x) - xd;
  double cost = residual.squaredNorm();
  constexpr int kMaxIterations = 100;
  constexpr double kTolerance = 1e-30;  // squared, normalized coordinates
  for (int it = 0; it < kMaxIterations && cost > kTolerance; ++it) {
    const double r2 = x.squaredNorm();
    const double radial = 1.0 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
    const double dradial = d[0] + r2 * (2.0 * d[1] + 3.0 * r2 * d[4]);
    const double px = x.x(), py = x.y();
    Eigen::Matrix2d j;
    j(0, 0) = radial + 2.0 * px * px * dradial + 2.0 * d[2] * py + 6.0 * d[3] * px;
    j(0, 1) = 2.0 * px * py * dradial + 2.0 * d[2] * px + 2.0 * d[3] * py;
    j(1, 0) = j(0, 1);
    j(1, 1) = radial + 2.0 * py * py * dradial + 6.0 * d[2] * py + 2.0 * d[3] * px;
    const double det = j.determinant();
    if (!std::isfinite(det) || std::abs(det) < 1e-300) break;
    const Eigen::Vector2d step = j.inverse() * residual;
    // Backtrack until the residual decreases.
    double scale = 1.0;
    bool improved = false;
    for (int k = 0; k < 30; ++k, scale *= 0.5) {
      const Eigen::Vector2d candidate = x - scale * step;
      const Eigen::Vector2d r = DistortNormalized(d, candidate) - xd;
      const double c = r.squaredNorm();
      if (std::isfinite(c) && c < cost) {
        x = candidate;
        residual = r;
        cost = c;
        improved = true;
        break;
      }
    }
    if (!improved) break;
  }
  return x;
}

Eigen::Isometry3d Camera::CamFromWorld() const {
  Eigen::Isometry3d cam_from_world = Eigen::Isometry3d::Identity();
  cam_from_world.linear() = R;
  cam_from_world.translation() = t;
  return cam_from_world;
}

Matrix34d Camera::ProjectionMatrix() const {
  Matrix34d rt;
  rt << R, t;
  return K * rt;
}

Eigen::Vector2d Camera::Undistort(const Eigen::Vector2d& px) const {
  if (!HasDistortion()) return px;
  const double yd = (px.y() - K(1, 2)) / K(1, 1);
  const double xd = (px.x() - K(0, 2) - K(0, 1) * yd) / K(0, 0);
  const Eigen::Vector2d x = UndistortNormalized(dist, {xd, yd});
  return {K(0, 0) * x.x() + K(0, 1) * x.y() + K(0, 2), K(1, 1) * x.y() + K(1, 2)};
}

Eigen::Vector2d Camera::Distort(const Eigen::Vector2d& px) const {
  if (!HasDistortion()) return px;
  const double y = (px.y() - K(1, 2)) / K(1, 1);
  const double x = (px.x() - K(0, 2) - K(0, 1) * y) / K(0, 0);
  const Eigen::Vector2d xd = DistortNormalized(dist, {x, y});
  return {K(0, 0) * xd.x() + K(0, 1) * xd.y() + K(0, 2), K(1, 1) * xd.y() + K(1, 2)};
}

bool Camera::IsValid(std::string* error, std::string* field) const {
  auto fail = [&](const char* f, const std::string& message) {
    if (error) *error = std::string(f) + ": " + message;
    if (field) *field = f;
    return false;
  };
  if (width <= 0) return fail("width", "must be > 0, got " + std::to_string(width));
  if (height <= 0) return fail("height", "must be > 0, got " + std::to_string(height));
  if (!K.allFinite()) return fail("K", "has a non-finite value");
  if (K(1, 0) != 0.0 || K(2, 0) != 0.0 || K(2, 1) != 0.0 || K(2, 2) != 1.0) {
    return fail("K", "must be [fx s cx; 0 fy cy; 0 0 1]");
  }
  if (!(K(0, 0) > 0.0) || !(K(1, 1) > 0.0)) return fail("K", "focal lengths must be > 0");
  if (!dist.allFinite()) return fail("dist", "has a non-finite value");
  if (!R.allFinite()) return fail("R", "has a non-finite value");
  const double off = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (off > kRotationTolerance) {
    return fail("R", "is not orthonormal (|R^T R - I| = " + std::to_string(off) + ")");
  }
  if (R.determinant() < 0.0) return fail("R", "has determinant -1 (a reflection)");
  if (!t.allFinite()) return fail("t", "has a non-finite value");
  return true;
}

CameraProjector::CameraProjector(const Camera& camera) {
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r[3 * i + j] = camera.R(i, j);
    t[i] = camera.t(i);
  }
  fx = camera.K(0, 0);
  skew = camera.K(0, 1);
  cx = camera.K(0, 2);
  fy = camera.K(1, 1);
  cy = camera.K(1, 2);
  k1 = camera.dist[0];
  k2 = camera.dist[1];
  p1 = camera.dist[2];
  p2 = camera.dist[3];
  k3 = camera.dist[4];
  distorted = camera.HasDistortion();
}

Eigen::Matrix3d FundamentalMatrix(const Camera& camera_i, const Camera& camera_j) {
  return FundamentalFromCameras(camera_i.K, camera_i.R, camera_i.t, camera_j.K, camera_j.R,
                                camera_j.t);
}

Eigen::Matrix3d LookAtRotation(const Eigen::Vector3d& centre, const Eigen::Vector3d& target,
                               const Eigen::Vector3d& up_world) {
  const Eigen::Vector3d forward = target - centre;
  SWARMCAP_CHECK_MSG(forward.norm() > 0.0, "LookAtRotation: target equals centre");
  const Eigen::Vector3d z = forward.normalized();
  const Eigen::Vector3d x_raw = (-up_world).cross(z);
  SWARMCAP_CHECK_MSG(x_raw.norm() > 1e-12 * up_world.norm(),
                     "LookAtRotation: view direction parallel to up");
  const Eigen::Vector3d x = x_raw.normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d r;
  r.row(0) = x;
  r.row(1) = y;
  r.row(2) = z;
  return r;
}

}  // namespace swarmcap
