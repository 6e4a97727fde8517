// Test-only helpers of the body module's tests: variants of the built-in
// skeleton in the naming and structure of other families, and random poses.
// Header-only; not part of the library.
#pragma once

#include <functional>
#include <map>
#include <random>
#include <set>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "swarmcap/body/builtin_skeleton.h"
#include "swarmcap/body/skeleton.h"
#include "swarmcap/geometry/rotation.h"

namespace swarmcap::testing {

// Re-numbers channels after joints were added, removed or changed.
inline void RenumberChannels(Skeleton* s) {
  s->num_channels = 0;
  for (auto& j : s->joints) {
    j.first_channel = s->num_channels;
    s->num_channels += static_cast<int>(j.channels.size());
  }
}

// Renames joints by a table (names not in it are kept) or a function.
inline Skeleton Renamed(Skeleton s, const std::map<std::string, std::string>& names) {
  for (auto& j : s.joints) {
    if (auto it = names.find(j.name); it != names.end()) j.name = it->second;
  }
  return s;
}
inline Skeleton Renamed(Skeleton s, const std::function<std::string(const std::string&)>& f) {
  for (auto& j : s.joints) j.name = f(j.name);
  return s;
}

// Removes joints (with identity axis, at zero rotation), folding each one's
// offset into its children. A removed joint's End Site is dropped.
inline Skeleton WithoutJoints(const Skeleton& in, const std::set<std::string>& remove) {
  Skeleton s;
  s.name = in.name;
  std::vector<int> new_index(in.joints.size(), -1);
  for (size_t i = 0; i < in.joints.size(); ++i) {
    const SkeletonJoint& j = in.joints[i];
    // Offset from the nearest kept ancestor.
    Eigen::Vector3d offset = j.offset;
    int p = j.parent;
    while (p >= 0 && new_index[p] < 0) {
      offset += in.joints[p].offset;
      p = in.joints[p].parent;
    }
    if (remove.count(j.name)) continue;
    SkeletonJoint copy = j;
    copy.offset = offset;
    copy.parent = p < 0 ? -1 : new_index[p];
    new_index[i] = static_cast<int>(s.joints.size());
    s.joints.push_back(copy);
  }
  RenumberChannels(&s);
  return s;
}

inline void SetEndSite(Skeleton* s, const std::string& joint, const Eigen::Vector3d& end) {
  s->joints.at(s->FindJoint(joint)).end_site = end;
}

inline Eigen::Matrix3d RandomRotation(std::mt19937* rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(*rng), n(*rng), n(*rng), n(*rng));
  return q.normalized().toRotationMatrix();
}

// The built-in skeleton with CMU ASF names (root, lfemur, lhumerus, lwrist,
// lhand, lfingers, ...) and random ASF `axis` frames on every joint.
inline Skeleton AsfLikeSkeleton(unsigned seed = 7) {
  Skeleton s = Renamed(BuiltinSkeleton(),
                       std::map<std::string, std::string>{
                           {"Hips", "root"},           {"LowerBack", "lowerback"},
                           {"Spine", "upperback"},     {"Spine1", "thorax"},
                           {"Neck", "lowerneck"},      {"Neck1", "upperneck"},
                           {"Head", "head"},           {"LHipJoint", "lhipjoint"},
                           {"LeftUpLeg", "lfemur"},    {"LeftLeg", "ltibia"},
                           {"LeftFoot", "lfoot"},      {"LeftToeBase", "ltoes"},
                           {"RHipJoint", "rhipjoint"}, {"RightUpLeg", "rfemur"},
                           {"RightLeg", "rtibia"},     {"RightFoot", "rfoot"},
                           {"RightToeBase", "rtoes"},  {"LeftShoulder", "lclavicle"},
                           {"LeftArm", "lhumerus"},    {"LeftForeArm", "lradius"},
                           {"LeftHand", "lwrist"},     {"LeftFingerBase", "lhand"},
                           {"LeftHandIndex1", "lfingers"}, {"LThumb", "lthumb"},
                           {"RightShoulder", "rclavicle"}, {"RightArm", "rhumerus"},
                           {"RightForeArm", "rradius"}, {"RightHand", "rwrist"},
                           {"RightFingerBase", "rhand"}, {"RightHandIndex1", "rfingers"},
                           {"RThumb", "rthumb"}});
  s.name = "asf-like";
  std::mt19937 rng(seed);
  for (auto& j : s.joints) {
    j.axis = RandomRotation(&rng);
    // ASF "dof rx ry rz" reversed into matrix-product order.
    if (j.parent >= 0) j.rotation_order = {2, 1, 0};
  }
  return s;
}

// ACCAD Female1 structure: no hip joints, no Neck1, no fingers; the hand
// marker is the LeftHand End Site; LowerBack is called ToSpine.
inline Skeleton AccadLikeSkeleton() {
  Skeleton s = WithoutJoints(BuiltinSkeleton(),
                             {"LHipJoint", "RHipJoint", "Neck1", "LeftFingerBase",
                              "LeftHandIndex1", "LThumb", "RightFingerBase", "RightHandIndex1",
                              "RThumb"});
  s = Renamed(s, std::map<std::string, std::string>{{"LowerBack", "ToSpine"}});
  SetEndSite(&s, "LeftHand", Eigen::Vector3d(0, -0.13, 0));
  SetEndSite(&s, "RightHand", Eigen::Vector3d(0, -0.13, 0));
  s.name = "accad-like";
  return s;
}

// The CMU-derived MRL structure: pelvis, lfemur.., thorax, head (neck
// marker = head origin), lclavicle, lhumerus, lradius, lhand (+End Site).
inline Skeleton MrlLikeSkeleton() {
  Skeleton s = WithoutJoints(BuiltinSkeleton(),
                             {"LHipJoint", "RHipJoint", "LowerBack", "Spine", "Neck", "Neck1",
                              "LeftFingerBase", "LeftHandIndex1", "LThumb", "RightFingerBase",
                              "RightHandIndex1", "RThumb"});
  s = Renamed(s, std::map<std::string, std::string>{
                     {"Hips", "pelvis"},        {"Spine1", "thorax"},      {"Head", "head"},
                     {"LeftUpLeg", "lfemur"},   {"LeftLeg", "ltibia"},     {"LeftFoot", "lfoot"},
                     {"LeftToeBase", "ltoes"},  {"RightUpLeg", "rfemur"},  {"RightLeg", "rtibia"},
                     {"RightFoot", "rfoot"},    {"RightToeBase", "rtoes"}, {"LeftShoulder", "lclavicle"},
                     {"LeftArm", "lhumerus"},   {"LeftForeArm", "lradius"}, {"LeftHand", "lhand"},
                     {"RightShoulder", "rclavicle"}, {"RightArm", "rhumerus"},
                     {"RightForeArm", "rradius"}, {"RightHand", "rhand"}});
  SetEndSite(&s, "lhand", Eigen::Vector3d(0, -0.13, 0));
  SetEndSite(&s, "rhand", Eigen::Vector3d(0, -0.13, 0));
  // MRL channel order: Z X Y.
  for (auto& j : s.joints) {
    if (j.parent < 0) {
      j.channels = {Channel::kXposition, Channel::kYposition, Channel::kZposition,
                    Channel::kZrotation, Channel::kXrotation, Channel::kYrotation};
    } else {
      j.channels = {Channel::kZrotation, Channel::kXrotation, Channel::kYrotation};
    }
  }
  RenumberChannels(&s);
  s.name = "mrl-like";
  return s;
}

// A frame with random root translation/rotation, random rotations (up to
// `max_rad` per channel) on the joints in `moving`, and zero elsewhere.
inline Eigen::VectorXd RandomFrame(const Skeleton& s, const std::set<std::string>& moving,
                                   std::mt19937* rng, double max_rad = 1.2) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd frame = Eigen::VectorXd::Zero(s.num_channels);
  for (size_t i = 0; i < s.joints.size(); ++i) {
    const SkeletonJoint& j = s.joints[i];
    const bool root = j.parent < 0;
    if (!root && !moving.count(j.name)) continue;
    for (size_t c = 0; c < j.channels.size(); ++c) {
      const int col = j.first_channel + static_cast<int>(c);
      if (IsRotation(j.channels[c])) {
        frame[col] = (root ? kPi : max_rad) * u(*rng);
      } else {
        frame[col] = root ? 2.0 * u(*rng) : 0.0;
      }
    }
  }
  return frame;
}

}  // namespace swarmcap::testing
