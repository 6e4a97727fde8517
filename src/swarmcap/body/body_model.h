// swarmcap's 45-parameter articulated body model (paper section II.A),
// built from a subject's source skeleton, and its per-thread workspace.
//
// Model joints (14), each the source joint named by the mapping's plain key:
//   0 pelvis (root)  1 l_shoulder  2 l_elbow  3 l_wrist  4 r_shoulder
//   5 r_elbow  6 r_wrist  7 l_hip  8 l_knee  9 l_ankle  10 r_hip
//   11 r_knee  12 r_ankle  13 neck
// Parameters q (45), ordered by partition (the stages of the paper's
// section III, in stage order):
//   torso     q[0..5]    root translation (m) q[0..2], root rotation q[3..5]
//   left_arm  q[6..14]   l_shoulder, l_elbow, l_wrist: 3 rotations each
//   right_arm q[15..23]  r_shoulder, r_elbow, r_wrist
//   left_leg  q[24..32]  l_hip, l_knee, l_ankle
//   right_leg q[33..41]  r_hip, r_knee, r_ankle
//   head      q[42..44]  neck
// so joint k >= 1 owns q[6 + 3 (k - 1) .. 6 + 3 (k - 1) + 2].
//
// Rotation parameterisation. Every model joint has its own frame: the frame
// of its source joint (metres, the skeleton's axes). Joint k >= 1 turns by
//   local_k(q) = A_k R_a(q0) R_b(q1) R_c(q2) A_k^T
// where (a, b, c) = axis_order(k) and A_k is the source joint's `axis`
// (identity for BVH; ASF's C, so the DOF axes are the ASF ones). The middle
// axis b is the one most aligned with the bone (the joint towards its main
// child: the next model joint, or the hand/toe/head-top marker), so gimbal
// lock only happens at +-90 degrees of twist about the bone; the other two
// come in increasing order (X Y Z, Y X Z or X Z Y). The root is
//   world_from_root = T(q0, q1, q2) * Ry(q3) Rx(q4) Rz(q5) * root_rest
// (yaw about the world up axis Y first; root_rest is the rest orientation
// of the pelvis frame, identity when the pelvis is the source root).
// With locks at zero rotation (LockRule::kRest), q = RestPose() reproduces
// the source skeleton's rest pose (every channel zero) exactly. RestPose()
// is zero except q[0..2], the pelvis position with the lock rule's channel
// values: kRest zero channels (so zero for a BVH root, whose position
// channels replace its OFFSET), kClipMean the clip's mean pelvis position.
// Parameter names (param_names()) carry each joint's axis letters:
// l_knee_rx, l_knee_ry, l_knee_rz for the order X Y Z.
//
// Every model joint's fixed transform from its model parent is composed
// through every source joint in between. Source joints the model does not
// move (spine segments, clavicles, Neck1, hip joints, fingers, toes...) are
// LOCKED: at zero rotation (kRest) or at the clip's chordal mean local
// rotation (kClipMean). Position channels below the pelvis are locked at 0
// (kRest, the file's rest pose) or at their clip mean (kClipMean). Each of
// the 19 markers (markers.h) is a fixed point in the frame of the model
// joint that carries it: origin markers sit at the joint's origin, and the
// hand / toe / head-top markers are composed through the locked joints
// below it (fingers, toes, Neck1 and Head...).
//
// Kinematics (kinematics.h) work in each joint's Euler frame, the source
// frame times A_k (the same as the source frame for BVH), with the constant
// A_k folded into the fixed transforms: per joint one 3x3 product and three
// two-column rotations.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "swarmcap/body/joint_limits.h"
#include "swarmcap/body/joint_mapping.h"
#include "swarmcap/body/markers.h"
#include "swarmcap/body/skeleton.h"

namespace swarmcap {

inline constexpr int kNumModelJoints = 14;
inline constexpr int kNumPartitions = 6;

enum ModelJointId : int {
  kRootJoint = 0,
  kLShoulderJoint, kLElbowJoint, kLWristJoint,
  kRShoulderJoint, kRElbowJoint, kRWristJoint,
  kLHipJoint, kLKneeJoint, kLAnkleJoint,
  kRHipJoint, kRKneeJoint, kRAnkleJoint,
  kNeckJoint,
};

// "pelvis", "l_shoulder", ..., "neck" (the mapping's plain keys).
std::string_view ModelJointName(int joint);
// The first parameter of a model joint: 0 for the root (6 parameters, 3
// translations first), 6 + 3 (joint - 1) otherwise (3 rotations).
constexpr int FirstParam(int joint) { return joint == 0 ? 0 : 6 + 3 * (joint - 1); }

enum class LockRule { kRest, kClipMean };
// "rest" / "clip-mean".
const char* LockRuleName(LockRule rule);

enum class LimitsPreset { kNone, kAnatomical };

struct BodyModelOptions {
  // How source joints that the model does not move are fixed. kClipMean
  // needs a motion; without one (or with no usable frame) Build falls back to
  // kRest and BodyModel::lock_rule() says so.
  LockRule lock_rule = LockRule::kClipMean;
  // Leave frame 0 out of the clip mean (set it when the clip's frame 0 is a
  // calibration T-pose: ClipInfo::first_frame_is_tpose).
  bool skip_first_frame = false;
  // Joint limits: a preset, then an optional JSON file on top (joint_limits.h).
  LimitsPreset limits = LimitsPreset::kNone;
  std::string limits_path;

  // False (with a reason in *error when given) for a bad combination.
  bool IsValid(std::string* error) const;
};

// One stage of the partitioned search: data, not code.
struct BodyPartition {
  std::string name;           // torso, left_arm, right_arm, left_leg, right_leg, head
  std::vector<int> params;    // indices into q, ascending
  std::vector<int> joints;    // the model joints whose parameters these are
  std::vector<int> moved_joints;  // joints and all their model descendants, ascending
  std::vector<int> markers;   // markers carried by moved_joints, ascending
  uint32_t moved_joint_mask = 0;  // bit k set for k in moved_joints
};

// A marker of a model built with other markers than the 19
// (BodyModel::WithMarkers): its name, the model joint that carries it and
// its position in that joint's Euler frame (the frame of
// BodyData::joint_rotation), metres.
struct BodyMarker {
  std::string name;
  int joint = -1;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
};

// A source joint held fixed inside the model.
struct LockedJoint {
  std::string name;
  int source_joint = -1;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // locked local rotation
  double angle_rad = 0.0;  // its rotation angle
};

struct BodyData;

class BodyModel {
 public:
  // Builds the model of `skeleton`. `motion` (frames of that skeleton) is
  // used for the kClipMean lock rule. Throws InputError for an unusable
  // mapping, a motion that does not match the skeleton, invalid options or
  // a bad limits file.
  static BodyModel Build(const Skeleton& skeleton, const JointMapping& mapping,
                         const BodyModelOptions& options = {}, const Motion* motion = nullptr);

  // A copy with other joint limits (the geometry, and so BodyData, is shared).
  BodyModel WithLimits(const JointLimits& limits) const;
  // A copy that carries `markers` (1..kMaxMarkers of them, distinct
  // non-empty names, joints in [0, kNumModelJoints)) instead of its
  // markers: a calibrated subject's skin markers. The partitions' marker
  // lists follow (marker -> joint -> partition); the skeleton, parameters
  // and limits are kept. A new model: make its own BodyData. Throws
  // InputError (field "markers") for a list that breaks those rules.
  BodyModel WithMarkers(const std::vector<BodyMarker>& markers) const;

  // Asserts (SWARMCAP_CHECK) that `data` was made for this model.
  void Check(const BodyData& data) const;

  int num_params() const { return kNumBodyParams; }
  const std::string& source_name() const { return source_name_; }
  const JointMapping& mapping() const { return mapping_; }
  LockRule lock_rule() const { return lock_rule_; }
  int num_lock_frames() const { return num_lock_frames_; }  // frames averaged (kClipMean)

  int parent(int joint) const { return parent_[joint]; }
  int source_joint(int joint) const { return source_joint_[joint]; }
  const std::array<int, 3>& axis_order(int joint) const { return axis_order_[joint]; }
  // Joint k's fixed transform from its model parent's frame (k >= 1):
  // rotation and translation through the locked source joints in between.
  const Eigen::Matrix3d& parent_from_joint_rotation(int joint) const { return fixed_rotation_[joint]; }
  const Eigen::Vector3d& parent_from_joint_translation(int joint) const { return offset_[joint]; }
  // A_k, the source joint's axis (the frame of the Euler rotations).
  const Eigen::Matrix3d& euler_frame(int joint) const { return euler_frame_[joint]; }
  // The root's rest orientation (root_rest above).
  const Eigen::Matrix3d& root_rest_rotation() const { return post_[0]; }
  uint32_t subtree_mask(int joint) const { return subtree_mask_[joint]; }
  // The bone of joint k >= 1 in its frame: from its origin to its main child
  // (the next model joint, or the hand / toe / head-top marker).
  const Eigen::Vector3d& bone(int joint) const { return bone_[joint]; }

  // The markers: the 19 of markers.h (builtin_markers()), or those given
  // to WithMarkers, in that order.
  int num_markers() const { return static_cast<int>(marker_joint_.size()); }
  bool builtin_markers() const { return builtin_markers_; }
  const std::vector<std::string>& marker_names() const { return marker_names_; }
  int FindMarker(std::string_view name) const;  // -1 when unknown
  int marker_joint(int marker) const { return marker_joint_[marker]; }
  // The marker in its carrying joint's source frame.
  const Eigen::Vector3d& marker_point(int marker) const { return marker_point_[marker]; }

  // root_tx, root_ty, root_tz, root_ry, root_rx, root_rz, then JOINT_rA for
  // each joint's axes in its axis order (e.g. l_elbow_rx, l_elbow_ry, ...).
  const std::vector<std::string>& param_names() const { return param_names_; }
  int ParamIndex(std::string_view name) const;  // -1 when unknown
  int param_joint(int param) const { return param_joint_[param]; }

  const std::vector<BodyPartition>& partitions() const { return partitions_; }
  int PartitionIndex(std::string_view name) const;  // -1 when unknown

  const std::vector<LockedJoint>& locked_joints() const { return locked_joints_; }

  Eigen::VectorXd RestPose() const { return rest_pose_; }

  const JointLimits& limits() const { return limits_; }
  bool WithinLimits(const Eigen::Ref<const Eigen::VectorXd>& q) const { return limits_.Contains(q); }
  void ClampToLimits(Eigen::VectorXd* q) const { limits_.Clamp(*q); }

  // The layout the kinematics use (kinematics.cc), in Euler frames (see
  // BodyData): E_k = E_parent * euler_pre(k) * R_a R_b R_c, origin_k =
  // origin_parent + E_parent * euler_offset(k), marker = E_k * euler_marker_point
  // + origin_k, and the source joint frame is E_k * euler_post(k).
  const Eigen::Matrix3d& euler_pre(int joint) const { return euler_pre_[joint]; }
  const Eigen::Vector3d& euler_offset(int joint) const { return euler_offset_[joint]; }
  const Eigen::Vector3d& euler_marker_point(int marker) const { return euler_marker_point_[marker]; }
  const Eigen::Matrix3d& euler_post(int joint) const { return post_[joint]; }
  int id() const { return id_; }

 private:
  BodyModel() = default;

  std::string source_name_;
  JointMapping mapping_;
  LockRule lock_rule_ = LockRule::kRest;
  int num_lock_frames_ = 0;
  std::array<int, kNumModelJoints> parent_{};
  std::array<int, kNumModelJoints> source_joint_{};
  std::array<std::array<int, 3>, kNumModelJoints> axis_order_{};
  std::array<Eigen::Matrix3d, kNumModelJoints> fixed_rotation_;
  std::array<Eigen::Vector3d, kNumModelJoints> offset_;
  std::array<Eigen::Matrix3d, kNumModelJoints> euler_frame_;
  std::array<Eigen::Vector3d, kNumModelJoints> bone_;
  // world_R_source_joint = world_R_source_parent * pre * R_a R_b R_c * post,
  // and the same folded into Euler frames (euler_*).
  std::array<Eigen::Matrix3d, kNumModelJoints> pre_;
  std::array<Eigen::Matrix3d, kNumModelJoints> post_;
  std::array<Eigen::Matrix3d, kNumModelJoints> euler_pre_;
  std::array<Eigen::Vector3d, kNumModelJoints> euler_offset_;
  std::vector<Eigen::Vector3d> euler_marker_point_;
  std::array<uint32_t, kNumModelJoints> subtree_mask_{};
  std::vector<int> marker_joint_;
  std::vector<Eigen::Vector3d> marker_point_;
  std::vector<std::string> marker_names_;
  bool builtin_markers_ = true;
  std::array<int, kNumBodyParams> param_joint_{};
  std::vector<std::string> param_names_;
  std::vector<BodyPartition> partitions_;
  std::vector<LockedJoint> locked_joints_;
  Eigen::VectorXd rest_pose_;
  JointLimits limits_;
  int id_ = -1;
};

// Per-thread workspace of the kinematics: everything a forward pass
// computes, sized once for the model (no heap afterwards). Make one per
// thread per model.
struct BodyData {
  explicit BodyData(const BodyModel& model) : markers(3, model.num_markers()), model_id(model.id()) {}

  // World frame of each model joint. The rotation is that of the joint's
  // Euler frame: its source joint's frame times A_k (ASF's C frame; the
  // source frame itself for BVH), and for the root Ry Rx Rz(q[3..5]) (the
  // pelvis frame times root_rest^T; the pelvis frame when it is the source
  // root). SourceJointRotation() gives the source frame.
  std::array<Eigen::Matrix3d, kNumModelJoints> joint_rotation;  // world_from_joint rotation
  std::array<Eigen::Vector3d, kNumModelJoints> joint_origin;    // world position, metres
  // Column f: the world axis of Euler factor f of the joint (for Jacobians).
  std::array<Eigen::Matrix3d, kNumModelJoints> joint_axes;
  // The model's markers (BodyModel::num_markers(): the 19, or a subject's),
  // world frame, metres.
  Eigen::Matrix3Xd markers;

  int model_id = -1;
};

// Builds the model from a clip: kClipMean over its motion, skipping frame
// 0 when info says it is a T-pose (in addition to options.skip_first_frame).
BodyModel BuildBodyModel(const MotionClip& clip, const JointMapping& mapping,
                         BodyModelOptions options = {});

}  // namespace swarmcap
