// The 19 markers computed by a source skeleton's own forward kinematics,
// every source joint included: the ground truth that the synthesiser
// observes and that the 45-parameter model is fitted to.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "swarmcap/body/joint_mapping.h"
#include "swarmcap/body/markers.h"
#include "swarmcap/body/skeleton.h"

namespace swarmcap {

class SourceMarkerSet {
 public:
  // Resolves the mapping on the skeleton. Throws InputError when the mapping
  // is unusable (see MappingProblems).
  static SourceMarkerSet Make(const Skeleton& skeleton, const JointMapping& mapping);

  // The markers (3 x kNumMarkers, metres, world frame) of one frame of
  // channel values (length skeleton.num_channels). `skeleton` must be the
  // one given to Make.
  Eigen::Matrix3Xd Compute(const Skeleton& skeleton, const Eigen::VectorXd& frame) const;
  // As above, reusing a caller-owned FK buffer (no allocation once sized).
  void Compute(const Skeleton& skeleton, const Eigen::VectorXd& frame,
               std::vector<Eigen::Isometry3d>* world_from_joint, Eigen::Matrix3Xd* markers) const;

  // The source joint of a marker, and the point in that joint's frame that
  // is the marker (zero for an origin marker, JointEnd for an end marker).
  int joint(int marker) const { return joint_[marker]; }
  const Eigen::Vector3d& point(int marker) const { return point_[marker]; }

 private:
  std::array<int, kNumMarkers> joint_{};
  std::array<Eigen::Vector3d, kNumMarkers> point_;
  int num_joints_ = 0;
};

}  // namespace swarmcap
