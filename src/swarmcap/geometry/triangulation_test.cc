#include "swarmcap/geometry/triangulation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include <Eigen/Geometry>

namespace swarmcap {
namespace {

// A camera on a ring of radius 4 m around (0, 1, 0), Y up, looking inwards.
Matrix34d RingCamera(int k, int n, double f) {
  const double a = 2.0 * 3.14159265358979 * k / n;
  const Eigen::Vector3d centre(4.0 * std::cos(a), 1.5 + 0.1 * k, 4.0 * std::sin(a));
  const Eigen::Vector3d z = (Eigen::Vector3d(0, 1, 0) - centre).normalized();
  const Eigen::Vector3d x = Eigen::Vector3d(0, -1, 0).cross(z).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R;
  R.row(0) = x;
  R.row(1) = y;
  R.row(2) = z;
  Eigen::Matrix3d K;
  K << f, 0, 352, 0, f, 288, 0, 0, 1;
  Matrix34d rt;
  rt << R, -R * centre;
  return K * rt;
}

Eigen::Vector2d ProjectP(const Matrix34d& p, const Eigen::Vector3d& x) {
  return (p * x.homogeneous()).hnormalized();
}

TEST(Triangulation, NoiseFreePointsFromTwoToSixViews) {
  const std::vector<Eigen::Vector3d> points = {
      {0, 1, 0}, {0.4, 0.1, -0.3}, {-0.8, 1.9, 0.5}, {1.2, 0.7, 1.1}, {0.01, 1.7, -1.5}};
  for (int n = 2; n <= 6; ++n) {
    std::vector<Matrix34d> p;
    for (int k = 0; k < n; ++k) p.push_back(RingCamera(k, 7, 600 + 40 * k));
    for (const auto& x : points) {
      std::vector<Eigen::Vector2d> px;
      for (const auto& pk : p) px.push_back(ProjectP(pk, x));
      const TriangulationResult r = TriangulateDlt(p, px);
      ASSERT_TRUE(r.ok) << n << " views";
      EXPECT_TRUE(r.in_front_of_all);
      EXPECT_LT((r.point_world - x).norm(), 1e-9 * x.norm()) << n << " views";
    }
  }
}

TEST(Triangulation, ManyViewsUseTheHeapPathToo) {
  std::vector<Matrix34d> p;
  std::vector<Eigen::Vector2d> px;
  const Eigen::Vector3d x(0.3, 1.2, -0.4);
  for (int k = 0; k < kTriangulateMaxViewsNoAlloc + 5; ++k) {
    p.push_back(RingCamera(k, kTriangulateMaxViewsNoAlloc + 5, 700));
    px.push_back(ProjectP(p.back(), x));
  }
  const TriangulationResult r = TriangulateDlt(p, px);
  ASSERT_TRUE(r.ok);
  EXPECT_LT((r.point_world - x).norm(), 1e-9 * x.norm());
}

TEST(Triangulation, NoisyPointsLandClose) {
  std::vector<Matrix34d> p;
  for (int k = 0; k < 4; ++k) p.push_back(RingCamera(k, 4, 800));
  const Eigen::Vector3d x(0.2, 0.9, 0.1);
  std::vector<Eigen::Vector2d> px;
  const double noise[4][2] = {{0.5, -0.3}, {-0.4, 0.2}, {0.1, 0.6}, {-0.2, -0.5}};
  for (int k = 0; k < 4; ++k) px.push_back(ProjectP(p[k], x) + Eigen::Vector2d(noise[k][0], noise[k][1]));
  const TriangulationResult r = TriangulateDlt(p, px);
  ASSERT_TRUE(r.ok);
  EXPECT_LT((r.point_world - x).norm(), 0.01);
}

TEST(Triangulation, DegenerateCasesAreReportedNotCrashing) {
  const Eigen::Vector3d x(0.2, 0.9, 0.1);
  const Matrix34d p0 = RingCamera(0, 8, 800);
  // One view only.
  {
    std::vector<Matrix34d> p = {p0};
    std::vector<Eigen::Vector2d> px = {ProjectP(p0, x)};
    EXPECT_FALSE(TriangulateDlt(p, px).ok);
    EXPECT_FALSE(TriangulateDlt({}, {}).ok);
  }
  // The same camera twice (zero baseline): the depth along the ray is free.
  {
    std::vector<Matrix34d> p = {p0, p0};
    std::vector<Eigen::Vector2d> px = {ProjectP(p0, x), ProjectP(p0, x)};
    EXPECT_FALSE(TriangulateDlt(p, px).ok);
  }
  // Same centre, different focal length: still one ray.
  {
    Matrix34d p1 = p0;
    p1.topRows<2>() *= 1.5;
    std::vector<Matrix34d> p = {p0, p1};
    std::vector<Eigen::Vector2d> px = {ProjectP(p0, x), ProjectP(p1, x)};
    EXPECT_FALSE(TriangulateDlt(p, px).ok);
  }
  // Non-finite input.
  {
    std::vector<Matrix34d> p = {p0, RingCamera(2, 8, 800)};
    std::vector<Eigen::Vector2d> px = {ProjectP(p0, x), Eigen::Vector2d(NAN, 1.0)};
    EXPECT_FALSE(TriangulateDlt(p, px).ok);
  }
  // A point behind the cameras triangulates but is flagged.
  {
    Matrix34d p1 = RingCamera(1, 8, 800);
    const Eigen::Vector3d behind = Eigen::Vector3d(4, 1.5, 0) * 2.0;  // behind camera 0
    std::vector<Matrix34d> p = {p0, p1};
    std::vector<Eigen::Vector2d> px = {ProjectP(p0, behind), ProjectP(p1, behind)};
    const TriangulationResult r = TriangulateDlt(p, px);
    EXPECT_TRUE(r.ok);
    EXPECT_FALSE(r.in_front_of_all);
  }
}

// The two-view shortcut gives TriangulateDlt's point (noisy pixels: the
// least-squares point, not the true one) and its verdicts on the
// degenerate cases.
TEST(Triangulation, ThePairShortcutAgreesWithTheSvd) {
  const double noise[3][4] = {{0, 0, 0, 0}, {0.5, -0.3, -0.4, 0.2}, {3.0, 1.0, -2.0, 2.5}};
  const std::vector<Eigen::Vector3d> points = {{0, 1, 0}, {0.4, 0.1, -0.3}, {-0.8, 1.9, 0.5}, {1.2, 0.7, 1.1}};
  for (int a = 0; a < 5; ++a) {
    for (int b = a + 1; b < 6; ++b) {
      const Matrix34d p0 = RingCamera(a, 7, 600 + 40 * a), p1 = RingCamera(b, 7, 600 + 40 * b);
      for (const auto& x : points) {
        for (const auto& e : noise) {
          const Eigen::Vector2d x0 = ProjectP(p0, x) + Eigen::Vector2d(e[0], e[1]);
          const Eigen::Vector2d x1 = ProjectP(p1, x) + Eigen::Vector2d(e[2], e[3]);
          const std::vector<Matrix34d> p = {p0, p1};
          const std::vector<Eigen::Vector2d> px = {x0, x1};
          const TriangulationResult svd = TriangulateDlt(p, px);
          const TriangulationResult pair = TriangulateDltPair(p0, p1, x0, x1);
          ASSERT_TRUE(svd.ok);
          ASSERT_TRUE(pair.ok) << a << " " << b;
          EXPECT_EQ(pair.in_front_of_all, svd.in_front_of_all);
          EXPECT_LT((pair.point_world - svd.point_world).norm(), 1e-9) << a << " " << b;
        }
      }
    }
  }
  const Eigen::Vector3d x(0.2, 0.9, 0.1);
  const Matrix34d p0 = RingCamera(0, 8, 800);
  EXPECT_FALSE(TriangulateDltPair(p0, p0, ProjectP(p0, x), ProjectP(p0, x)).ok);  // one ray
  EXPECT_FALSE(TriangulateDltPair(p0, RingCamera(2, 8, 800), ProjectP(p0, x), Eigen::Vector2d(NAN, 1.0)).ok);
  const Matrix34d p1 = RingCamera(1, 8, 800);
  const Eigen::Vector3d behind = Eigen::Vector3d(4, 1.5, 0) * 2.0;
  const TriangulationResult r = TriangulateDltPair(p0, p1, ProjectP(p0, behind), ProjectP(p1, behind));
  EXPECT_TRUE(r.ok);
  EXPECT_FALSE(r.in_front_of_all);
}

}  // namespace
}  // namespace swarmcap
