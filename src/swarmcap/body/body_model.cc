#include "swarmcap/body/body_model.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>

#include <Eigen/SVD>
#include <fmt/format.h>

#include "swarmcap/body/kinematics.h"
#include "swarmcap/geometry/rotation.h"
#include "swarmcap/util/error.h"

namespace swarmcap {
namespace {

constexpr std::array<std::string_view, kNumModelJoints> kModelJointNames = {
    "pelvis", "l_shoulder", "l_elbow", "l_wrist", "r_shoulder", "r_elbow", "r_wrist",
    "l_hip",  "l_knee",     "l_ankle", "r_hip",   "r_knee",     "r_ankle", "neck"};
constexpr std::array<int, kNumModelJoints> kModelParent = {-1, 0, 1, 2, 0, 4, 5, 0, 7, 8, 0, 10, 11, 0};

struct PartitionDef {
  const char* name;
  std::array<int, 3> joints;  // -1 = none
};
constexpr std::array<PartitionDef, kNumPartitions> kPartitions = {{
    {"torso", {kRootJoint, -1, -1}},
    {"left_arm", {kLShoulderJoint, kLElbowJoint, kLWristJoint}},
    {"right_arm", {kRShoulderJoint, kRElbowJoint, kRWristJoint}},
    {"left_leg", {kLHipJoint, kLKneeJoint, kLAnkleJoint}},
    {"right_leg", {kRHipJoint, kRKneeJoint, kRAnkleJoint}},
    {"head", {kNeckJoint, -1, -1}},
}};

// The point a joint's bone points at (its "main child"): another model
// joint's origin, or a marker.
struct MainChild {
  int joint = -1;
  int marker = -1;
};
MainChild MainChildOf(int joint) {
  switch (joint) {
    case kLShoulderJoint: return {kLElbowJoint, -1};
    case kLElbowJoint: return {kLWristJoint, -1};
    case kLWristJoint: return {-1, kLHand};
    case kRShoulderJoint: return {kRElbowJoint, -1};
    case kRElbowJoint: return {kRWristJoint, -1};
    case kRWristJoint: return {-1, kRHand};
    case kLHipJoint: return {kLKneeJoint, -1};
    case kLKneeJoint: return {kLAnkleJoint, -1};
    case kLAnkleJoint: return {-1, kLToe};
    case kRHipJoint: return {kRKneeJoint, -1};
    case kRKneeJoint: return {kRAnkleJoint, -1};
    case kRAnkleJoint: return {-1, kRToe};
    case kNeckJoint: return {-1, kHeadTop};
    default: return {};
  }
}

std::atomic<int> g_next_model_id{0};

// The locked local transform of every source joint.
struct Locks {
  std::vector<Eigen::Matrix3d> rotation;
  std::vector<Eigen::Vector3d> translation;
  LockRule rule = LockRule::kRest;
  int frames = 0;
};

Eigen::Matrix3d ProjectToRotation(const Eigen::Matrix3d& m) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

Locks ComputeLocks(const Skeleton& s, const BodyModelOptions& options, const Motion* motion) {
  const size_t n = s.joints.size();
  Locks locks;
  locks.rotation.assign(n, Eigen::Matrix3d::Identity());
  locks.translation.resize(n);
  // At rest a position channel of a non-root joint holds its OFFSET component
  // (Skeleton::RestFrame), not 0: the bone keeps its length.
  const Eigen::VectorXd rest = s.RestFrame();
  for (size_t j = 0; j < n; ++j) locks.translation[j] = JointLocalTransform(s.joints[j], rest).translation();

  if (options.lock_rule != LockRule::kClipMean || motion == nullptr) return locks;
  const int first = options.skip_first_frame ? 1 : 0;
  const int frames = motion->num_frames() - first;
  if (frames <= 0) return locks;

  std::vector<Eigen::Matrix3d> sum(n, Eigen::Matrix3d::Zero());
  Eigen::VectorXd mean_frame = Eigen::VectorXd::Zero(s.num_channels);
  Eigen::VectorXd frame(s.num_channels);
  for (int f = first; f < motion->num_frames(); ++f) {
    frame = motion->values.row(f).transpose();
    mean_frame += frame;
    for (size_t j = 0; j < n; ++j) sum[j] += JointLocalTransform(s.joints[j], frame).linear();
  }
  mean_frame /= frames;
  for (size_t j = 0; j < n; ++j) {
    locks.rotation[j] = ProjectToRotation(sum[j] / frames);
    locks.translation[j] = JointLocalTransform(s.joints[j], mean_frame).translation();
  }
  locks.rule = LockRule::kClipMean;
  locks.frames = frames;
  return locks;
}

Eigen::Isometry3d LockedTransform(const Locks& locks, int j, bool with_rotation) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = locks.translation[j];
  if (with_rotation) t.linear() = locks.rotation[j];
  return t;
}

// Source joints strictly below `ancestor` down to `joint` (inclusive), top first.
std::vector<int> PathBelow(const Skeleton& s, int ancestor, int joint) {
  std::vector<int> path;
  for (int j = joint; j != ancestor; j = s.joints[j].parent) {
    SWARMCAP_CHECK_MSG(j >= 0, "joint is not below its model parent (mapping not validated?)");
    path.push_back(j);
  }
  return {path.rbegin(), path.rend()};
}

char AxisLetter(int axis) { return "xyz"[axis]; }

}  // namespace

std::string_view ModelJointName(int joint) {
  SWARMCAP_CHECK(joint >= 0 && joint < kNumModelJoints);
  return kModelJointNames[joint];
}

const char* LockRuleName(LockRule rule) {
  switch (rule) {
    case LockRule::kRest: return "rest";
    case LockRule::kClipMean: return "clip-mean";
  }
  return "?";
}

bool BodyModelOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (lock_rule != LockRule::kRest && lock_rule != LockRule::kClipMean) {
    return fail("lock_rule must be kRest or kClipMean");
  }
  if (limits != LimitsPreset::kNone && limits != LimitsPreset::kAnatomical) {
    return fail("limits must be kNone or kAnatomical");
  }
  if (!limits_path.empty() && !std::filesystem::is_regular_file(limits_path)) {
    return fail("limits_path '" + limits_path + "' is not a file");
  }
  if (error) error->clear();
  return true;
}

BodyModel BodyModel::Build(const Skeleton& skeleton, const JointMapping& mapping,
                           const BodyModelOptions& options, const Motion* motion) {
  if (std::string why; !options.IsValid(&why)) {
    throw InputError(skeleton.name, 0, "body model options", why);
  }
  if (const std::vector<std::string> problems = MappingProblems(skeleton, mapping);
      !problems.empty()) {
    std::string msg;
    for (const auto& p : problems) msg += (msg.empty() ? "" : "; ") + p;
    throw InputError(skeleton.name, 0, "joint mapping", msg);
  }
  if (motion != nullptr && motion->values.cols() != skeleton.num_channels) {
    throw InputError(skeleton.name, 0, "motion",
                     "the motion has " + std::to_string(motion->values.cols()) +
                         " channels per frame but the skeleton has " +
                         std::to_string(skeleton.num_channels));
  }

  BodyModel model;
  model.source_name_ = skeleton.name;
  model.mapping_ = mapping;
  const Locks locks = ComputeLocks(skeleton, options, motion);
  model.lock_rule_ = locks.rule;
  model.num_lock_frames_ = locks.frames;

  for (int k = 0; k < kNumModelJoints; ++k) {
    model.parent_[k] = kModelParent[k];
    model.source_joint_[k] = skeleton.FindJoint(mapping.source.at(std::string(kModelJointNames[k])));
  }
  std::vector<bool> is_locked(skeleton.joints.size(), false);
  auto lock = [&](int j) { is_locked[j] = true; };

  // Root: the pelvis frame at rest, through its (locked) source ancestors.
  {
    const int pelvis = model.source_joint_[0];
    Eigen::Isometry3d world_from_parent = Eigen::Isometry3d::Identity();
    for (int j : PathBelow(skeleton, -1, pelvis)) {
      if (j == pelvis) break;
      world_from_parent = world_from_parent * LockedTransform(locks, j, true);
      lock(j);
    }
    model.fixed_rotation_[0] = Eigen::Matrix3d::Identity();
    model.offset_[0] = Eigen::Vector3d::Zero();
    model.euler_frame_[0] = Eigen::Matrix3d::Identity();
    model.pre_[0] = Eigen::Matrix3d::Identity();
    model.post_[0] = world_from_parent.linear();
    model.axis_order_[0] = {1, 0, 2};
    model.bone_[0] = Eigen::Vector3d::Zero();
    model.rest_pose_ = Eigen::VectorXd::Zero(kNumBodyParams);
    model.rest_pose_.head<3>() = world_from_parent * locks.translation[pelvis];
  }
  // Joints: fixed transforms through the locked joints in between.
  for (int k = 1; k < kNumModelJoints; ++k) {
    const int s_k = model.source_joint_[k];
    const int s_p = model.source_joint_[model.parent_[k]];
    Eigen::Isometry3d parent_from_joint = Eigen::Isometry3d::Identity();
    for (int j : PathBelow(skeleton, s_p, s_k)) {
      parent_from_joint = parent_from_joint * LockedTransform(locks, j, j != s_k);
      if (j != s_k) lock(j);
    }
    const Eigen::Matrix3d& a = skeleton.joints[s_k].axis;
    model.fixed_rotation_[k] = parent_from_joint.linear();
    model.offset_[k] = parent_from_joint.translation();
    model.euler_frame_[k] = a;
    model.pre_[k] = parent_from_joint.linear() * a;
    model.post_[k] = a.transpose();
  }
  // Markers: fixed points in the carrying joint's frame.
  model.marker_joint_.assign(kNumMarkers, 0);
  model.marker_point_.assign(kNumMarkers, Eigen::Vector3d::Zero());
  model.euler_marker_point_.assign(kNumMarkers, Eigen::Vector3d::Zero());
  model.marker_names_.assign(kMarkerNames.begin(), kMarkerNames.end());
  model.builtin_markers_ = true;
  for (int m = 0; m < kNumMarkers; ++m) {
    const std::string key(MarkerMappingKey(m));
    const int e = skeleton.FindJoint(mapping.source.at(key));
    int carrier = -1;
    for (int j = e; j >= 0 && carrier < 0; j = skeleton.joints[j].parent) {
      for (int k = 0; k < kNumModelJoints; ++k) {
        if (model.source_joint_[k] == j) carrier = k;
      }
    }
    SWARMCAP_CHECK(carrier >= 0);
    model.marker_joint_[m] = carrier;
    if (!IsEndKey(key)) {
      SWARMCAP_CHECK(e == model.source_joint_[carrier]);
      model.marker_point_[m] = Eigen::Vector3d::Zero();
      continue;
    }
    Eigen::Isometry3d joint_from_e = Eigen::Isometry3d::Identity();
    for (int j : PathBelow(skeleton, model.source_joint_[carrier], e)) {
      joint_from_e = joint_from_e * LockedTransform(locks, j, true);
      lock(j);
    }
    model.marker_point_[m] = joint_from_e * (*skeleton.JointEnd(e));
  }
  // The same, folded into Euler frames for the kinematics.
  model.euler_pre_[0] = Eigen::Matrix3d::Identity();
  model.euler_offset_[0] = Eigen::Vector3d::Zero();
  for (int k = 1; k < kNumModelJoints; ++k) {
    const Eigen::Matrix3d& parent_post = model.post_[model.parent_[k]];
    model.euler_pre_[k] = parent_post * model.pre_[k];
    model.euler_offset_[k] = parent_post * model.offset_[k];
  }
  for (int m = 0; m < kNumMarkers; ++m) {
    model.euler_marker_point_[m] = model.post_[model.marker_joint_[m]] * model.marker_point_[m];
  }
  for (size_t j = 0; j < skeleton.joints.size(); ++j) {
    if (!is_locked[j]) continue;
    LockedJoint l;
    l.name = skeleton.joints[j].name;
    l.source_joint = static_cast<int>(j);
    l.rotation = locks.rotation[j];
    l.angle_rad = Eigen::AngleAxisd(l.rotation).angle();
    model.locked_joints_.push_back(std::move(l));
  }
  // Euler axis orders: the middle axis along the bone.
  for (int k = 1; k < kNumModelJoints; ++k) {
    const MainChild c = MainChildOf(k);
    const Eigen::Vector3d bone = c.joint >= 0 ? model.offset_[c.joint] : model.marker_point_[c.marker];
    model.bone_[k] = bone;
    int middle = 1;
    if (bone.norm() > 1e-9) (model.euler_frame_[k].transpose() * bone).cwiseAbs().maxCoeff(&middle);
    const int first = middle == 0 ? 1 : 0;
    const int last = 3 - middle - first;
    model.axis_order_[k] = {first, middle, last};
  }
  // Parameters.
  model.param_names_ = {"root_tx", "root_ty", "root_tz", "root_ry", "root_rx", "root_rz"};
  for (int p = 0; p < 6; ++p) model.param_joint_[p] = 0;
  for (int k = 1; k < kNumModelJoints; ++k) {
    for (int f = 0; f < 3; ++f) {
      model.param_names_.push_back(std::string(kModelJointNames[k]) + "_r" +
                                   AxisLetter(model.axis_order_[k][f]));
      model.param_joint_[FirstParam(k) + f] = k;
    }
  }
  // Subtrees and partitions.
  for (int k = kNumModelJoints - 1; k >= 0; --k) {
    model.subtree_mask_[k] |= 1u << k;
    if (model.parent_[k] >= 0) model.subtree_mask_[model.parent_[k]] |= model.subtree_mask_[k];
  }
  for (const PartitionDef& def : kPartitions) {
    BodyPartition part;
    part.name = def.name;
    for (int k : def.joints) {
      if (k < 0) continue;
      part.joints.push_back(k);
      const int n = k == 0 ? 6 : 3;
      for (int f = 0; f < n; ++f) part.params.push_back(FirstParam(k) + f);
      part.moved_joint_mask |= model.subtree_mask_[k];
    }
    for (int k = 0; k < kNumModelJoints; ++k) {
      if (part.moved_joint_mask & (1u << k)) part.moved_joints.push_back(k);
    }
    for (int m = 0; m < kNumMarkers; ++m) {
      if (part.moved_joint_mask & (1u << model.marker_joint_[m])) part.markers.push_back(m);
    }
    model.partitions_.push_back(std::move(part));
  }
  model.id_ = g_next_model_id.fetch_add(1);

  // Limits (they need the finished geometry).
  if (options.limits == LimitsPreset::kAnatomical) model.limits_ = AnatomicalLimits(model);
  if (!options.limits_path.empty()) {
    model.limits_ = ReadJointLimits(options.limits_path, model, model.limits_);
  }
  return model;
}

BodyModel BodyModel::WithLimits(const JointLimits& limits) const {
  BodyModel copy = *this;
  copy.limits_ = limits;
  return copy;
}

BodyModel BodyModel::WithMarkers(const std::vector<BodyMarker>& markers) const {
  const int n = static_cast<int>(markers.size());
  if (n < 1 || n > kMaxMarkers) {
    throw InputError("", 0, "markers", fmt::format("a body model carries 1..{} markers, not {}", kMaxMarkers, n));
  }
  BodyModel copy = *this;
  copy.builtin_markers_ = false;
  copy.marker_names_.clear();
  copy.marker_joint_.clear();
  copy.marker_point_.clear();
  copy.euler_marker_point_.clear();
  for (const BodyMarker& m : markers) {
    if (m.name.empty()) throw InputError("", 0, "markers", "a marker without a name");
    if (std::find(copy.marker_names_.begin(), copy.marker_names_.end(), m.name) != copy.marker_names_.end()) {
      throw InputError("", 0, "markers", fmt::format("marker '{}' is given twice", m.name));
    }
    if (m.joint < 0 || m.joint >= kNumModelJoints) {
      throw InputError("", 0, "markers", fmt::format("marker '{}': joint {} is not a model joint", m.name, m.joint));
    }
    if (!m.point.allFinite()) throw InputError("", 0, "markers", fmt::format("marker '{}': a non-finite offset", m.name));
    copy.marker_names_.push_back(m.name);
    copy.marker_joint_.push_back(m.joint);
    copy.euler_marker_point_.push_back(m.point);
    copy.marker_point_.push_back(post_[m.joint].transpose() * m.point);  // the source joint's frame
  }
  for (BodyPartition& part : copy.partitions_) {
    part.markers.clear();
    for (int m = 0; m < n; ++m) {
      if (part.moved_joint_mask & (1u << copy.marker_joint_[m])) part.markers.push_back(m);
    }
  }
  copy.id_ = g_next_model_id.fetch_add(1);
  return copy;
}

int BodyModel::FindMarker(std::string_view name) const {
  for (size_t i = 0; i < marker_names_.size(); ++i) {
    if (marker_names_[i] == name) return static_cast<int>(i);
  }
  return -1;
}

void BodyModel::Check(const BodyData& data) const {
  SWARMCAP_CHECK_MSG(data.model_id == id_, "BodyData was made for another BodyModel");
}

int BodyModel::ParamIndex(std::string_view name) const {
  for (size_t i = 0; i < param_names_.size(); ++i) {
    if (param_names_[i] == name) return static_cast<int>(i);
  }
  return -1;
}

int BodyModel::PartitionIndex(std::string_view name) const {
  for (size_t i = 0; i < partitions_.size(); ++i) {
    if (partitions_[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

BodyModel BuildBodyModel(const MotionClip& clip, const JointMapping& mapping,
                         BodyModelOptions options) {
  options.skip_first_frame = options.skip_first_frame || clip.info.first_frame_is_tpose;
  return BodyModel::Build(clip.skeleton, mapping, options, &clip.motion);
}

}  // namespace swarmcap
