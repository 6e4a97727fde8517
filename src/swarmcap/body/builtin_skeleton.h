// A built-in subject: a plausible adult about 1.75 m tall, for runs without
// a mocap file (`swarmcap info` with no file, procedural motions).
//
// It uses the CMU cgspeed BVH joint names and hierarchy (31 joints: Hips,
// LHipJoint, LeftUpLeg, LeftLeg, LeftFoot, LeftToeBase, ..., LowerBack,
// Spine, Spine1, Neck, Neck1, Head, LeftShoulder, LeftArm, LeftForeArm,
// LeftHand, LeftFingerBase, LeftHandIndex1, LThumb, right side mirrored), so
// the "cmu" joint-mapping table applies. Channels as in cgspeed files: Hips
// "Xposition Yposition Zposition Zrotation Yrotation Xrotation", every other
// joint "Zrotation Yrotation Xrotation" (96 channels).
//
// Metres, Y up, facing +Z, the subject's left is +X. The rest pose (all
// channels zero) is standing upright with the arms hanging down at the
// sides and the feet parallel, pointing +Z (not a T-pose). With all
// channels zero the Hips are at the origin (BVH: position channels replace
// the root OFFSET); the Hips OFFSET and the rest clip's frame put the
// pelvis at kBuiltinPelvisHeightM so the feet stand on the floor y = 0.
#pragma once

#include "swarmcap/body/skeleton.h"

namespace swarmcap {

// Height of the Hips joint above the floor in the standing rest pose.
inline constexpr double kBuiltinPelvisHeightM = 0.98;

Skeleton BuiltinSkeleton();

// The built-in skeleton with one frame, 25 fps: every channel zero except
// Hips Yposition = kBuiltinPelvisHeightM (standing on the floor).
// info.format = info.family = "builtin", path "", metres_per_unit 1,
// units_source "builtin".
MotionClip BuiltinRestClip();

}  // namespace swarmcap
