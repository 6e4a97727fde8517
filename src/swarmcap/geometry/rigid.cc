#include "swarmcap/geometry/rigid.h"

#include <Eigen/LU>
#include <Eigen/SVD>

#include "swarmcap/util/error.h"

namespace swarmcap {

void RigidAlign(const Eigen::Matrix3Xd& src, const Eigen::Matrix3Xd& dst, Eigen::Matrix3d* r, Eigen::Vector3d* t) {
  SWARMCAP_CHECK(src.cols() == dst.cols() && src.cols() >= 1);
  const Eigen::Vector3d cs = src.rowwise().mean(), cd = dst.rowwise().mean();
  const Eigen::Matrix3d h = (src.colwise() - cs) * (dst.colwise() - cd).transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  if ((svd.matrixV() * svd.matrixU().transpose()).determinant() < 0) d(2, 2) = -1;
  *r = svd.matrixV() * d * svd.matrixU().transpose();
  *t = cd - *r * cs;
}

}  // namespace swarmcap
