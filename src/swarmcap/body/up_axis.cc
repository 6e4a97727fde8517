#include "swarmcap/body/up_axis.h"

#include <cmath>

#include "swarmcap/body/body_model.h"

namespace swarmcap {

Eigen::Matrix3d UpAxis::YUpFromLab() const {
  Eigen::Matrix3d r;
  if (axis == 1) {
    r = negative ? Eigen::Vector3d(-1, -1, 1).asDiagonal().toDenseMatrix() : Eigen::Matrix3d::Identity();
  } else if (axis == 2) {
    // +z up: (x, y, z) -> (x, z, -y); -z up: (x, y, z) -> (x, -z, y).
    r << 1, 0, 0, 0, 0, 1, 0, -1, 0;
    if (negative) r << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  } else {
    // +x up: a rotation about z by +90 degrees (x -> y); -x up: by -90.
    r << 0, -1, 0, 1, 0, 0, 0, 0, 1;
    if (negative) r << 0, 1, 0, -1, 0, 0, 0, 0, 1;
  }
  return r;
}

bool ParseUpAxis(const std::string& name, UpAxis* out) {
  if (name.size() != 2 || (name[0] != '+' && name[0] != '-') || name[1] < 'x' || name[1] > 'z') return false;
  out->axis = name[1] - 'x';
  out->negative = name[0] == '-';
  out->found = true;
  return true;
}

UpAxis DominantAxis(const Eigen::Vector3d& up) {
  UpAxis a;
  if (!up.allFinite() || up.squaredNorm() == 0.0) return a;
  int axis = 1;
  up.cwiseAbs().maxCoeff(&axis);
  a.axis = axis;
  a.negative = up[axis] < 0;
  a.found = true;
  return a;
}

Eigen::Vector3d HeadAboveLegs(const Eigen::Matrix3Xd& x, const std::vector<int>& joints) {
  Eigen::Vector3d head = Eigen::Vector3d::Zero(), legs = Eigen::Vector3d::Zero();
  int nh = 0, nl = 0;
  for (Eigen::Index i = 0; i < x.cols() && i < static_cast<Eigen::Index>(joints.size()); ++i) {
    if (!x.col(i).allFinite()) continue;
    const int j = joints[static_cast<size_t>(i)];
    if (j == kNeckJoint) head += x.col(i), ++nh;
    if (j == kLAnkleJoint || j == kRAnkleJoint || j == kLKneeJoint || j == kRKneeJoint)
      legs += x.col(i), ++nl;
  }
  if (nh == 0 || nl == 0) return Eigen::Vector3d::Zero();
  return head / nh - legs / nl;
}

}  // namespace swarmcap
