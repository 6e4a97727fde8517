// Rotation helpers. Conventions: right-handed, column vectors, angles in
// radians, a_from_b transforms map coordinates in frame b to frame a.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace swarmcap {

// 0 = X, 1 = Y, 2 = Z.
inline Eigen::Matrix3d AxisRotation(int axis, double angle_rad) {
  return Eigen::AngleAxisd(angle_rad, Eigen::Vector3d::Unit(axis)).toRotationMatrix();
}

// R = R_{order[0]}(a[0]) * R_{order[1]}(a[1]) * R_{order[2]}(a[2]).
// Angle a[k] rotates about axis order[k]; the rightmost factor is applied first
// to a vector (intrinsic rotations order[0], then order[1], then order[2]).
inline Eigen::Matrix3d EulerToMatrix(const int order[3], const double a[3]) {
  return AxisRotation(order[0], a[0]) * AxisRotation(order[1], a[1]) *
         AxisRotation(order[2], a[2]);
}

// The inverse of EulerToMatrix for a proper rotation: the angles (a[0] about
// order[0], ...) with the middle angle in [-pi/2, pi/2]. `order` must hold
// three distinct axes.
void MatrixToEuler(const Eigen::Matrix3d& r, const int order[3], double a[3]);

constexpr double kPi = 3.14159265358979323846;
constexpr double DegToRad(double deg) { return deg * kPi / 180.0; }
constexpr double RadToDeg(double rad) { return rad * 180.0 / kPi; }

}  // namespace swarmcap
