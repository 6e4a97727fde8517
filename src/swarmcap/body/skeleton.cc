#include "swarmcap/body/skeleton.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "swarmcap/geometry/rotation.h"
#include "swarmcap/util/error.h"

namespace swarmcap {

const char* ChannelName(Channel c) {
  switch (c) {
    case Channel::kXposition: return "Xposition";
    case Channel::kYposition: return "Yposition";
    case Channel::kZposition: return "Zposition";
    case Channel::kXrotation: return "Xrotation";
    case Channel::kYrotation: return "Yrotation";
    case Channel::kZrotation: return "Zrotation";
  }
  return "?";
}

double Motion::NominalFps() const {
  const double f = fps();
  const double r = std::round(f);
  return (r > 0 && std::abs(f - r) <= 5e-4 * r) ? r : f;
}

int Skeleton::FindJoint(const std::string& joint_name) const {
  for (size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].name == joint_name) return static_cast<int>(i);
  }
  return -1;
}

std::vector<int> Skeleton::Children(int joint) const {
  std::vector<int> out;
  for (size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].parent == joint) out.push_back(static_cast<int>(i));
  }
  return out;
}

std::optional<Eigen::Vector3d> Skeleton::JointEnd(int joint) const {
  const SkeletonJoint& j = joints.at(joint);
  if (j.end_site) return j.end_site;
  auto kids = Children(joint);
  if (kids.size() == 1) return joints[kids[0]].offset;
  return std::nullopt;
}

double Skeleton::RestHeight() const {
  if (joints.empty()) return 0.0;
  std::vector<Eigen::Vector3d> pos(joints.size());
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (size_t i = 0; i < joints.size(); ++i) {
    const auto& j = joints[i];
    pos[i] = (j.parent < 0 ? Eigen::Vector3d::Zero() : pos[j.parent]) + j.offset;
    lo = std::min(lo, pos[i].y());
    hi = std::max(hi, pos[i].y());
    if (j.end_site) {
      double y = pos[i].y() + j.end_site->y();
      lo = std::min(lo, y);
      hi = std::max(hi, y);
    }
  }
  return hi - lo;
}

Eigen::VectorXd Skeleton::RestFrame() const {
  Eigen::VectorXd frame = Eigen::VectorXd::Zero(num_channels);
  for (const SkeletonJoint& j : joints) {
    if (j.parent < 0) continue;
    for (size_t k = 0; k < j.channels.size(); ++k) {
      if (!IsRotation(j.channels[k])) frame[j.first_channel + static_cast<int>(k)] = j.offset[ChannelAxis(j.channels[k])];
    }
  }
  return frame;
}

Eigen::Isometry3d JointLocalTransform(const SkeletonJoint& joint, const Eigen::VectorXd& frame) {
  Eigen::Vector3d t = joint.offset;
  for (size_t k = 0; k < joint.channels.size(); ++k) {
    Channel c = joint.channels[k];
    if (!IsRotation(c)) t[ChannelAxis(c)] = frame[joint.first_channel + static_cast<int>(k)];
  }
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  for (int k : joint.rotation_order) {
    r = r * AxisRotation(ChannelAxis(joint.channels[k]), frame[joint.first_channel + k]);
  }
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.translation() = t;
  out.linear() = joint.axis * r * joint.axis.transpose();
  return out;
}

void SkeletonForwardKinematics(const Skeleton& skeleton, const Eigen::VectorXd& frame,
                               std::vector<Eigen::Isometry3d>* world_from_joint) {
  SWARMCAP_CHECK(frame.size() == skeleton.num_channels);
  world_from_joint->resize(skeleton.joints.size());
  for (size_t i = 0; i < skeleton.joints.size(); ++i) {
    const SkeletonJoint& j = skeleton.joints[i];
    Eigen::Isometry3d local = JointLocalTransform(j, frame);
    (*world_from_joint)[i] = j.parent < 0 ? local : (*world_from_joint)[j.parent] * local;
  }
}

std::vector<Eigen::Matrix3Xd> SkeletonJointPositions(const Skeleton& skeleton,
                                                     const Motion& motion) {
  std::vector<Eigen::Matrix3Xd> out(motion.num_frames());
  std::vector<Eigen::Isometry3d> w;
  for (int f = 0; f < motion.num_frames(); ++f) {
    Eigen::VectorXd frame = motion.values.row(f).transpose();
    SkeletonForwardKinematics(skeleton, frame, &w);
    out[f].resize(3, static_cast<Eigen::Index>(w.size()));
    for (size_t i = 0; i < w.size(); ++i) out[f].col(static_cast<Eigen::Index>(i)) = w[i].translation();
  }
  return out;
}

}  // namespace swarmcap
