#include "swarmcap/body/source_markers.h"

#include <string>

#include "swarmcap/util/error.h"

namespace swarmcap {

SourceMarkerSet SourceMarkerSet::Make(const Skeleton& skeleton, const JointMapping& mapping) {
  const std::vector<std::string> problems = MappingProblems(skeleton, mapping);
  if (!problems.empty()) {
    std::string msg;
    for (const auto& p : problems) msg += (msg.empty() ? "" : "; ") + p;
    throw InputError(skeleton.name, 0, "joint mapping", msg);
  }
  SourceMarkerSet out;
  out.num_joints_ = static_cast<int>(skeleton.joints.size());
  for (int m = 0; m < kNumMarkers; ++m) {
    const std::string key(MarkerMappingKey(m));
    const int j = skeleton.FindJoint(mapping.source.at(key));
    out.joint_[m] = j;
    out.point_[m] = IsEndKey(key) ? *skeleton.JointEnd(j) : Eigen::Vector3d::Zero();
  }
  return out;
}

void SourceMarkerSet::Compute(const Skeleton& skeleton, const Eigen::VectorXd& frame,
                              std::vector<Eigen::Isometry3d>* world_from_joint,
                              Eigen::Matrix3Xd* markers) const {
  SWARMCAP_CHECK(static_cast<int>(skeleton.joints.size()) == num_joints_);
  SkeletonForwardKinematics(skeleton, frame, world_from_joint);
  markers->resize(3, kNumMarkers);
  for (int m = 0; m < kNumMarkers; ++m) {
    markers->col(m) = (*world_from_joint)[joint_[m]] * point_[m];
  }
}

Eigen::Matrix3Xd SourceMarkerSet::Compute(const Skeleton& skeleton,
                                          const Eigen::VectorXd& frame) const {
  std::vector<Eigen::Isometry3d> w;
  Eigen::Matrix3Xd markers;
  Compute(skeleton, frame, &w, &markers);
  return markers;
}

}  // namespace swarmcap
