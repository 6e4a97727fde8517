#include "swarmcap/camera/calibration_check.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>
#include <fmt/format.h>

namespace swarmcap {
namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

RigScale MeasureRigScale(const Rig& rig) {
  RigScale out;
  out.num_cameras = rig.num_cameras();
  std::vector<Eigen::Vector3d> centers, axes;
  for (const Camera& c : rig.cameras) {
    centers.push_back(c.Center());
    axes.push_back(c.R.row(2).transpose().normalized());  // the optical axis in the world
  }
  std::vector<double> pairs;
  for (size_t i = 0; i < centers.size(); ++i) {
    for (size_t j = i + 1; j < centers.size(); ++j) pairs.push_back((centers[i] - centers[j]).norm());
  }
  out.median_camera_distance = Median(pairs);
  if (centers.size() < 2) return out;
  // The point nearest to every axis: sum_i (I - a a^T) (x - c_i) = 0.
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < centers.size(); ++i) {
    const Eigen::Matrix3d p = Eigen::Matrix3d::Identity() - axes[i] * axes[i].transpose();
    a += p;
    b += p * centers[i];
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(a);
  // Parallel axes leave a direction unconstrained (an eigenvalue near 0).
  if (eig.info() != Eigen::Success || eig.eigenvalues().minCoeff() < 1e-3 * static_cast<double>(centers.size())) {
    return out;
  }
  const Eigen::Vector3d x = a.ldlt().solve(b);
  if (!x.allFinite()) return out;
  // The point must lie in front of most cameras, or the axes meet behind the rig.
  int in_front = 0;
  std::vector<double> dist;
  for (size_t i = 0; i < centers.size(); ++i) {
    if ((x - centers[i]).dot(axes[i]) > 0) ++in_front;
    dist.push_back((x - centers[i]).norm());
  }
  if (2 * in_front <= static_cast<int>(centers.size())) return out;
  out.has_volume = true;
  out.volume_center = x;
  out.median_volume_distance = Median(dist);
  return out;
}

void ScaleRig(Rig* rig, double factor) {
  for (Camera& c : rig->cameras) c.t *= factor;
}

std::vector<std::string> VolumeVisibilityWarnings(const Rig& rig, const RigScale& scale) {
  std::vector<std::string> out;
  if (!scale.has_volume) return out;
  const Eigen::Vector3d& x = scale.volume_center;
  for (const Camera& c : rig.cameras) {
    const Eigen::Vector3d xc = c.R * x + c.t;
    if (!(xc.z() > 0)) {
      out.push_back(fmt::format("camera '{}' cannot see the capture volume: its centre ({:.2f}, {:.2f}, {:.2f}) "
                                "is behind the camera",
                                c.name, x.x(), x.y(), x.z()));
      continue;
    }
    Eigen::Vector2d px;
    if (!c.Project(x, &px) || px.x() < 0 || px.y() < 0 || px.x() > c.width || px.y() > c.height) {
      out.push_back(fmt::format("camera '{}' cannot see the capture volume: its centre projects at "
                                "({:.0f}, {:.0f}) px, outside the {}x{} image",
                                c.name, px.x(), px.y(), c.width, c.height));
    }
  }
  return out;
}

}  // namespace swarmcap
