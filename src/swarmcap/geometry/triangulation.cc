#include "swarmcap/geometry/triangulation.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "swarmcap/util/error.h"

namespace swarmcap {
namespace {

// Relative size below which a singular value counts as zero.
constexpr double kRankTolerance = 1e-10;
// TriangulateDltPair's, on singular values from eigenvalues.
constexpr double kPairRankTolerance = 1e-6;

// The point of the homogeneous solution h (ok false at infinity), and
// whether it is in front of every view.
TriangulationResult FromHomogeneous(const Eigen::Vector4d& h, std::span<const Matrix34d> projections) {
  TriangulationResult result;
  if (std::abs(h(3)) <= kRankTolerance * h.head<3>().norm()) return result;
  result.point_world = h.head<3>() / h(3);
  result.ok = result.point_world.allFinite();
  result.in_front_of_all = result.ok;
  for (size_t k = 0; k < projections.size() && result.in_front_of_all; ++k) {
    const double depth = projections[k].row(2).head<3>().dot(result.point_world) + projections[k](2, 3);
    if (!(depth > 0.0)) result.in_front_of_all = false;
  }
  return result;
}

template <typename Matrix>
TriangulationResult Solve(std::span<const Matrix34d> projections,
                          std::span<const Eigen::Vector2d> pixels, Matrix& a) {
  const int n = static_cast<int>(projections.size());
  for (int k = 0; k < n; ++k) {
    const Matrix34d& p = projections[k];
    const Eigen::Vector2d& x = pixels[k];
    a.row(2 * k) = x.x() * p.row(2) - p.row(0);
    a.row(2 * k + 1) = x.y() * p.row(2) - p.row(1);
  }
  for (int r = 0; r < a.rows(); ++r) {
    const double norm = a.row(r).norm();
    if (norm > 0.0) a.row(r) /= norm;
  }
  TriangulationResult result;
  if (!a.allFinite()) return result;
  Eigen::JacobiSVD<Matrix> svd(a, Eigen::ComputeFullV);
  const Eigen::Vector4d s = svd.singularValues();
  // A unique solution needs rank 3: the third singular value must be clearly
  // non-zero (the fourth is ~0 for consistent data).
  if (!(s(0) > 0.0) || s(2) <= kRankTolerance * s(0)) return result;
  return FromHomogeneous(svd.matrixV().col(3), projections);
}

}  // namespace

TriangulationResult TriangulateDltPair(const Matrix34d& p0, const Matrix34d& p1, const Eigen::Vector2d& x0,
                                       const Eigen::Vector2d& x1) {
  Eigen::Matrix4d a;
  a.row(0) = x0.x() * p0.row(2) - p0.row(0);
  a.row(1) = x0.y() * p0.row(2) - p0.row(1);
  a.row(2) = x1.x() * p1.row(2) - p1.row(0);
  a.row(3) = x1.y() * p1.row(2) - p1.row(1);
  for (int r = 0; r < 4; ++r) {
    const double norm = a.row(r).norm();
    if (norm > 0.0) a.row(r) /= norm;
  }
  if (!a.allFinite()) return {};
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(a.transpose() * a);
  if (eig.info() != Eigen::Success) return {};
  // Ascending eigenvalues: the squared singular values of A.
  const Eigen::Vector4d l = eig.eigenvalues();
  const double s0 = std::sqrt(std::max(l(3), 0.0)), s2 = std::sqrt(std::max(l(1), 0.0));
  // The eigenvalues resolve the singular values only to sqrt(epsilon) of
  // the largest: a rank-2 system (one ray) reads up to ~1e-8 there.
  if (!(s0 > 0.0) || s2 <= kPairRankTolerance * s0) return {};
  const Matrix34d p[2] = {p0, p1};
  return FromHomogeneous(eig.eigenvectors().col(0), p);
}

TriangulationResult TriangulateDlt(std::span<const Matrix34d> projections,
                                   std::span<const Eigen::Vector2d> pixels) {
  SWARMCAP_CHECK_MSG(projections.size() == pixels.size(),
                     "TriangulateDlt: one pixel per projection matrix");
  const int n = static_cast<int>(projections.size());
  if (n < 2) return {};
  if (n <= kTriangulateMaxViewsNoAlloc) {
    Eigen::Matrix<double, Eigen::Dynamic, 4, 0, 2 * kTriangulateMaxViewsNoAlloc, 4> a(2 * n, 4);
    return Solve(projections, pixels, a);
  }
  Eigen::Matrix<double, Eigen::Dynamic, 4> a(2 * n, 4);
  return Solve(projections, pixels, a);
}

}  // namespace swarmcap
