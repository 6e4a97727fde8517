// The source skeleton of a subject and its motion, as read from a mocap file
// (BVH, ASF/AMC, or built in). This is the common representation that every
// reader produces and that BodyModel is built from.
//
// Units: metres and radians everywhere in memory (readers convert).
// Frames: every joint frame is aligned with its parent's at rest when all
// channels are zero; the world is the file's (Y up for every family we read).
//
// Local transform of joint j with channel values c:
//   parent_from_joint = T(t) * A * R(c) * A^T
// where t = offset with each position channel replacing its component (BVH:
// a position channel on any joint replaces that OFFSET component), A is the
// joint's fixed `axis` rotation (identity for BVH; ASF's axis C, so that the
// rotation is C M C^-1), and R(c) is the product of the rotation channels in
// `rotation_order` (leftmost first in the matrix product).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace swarmcap {

enum class Channel { kXposition, kYposition, kZposition, kXrotation, kYrotation, kZrotation };

// "Xposition", "Zrotation", ...
const char* ChannelName(Channel c);
inline bool IsRotation(Channel c) { return c >= Channel::kXrotation; }
// 0, 1, 2 for X, Y, Z.
inline int ChannelAxis(Channel c) { return static_cast<int>(c) % 3; }

struct SkeletonJoint {
  std::string name;
  int parent = -1;                                   // -1 for the root
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // metres, parent frame
  Eigen::Matrix3d axis = Eigen::Matrix3d::Identity();
  std::vector<Channel> channels;  // in file order
  int first_channel = 0;          // column of channels[0] in a motion frame
  // Indices into `channels` of the rotation channels, in matrix-product order:
  // R = R(channels[rotation_order[0]]) * R(channels[rotation_order[1]]) * ...
  // BVH: file order. ASF "dof rx ry rz": reversed (rz ry rx), since ASF
  // applies the first listed rotation first.
  std::vector<int> rotation_order;
  // End Site in this joint's frame (metres), when the file gives one. ASF
  // bones always have one: direction * length.
  std::optional<Eigen::Vector3d> end_site;
  // Optional per-rotation-channel limits in radians (ASF `limits`), same
  // length as channels when present; position channels get (-inf, inf).
  std::vector<std::pair<double, double>> limits;
};

struct Skeleton {
  std::string name;                 // subject or file stem
  std::vector<SkeletonJoint> joints;  // parents precede children
  int num_channels = 0;

  // -1 when absent. Exact, case-sensitive match.
  int FindJoint(const std::string& joint_name) const;
  std::vector<int> Children(int joint) const;
  // The joint's end point in its own frame: its End Site if it has one,
  // else its only child's offset; nullopt for a joint with several children
  // and no End Site.
  std::optional<Eigen::Vector3d> JointEnd(int joint) const;
  // Height of the rest pose (max - min of joint and end-site Y), metres.
  double RestHeight() const;
  // The channel values of the rest pose: every rotation 0, every position
  // channel of a non-root joint equal to that OFFSET component (so the rest
  // pose keeps the bones of the OFFSETs; the BVH reader sets the OFFSET of a
  // joint with position channels from those channels), the root's position
  // channels 0.
  Eigen::VectorXd RestFrame() const;
};

struct Motion {
  double frame_time_s = 1.0 / 120.0;
  // frames x skeleton.num_channels. Positions in metres, rotations in radians.
  Eigen::MatrixXd values;
  int num_frames() const { return static_cast<int>(values.rows()); }
  double fps() const { return 1.0 / frame_time_s; }
  // The frame rate a file means: files store a rounded frame time
  // (0.008333 s for 120 fps), so 1 / frame_time within 0.05 % of a whole
  // number is that number.
  double NominalFps() const;
};

// How a clip was read and where it came from.
struct ClipInfo {
  std::string path;
  std::string format;   // "bvh", "asf/amc", "builtin"
  std::string family;   // "cmu", "cmu-asf", "cmumrl", "accad", "generic", "builtin"
  double metres_per_unit = 1.0;
  std::string units_source;  // "flag", "file", "guessed from height 1.72 m", ...
  bool first_frame_is_tpose = false;  // the frame 0 is a calibration T-pose
};

struct MotionClip {
  Skeleton skeleton;
  Motion motion;
  ClipInfo info;
};

// World transforms of every joint for one frame of channel values
// (length skeleton.num_channels). `world_from_joint` is resized.
void SkeletonForwardKinematics(const Skeleton& skeleton, const Eigen::VectorXd& frame,
                               std::vector<Eigen::Isometry3d>* world_from_joint);

// The local transform of one joint for a frame of channel values.
Eigen::Isometry3d JointLocalTransform(const SkeletonJoint& joint, const Eigen::VectorXd& frame);

// World positions of every joint origin (3 x joints) for every frame.
std::vector<Eigen::Matrix3Xd> SkeletonJointPositions(const Skeleton& skeleton,
                                                     const Motion& motion);

}  // namespace swarmcap
