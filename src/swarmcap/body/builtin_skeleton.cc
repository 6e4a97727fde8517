#include "swarmcap/body/builtin_skeleton.h"

#include <string>

#include "swarmcap/util/error.h"

namespace swarmcap {
namespace {

void AddJoint(Skeleton* s, const std::string& name, const std::string& parent,
              const Eigen::Vector3d& offset, bool root = false) {
  SkeletonJoint j;
  j.name = name;
  j.parent = parent.empty() ? -1 : s->FindJoint(parent);
  SWARMCAP_CHECK(parent.empty() || j.parent >= 0);
  j.offset = offset;
  if (root) {
    j.channels = {Channel::kXposition, Channel::kYposition, Channel::kZposition,
                  Channel::kZrotation, Channel::kYrotation, Channel::kXrotation};
    j.rotation_order = {3, 4, 5};
  } else {
    j.channels = {Channel::kZrotation, Channel::kYrotation, Channel::kXrotation};
    j.rotation_order = {0, 1, 2};
  }
  j.first_channel = s->num_channels;
  s->num_channels += static_cast<int>(j.channels.size());
  s->joints.push_back(std::move(j));
}

void SetEnd(Skeleton* s, const std::string& name, const Eigen::Vector3d& end) {
  const int j = s->FindJoint(name);
  SWARMCAP_CHECK(j >= 0);
  s->joints[j].end_site = end;
}

}  // namespace

Skeleton BuiltinSkeleton() {
  Skeleton s;
  s.name = "builtin";
  using V = Eigen::Vector3d;
  AddJoint(&s, "Hips", "", V(0, kBuiltinPelvisHeightM, 0), true);
  // Legs: hip centre 0.91 m, knee 0.48 m, ankle 0.08 m above the floor.
  for (int side = 0; side < 2; ++side) {
    const double x = side == 0 ? 1.0 : -1.0;
    const std::string lr = side == 0 ? "L" : "R";
    const std::string lrw = side == 0 ? "Left" : "Right";
    AddJoint(&s, lr + "HipJoint", "Hips", V(0, 0, 0));
    AddJoint(&s, lrw + "UpLeg", lr + "HipJoint", V(x * 0.09, -0.07, 0.0));
    AddJoint(&s, lrw + "Leg", lrw + "UpLeg", V(0, -0.43, 0.0));
    AddJoint(&s, lrw + "Foot", lrw + "Leg", V(0, -0.40, 0.0));
    AddJoint(&s, lrw + "ToeBase", lrw + "Foot", V(0, -0.07, 0.13));
    SetEnd(&s, lrw + "ToeBase", V(0, 0, 0.06));
  }
  // Trunk and head: neck base 1.46 m, head centre 1.59 m, top 1.75 m.
  AddJoint(&s, "LowerBack", "Hips", V(0, 0, 0));
  AddJoint(&s, "Spine", "LowerBack", V(0, 0.10, -0.01));
  AddJoint(&s, "Spine1", "Spine", V(0, 0.12, 0.0));
  AddJoint(&s, "Neck", "Spine1", V(0, 0.26, -0.01));
  AddJoint(&s, "Neck1", "Neck", V(0, 0.06, 0.01));
  AddJoint(&s, "Head", "Neck1", V(0, 0.07, 0.01));
  SetEnd(&s, "Head", V(0, 0.16, 0.01));
  // Arms hanging down: shoulder 1.44 m, elbow 1.15 m, wrist 0.90 m.
  for (int side = 0; side < 2; ++side) {
    const double x = side == 0 ? 1.0 : -1.0;
    const std::string lr = side == 0 ? "L" : "R";
    const std::string lrw = side == 0 ? "Left" : "Right";
    AddJoint(&s, lrw + "Shoulder", "Spine1", V(x * 0.02, 0.22, 0.0));
    AddJoint(&s, lrw + "Arm", lrw + "Shoulder", V(x * 0.16, 0.02, 0.0));
    AddJoint(&s, lrw + "ForeArm", lrw + "Arm", V(0, -0.29, 0.0));
    AddJoint(&s, lrw + "Hand", lrw + "ForeArm", V(0, -0.25, 0.0));
    AddJoint(&s, lrw + "FingerBase", lrw + "Hand", V(0, -0.04, 0.0));
    AddJoint(&s, lrw + "HandIndex1", lrw + "FingerBase", V(0, -0.05, 0.0));
    SetEnd(&s, lrw + "HandIndex1", V(0, -0.04, 0.0));
    AddJoint(&s, lr + "Thumb", lrw + "Hand", V(0, -0.02, 0.02));
    SetEnd(&s, lr + "Thumb", V(0, -0.04, 0.02));
  }
  return s;
}

MotionClip BuiltinRestClip() {
  MotionClip clip;
  clip.skeleton = BuiltinSkeleton();
  clip.motion.frame_time_s = 1.0 / 25.0;
  clip.motion.values = Eigen::MatrixXd::Zero(1, clip.skeleton.num_channels);
  clip.motion.values(0, 1) = kBuiltinPelvisHeightM;  // Hips Yposition
  clip.info.path = "";
  clip.info.format = "builtin";
  clip.info.family = "builtin";
  clip.info.metres_per_unit = 1.0;
  clip.info.units_source = "builtin";
  clip.info.first_frame_is_tpose = false;
  return clip;
}

}  // namespace swarmcap
