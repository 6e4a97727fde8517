// Linear (DLT) triangulation of one point seen in N >= 2 views. Views are
// given as 3x4 projection matrices P = K [R | t] (x_cam = R x_world + t) and
// undistorted pixel coordinates; no dependency on camera/.
#pragma once

#include <span>

#include <Eigen/Core>

namespace swarmcap {

using Matrix34d = Eigen::Matrix<double, 3, 4>;

struct TriangulationResult {
  Eigen::Vector3d point_world = Eigen::Vector3d::Zero();
  // False when fewer than 2 views are given, when the views do not fix the
  // point (rank-deficient system: coincident camera centres, a pixel at the
  // epipole, identical rays) or when the solution is at infinity (parallel
  // rays). point_world is then unspecified (zero or a best guess).
  bool ok = false;
  // Whether the point has positive depth (P x~)_3 > 0 in every view; only
  // meaningful when ok and when each P has the K [R | t] form with K(2,2) > 0.
  bool in_front_of_all = false;
};

// Minimises the algebraic DLT error: for each view the two rows
// u P_3 - P_1 and v P_3 - P_2, each scaled to unit norm, and the null vector
// by SVD. Does not allocate for up to kTriangulateMaxViewsNoAlloc views.
// projections.size() must equal pixels.size() (checked).
inline constexpr int kTriangulateMaxViewsNoAlloc = 32;
TriangulationResult TriangulateDlt(std::span<const Matrix34d> projections,
                                   std::span<const Eigen::Vector2d> pixels);

// The same for two views, through the smallest eigenvector of the 4 x 4
// normal matrix A^T A instead of the SVD of A: the same point up to
// rounding (relative 1e-10 on well-conditioned pairs), several times
// faster; rank-deficient below 1e-6 of the largest singular value
// (TriangulateDlt: 1e-10), since the eigenvalues resolve no finer. For seeding: TriangulateDetections (likelihood/frame_points.h)
// triangulates each epipolar pair match this way only to find the views
// that support it, then the point from all of them by TriangulateDlt.
TriangulationResult TriangulateDltPair(const Matrix34d& p0, const Matrix34d& p1, const Eigen::Vector2d& x0,
                                       const Eigen::Vector2d& x1);

}  // namespace swarmcap
