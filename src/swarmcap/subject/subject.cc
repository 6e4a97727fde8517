#include "swarmcap/subject/subject.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <set>

#include <ceres/ceres.h>
#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "swarmcap/body/builtin_skeleton.h"
#include "swarmcap/body/joint_mapping.h"
#include "swarmcap/body/kinematics.h"
#include "swarmcap/body/up_axis.h"
#include "swarmcap/geometry/rigid.h"
#include "swarmcap/geometry/rotation.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/json.h"
#include "swarmcap/util/text.h"

namespace swarmcap {
namespace {

constexpr int kNumScaledBones = kNumModelJoints - 1;  // bone k = joint k's offset from its model parent

int ModelJointIndex(std::string_view name) {
  for (int k = 0; k < kNumModelJoints; ++k) {
    if (ModelJointName(k) == name) return k;
  }
  return -1;
}

BodyModel BuiltinRestModel(const Skeleton& skeleton) {
  BodyModelOptions bo;
  bo.lock_rule = LockRule::kRest;
  return BodyModel::Build(skeleton, MapSkeleton(skeleton), bo);
}

const BodyModel& BuiltinModel() {
  static const BodyModel model = BuiltinRestModel(BuiltinSkeleton());
  return model;
}

// The constants of the model's kinematics (kinematics.cc) that the templated
// forward pass below needs, and each joint's chain from the root.
struct Chain {
  std::array<int, kNumModelJoints> parent{};
  std::array<Eigen::Matrix3d, kNumModelJoints> pre;
  std::array<Eigen::Vector3d, kNumModelJoints> offset;
  std::array<std::array<int, 3>, kNumModelJoints> order{};
  std::array<std::vector<int>, kNumModelJoints> path;  // root ... joint
  std::array<Eigen::Matrix3d, kNumModelJoints> rest_rotation;  // Euler frame at the rest pose
  std::array<bool, kNumModelJoints> root_child{};  // the bone is a free 3-D offset in the root's frame

  explicit Chain(const BodyModel& model) {
    for (int k = 0; k < kNumModelJoints; ++k) {
      parent[k] = model.parent(k);
      pre[k] = k == 0 ? Eigen::Matrix3d::Identity() : model.euler_pre(k);
      offset[k] = k == 0 ? Eigen::Vector3d::Zero() : model.euler_offset(k);
      order[k] = model.axis_order(k);
      root_child[k] = k > 0 && model.parent(k) == kRootJoint;
      for (int j = k; j >= 0; j = model.parent(j)) path[k].insert(path[k].begin(), j);
    }
    BodyData data(model);
    Eigen::VectorXd q = model.RestPose();
    q.head<3>().setZero();
    ForwardKinematics(model, q, &data);
    for (int k = 0; k < kNumModelJoints; ++k) rest_rotation[k] = data.joint_rotation[k];
  }
};

// The bones' parameters: a bone from the root (hips, shoulders, neck: where
// the joint centre sits in the pelvis and trunk) is a free 3-D offset in the
// root's frame; a limb bone is a scale of the built-in bone.
struct BoneParams {
  std::array<double, kNumScaledBones> scale;
  std::array<Eigen::Vector3d, kNumModelJoints> offset;
  explicit BoneParams(const Chain& c) {
    scale.fill(1.0);
    for (int k = 0; k < kNumModelJoints; ++k) offset[k] = c.offset[k];
  }
  double* Block(const Chain& c, int k) { return c.root_child[k] ? offset[k].data() : &scale[k - 1]; }
  const double* Block(const Chain& c, int k) const { return c.root_child[k] ? offset[k].data() : &scale[k - 1]; }
  static int BlockSize(const Chain& c, int k) { return c.root_child[k] ? 3 : 1; }
};

template <typename T>
void RotateColumns(Eigen::Matrix<T, 3, 3>& m, int axis, const T& angle) {
  using std::cos;
  using std::sin;
  const int j = axis == 2 ? 0 : axis + 1;
  const int k = axis == 0 ? 2 : axis - 1;
  const T s = sin(angle), c = cos(angle);
  const Eigen::Matrix<T, 3, 1> cj = m.col(j);
  const Eigen::Matrix<T, 3, 1> ck = m.col(k);
  m.col(j) = c * cj + s * ck;
  m.col(k) = c * ck - s * cj;
}

// World frame (Euler frame rotation and origin) of `joint` from its chain's
// blocks: params[0] the root's 6 pose values, params[i] (1 <= i <= L) the 3
// angles of path[i], params[L + i] the bone of path[i] (BoneParams).
template <typename T>
void ChainFrame(const Chain& c, int joint, T const* const* params, Eigen::Matrix<T, 3, 3>* rot,
                Eigen::Matrix<T, 3, 1>* origin) {
  const std::vector<int>& path = c.path[joint];
  const int len = static_cast<int>(path.size()) - 1;
  const T* root = params[0];
  Eigen::Matrix<T, 3, 3> m = Eigen::Matrix<T, 3, 3>::Identity();
  Eigen::Matrix<T, 3, 1> o(root[0], root[1], root[2]);
  for (int f = 0; f < 3; ++f) RotateColumns(m, c.order[0][f], root[3 + f]);
  for (int i = 1; i <= len; ++i) {
    const int k = path[i];
    const T* bone = params[len + i];
    if (c.root_child[k]) {
      o += m * Eigen::Matrix<T, 3, 1>(bone[0], bone[1], bone[2]);
    } else {
      o += m * (c.offset[k].cast<T>() * bone[0]);
    }
    m = (m * c.pre[k].cast<T>()).eval();
    for (int f = 0; f < 3; ++f) RotateColumns(m, c.order[k][f], params[i][f]);
  }
  *rot = m;
  *origin = o;
}

// The chain's blocks of pose q and bones (the layout of ChainFrame).
std::vector<double*> ChainBlocks(const Chain& c, int joint, double* q, BoneParams* bones) {
  const std::vector<int>& path = c.path[joint];
  std::vector<double*> blocks{q};
  for (size_t i = 1; i < path.size(); ++i) blocks.push_back(q + FirstParam(path[i]));
  for (size_t i = 1; i < path.size(); ++i) blocks.push_back(bones->Block(c, path[i]));
  return blocks;
}

// Joint frame for doubles.
void JointFrame(const Chain& c, int joint, const double* q, const BoneParams& bones, Eigen::Matrix3d* rot,
                Eigen::Vector3d* origin) {
  std::vector<double*> blocks = ChainBlocks(c, joint, const_cast<double*>(q), const_cast<BoneParams*>(&bones));
  ChainFrame<double>(c, joint, blocks.data(), rot, origin);
}

// One recorded marker sample: model marker (offset in its joint's Euler
// frame) minus the recording, in metres. Its parameter blocks are those of
// the joint's chain only: params[0] the root's 6 pose values, params[i]
// (1 <= i <= L) the 3 angles of path[i], params[L + i] the scale of bone
// path[i], params[2 L + 1] the offset.
struct ChainResidual {
  const Chain* chain;
  int joint;
  Eigen::Vector3d measured;
  template <typename T>
  bool operator()(T const* const* params, T* r) const {
    const int len = static_cast<int>(chain->path[joint].size()) - 1;
    Eigen::Matrix<T, 3, 3> m;
    Eigen::Matrix<T, 3, 1> o;
    ChainFrame(*chain, joint, params, &m, &o);
    const Eigen::Matrix<T, 3, 1> x = m * Eigen::Map<const Eigen::Matrix<T, 3, 1>>(params[2 * len + 1]) + o;
    for (int i = 0; i < 3; ++i) r[i] = x[i] - T(measured[i]);
    return true;
  }
};

// Adds one sample's residual over its chain's blocks of pose q (45 values),
// bones and the marker's offset (3).
void AddMarkerResidual(ceres::Problem* problem, const Chain& chain, int joint, const Eigen::Vector3d& measured,
                       ceres::LossFunction* loss, double* q, BoneParams* bones, double* offset) {
  auto* cost = new ceres::DynamicAutoDiffCostFunction<ChainResidual, 8>(new ChainResidual{&chain, joint, measured});
  const std::vector<int>& path = chain.path[joint];
  std::vector<double*> blocks = ChainBlocks(chain, joint, q, bones);
  cost->AddParameterBlock(6);
  for (size_t i = 1; i < path.size(); ++i) cost->AddParameterBlock(3);
  for (size_t i = 1; i < path.size(); ++i) cost->AddParameterBlock(BoneParams::BlockSize(chain, path[i]));
  blocks.push_back(offset);
  cost->AddParameterBlock(3);
  cost->SetNumResiduals(3);
  problem->AddResidualBlock(cost, loss, blocks);
}

// Holds every bone block of the problem constant.
void HoldBones(const Chain& chain, BoneParams* bones, ceres::Problem* problem) {
  for (int k = 1; k < kNumModelJoints; ++k) {
    if (problem->HasParameterBlock(bones->Block(chain, k))) problem->SetParameterBlockConstant(bones->Block(chain, k));
  }
}

// The model marker for pose q, scales and offset (doubles).
Eigen::Vector3d ModelMarker(const Chain& chain, int joint, const double* q, const BoneParams& bones,
                            const Eigen::Vector3d& offset) {
  Eigen::Matrix3d r;
  Eigen::Vector3d o;
  JointFrame(chain, joint, q, bones, &r, &o);
  return r * offset + o;
}

struct OffsetPrior {
  Eigen::Vector3d start;
  double inv_sd;
  template <typename T>
  bool operator()(const T* offset, T* r) const {
    for (int i = 0; i < 3; ++i) r[i] = (offset[i] - T(start[i])) * T(inv_sd);
    return true;
  }
};

struct ScalePrior {
  double inv_sd;
  template <typename T>
  bool operator()(const T* scales, T* r) const {
    r[0] = (scales[0] - T(1.0)) * T(inv_sd);
    return true;
  }
};

struct Sample {
  int frame;   // index into the used frames
  int marker;  // index into the subject's markers
  Eigen::Vector3d x;
};



ceres::Solver::Options SolverOptions(int max_iterations) {
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.sparse_linear_algebra_library_type = ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)
                                              ? ceres::SUITE_SPARSE
                                              : ceres::EIGEN_SPARSE;
  so.max_num_iterations = max_iterations;
  so.num_threads = 1;  // deterministic
  so.logging_type = ceres::SILENT;
  so.function_tolerance = 1e-10;
  so.parameter_tolerance = 1e-10;
  return so;
}

nlohmann::json Matrix3ToJson(const Eigen::Matrix3d& m) {
  nlohmann::json j = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) j.push_back({m(r, 0), m(r, 1), m(r, 2)});
  return j;
}

}  // namespace

bool SubjectCalibrationOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (frame_end >= 0 && frame_begin >= 0 && frame_end <= frame_begin) return fail("--frames A:B needs B > A");
  if (max_frames < 1 || max_frames > 10000) return fail("the calibration uses 1..10000 frames");
  if (!(offset_prior_m > 0 && offset_prior_m <= 1.0)) return fail("the offset prior must be in (0, 1] m");
  if (!(scale_prior > 0 && scale_prior <= 10.0)) return fail("the scale prior must be in (0, 10]");
  if (!(robust_m > 0 && robust_m <= 1.0)) return fail("the robust scale must be in (0, 1] m");
  if (max_iterations < 1 || max_iterations > 10000) return fail("iterations must be in 1..10000");
  if (!(extra_rms_m >= 0 && extra_rms_m <= 0.1)) return fail("the extra points' RMS must be in [0, 100] mm");
  if (!(extra_min_share > 0 && extra_min_share <= 1.0)) return fail("the extra points' share of frames must be in (0, 1]");
  return true;
}

int Subject::FindMarker(const std::string& label) const {
  const std::string plain = StripSubjectPrefix(label);
  for (size_t i = 0; i < markers.size(); ++i) {
    if (markers[i].label == plain) return static_cast<int>(i);
  }
  return -1;
}

double Subject::BoneLength(int joint) const {
  SWARMCAP_CHECK(joint >= 1 && joint < kNumModelJoints);
  return bone_offset[joint].norm();
}

Skeleton SubjectSkeleton(const Subject& subject) {
  Skeleton skeleton = BuiltinSkeleton();
  const BodyModel& model = BuiltinModel();
  // The built-in skeleton's joints between two model joints are locked at
  // rest (identity), so a model bone is the sum of their OFFSETs.
  for (int k = 1; k < kNumModelJoints; ++k) {
    const int stop = model.source_joint(model.parent(k));
    if (model.parent(k) == kRootJoint) {
      Eigen::Vector3d others = Eigen::Vector3d::Zero();
      for (int j = skeleton.joints[model.source_joint(k)].parent; j >= 0 && j != stop; j = skeleton.joints[j].parent) {
        others += skeleton.joints[j].offset;
      }
      skeleton.joints[model.source_joint(k)].offset = subject.bone_offset[k] - others;
      continue;
    }
    for (int j = model.source_joint(k); j >= 0 && j != stop; j = skeleton.joints[j].parent) {
      skeleton.joints[j].offset *= subject.bone_scale[k];
    }
  }
  return skeleton;
}

BodyModel SubjectBodyModel(const Subject& subject) { return BuiltinRestModel(SubjectSkeleton(subject)); }

BodyModel SubjectMarkerModel(const Subject& subject) {
  const int n = static_cast<int>(subject.markers.size());
  if (n < 1 || n > kMaxMarkers) {
    throw InputError("subject.json", 0, "markers",
                     fmt::format("subject {} has {} markers; a model carries 1..{}", QuoteInput(subject.name), n,
                                 kMaxMarkers));
  }
  const BodyModel base = SubjectBodyModel(subject);
  const Chain chain(base);
  std::vector<BodyMarker> markers;
  markers.reserve(subject.markers.size());
  for (const SubjectMarker& m : subject.markers) {
    SWARMCAP_CHECK(m.joint >= 0 && m.joint < kNumModelJoints);
    // The offset is in the body-aligned rest frame; the model wants the
    // joint's Euler frame (as SubjectMarkerPositions).
    markers.push_back({m.label, m.joint, chain.rest_rotation[m.joint].transpose() * m.offset_m});
  }
  return base.WithMarkers(markers);
}

MarkerSet BestBuiltinMarkerSet(const C3dData& data) {
  const std::vector<C3dPointKind> kinds = ClassifyPoints(data);
  std::vector<std::string> labels;
  for (int p = 0; p < data.num_points; ++p) {
    if (kinds[p] == C3dPointKind::kMarker) labels.push_back(data.labels[p]);
  }
  return BestBuiltinMarkerSet(labels);
}

Subject SubjectFromMarkerSet(const MarkerSet& markers, const std::string& name) {
  Subject s;
  s.name = name;
  s.source = markers.source;
  s.marker_set = markers.name;
  s.method = "imported";
  s.bone_scale.fill(1.0);
  for (int k = 1; k < kNumModelJoints; ++k) s.bone_offset[k] = BuiltinModel().euler_offset(k);
  for (const MarkerSetEntry& e : markers.markers) {
    const int joint = ModelJointIndex(e.segment);
    if (joint < 0) {
      s.unmatched_labels.push_back(e.label);
      continue;
    }
    SubjectMarker m;
    m.label = e.label;
    m.joint = joint;
    m.offset_m = e.offset_m;
    s.markers.push_back(m);
  }
  return s;
}

Eigen::Matrix3Xd SubjectMarkerPositions(const Subject& subject, const BodyModel& model, const Eigen::VectorXd& q) {
  SWARMCAP_CHECK(q.size() == kNumBodyParams);
  BodyData data(model);
  ForwardKinematics(model, q, &data);
  const Chain chain(model);
  Eigen::Matrix3Xd out(3, static_cast<Eigen::Index>(subject.markers.size()));
  for (size_t i = 0; i < subject.markers.size(); ++i) {
    const int k = subject.markers[i].joint;
    const Eigen::Vector3d local = chain.rest_rotation[k].transpose() * subject.markers[i].offset_m;
    out.col(static_cast<Eigen::Index>(i)) = data.joint_rotation[k] * local + data.joint_origin[k];
  }
  return out;
}

namespace {

// The extra points (Subject::extra_markers): each unlabelled trajectory
// recorded in enough of the frames used, placed in every model segment's
// frame of the solved poses; the segment where it moves least is its own
// when it moves less than options.extra_rms_m there. At most kMaxMarkers,
// the steadiest.
void FindExtraMarkers(const C3dData& data, const std::vector<C3dPointKind>& kinds, const std::vector<int>& frames,
                      const Chain& chain, const BoneParams& bones, const std::vector<Eigen::VectorXd>& poses,
                      const SubjectCalibrationOptions& options, Subject* subject) {
  if (!(options.extra_rms_m > 0.0)) return;
  const double mpu = data.MetresPerUnit();
  const int num_frames = static_cast<int>(frames.size());
  std::vector<SubjectMarker> found;
  for (int p = 0; p < data.num_points; ++p) {
    if (kinds[p] != C3dPointKind::kUnlabelled) continue;
    std::vector<std::pair<int, Eigen::Vector3d>> x;  // (frame used, model axes, metres)
    for (int fi = 0; fi < num_frames; ++fi) {
      if (data.Missing(frames[fi], p)) continue;
      const size_t s = data.Index(frames[fi], p);
      const Eigen::Vector3d lab(data.xyz[3 * s], data.xyz[3 * s + 1], data.xyz[3 * s + 2]);
      x.emplace_back(fi, subject->world_from_lab * (mpu * lab));
    }
    if (x.size() < 3 || static_cast<double>(x.size()) < options.extra_min_share * num_frames) continue;
    SubjectMarker best;
    best.rms_mm = std::numeric_limits<double>::infinity();
    std::vector<Eigen::Vector3d> local(x.size());
    for (int k = 0; k < kNumModelJoints; ++k) {
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (size_t i = 0; i < x.size(); ++i) {
        Eigen::Matrix3d r;
        Eigen::Vector3d o;
        JointFrame(chain, k, poses[x[i].first].data(), bones, &r, &o);
        local[i] = r.transpose() * (x[i].second - o);
        mean += local[i];
      }
      mean /= static_cast<double>(x.size());
      double sum2 = 0.0, max2 = 0.0;
      for (const Eigen::Vector3d& l : local) {
        sum2 += (l - mean).squaredNorm();
        max2 = std::max(max2, (l - mean).squaredNorm());
      }
      const double rms_mm = 1000.0 * std::sqrt(sum2 / static_cast<double>(x.size()));
      if (rms_mm < best.rms_mm) {
        best.joint = k;
        best.offset_m = chain.rest_rotation[k] * mean;
        best.rms_mm = rms_mm;
        best.max_mm = 1000.0 * std::sqrt(max2);
      }
    }
    if (!(best.rms_mm <= 1000.0 * options.extra_rms_m)) continue;
    best.label = data.labels[p].empty() ? fmt::format("point{}", p + 1) : StripSubjectPrefix(data.labels[p]);
    best.samples = static_cast<int>(x.size());
    found.push_back(best);
  }
  if (static_cast<int>(found.size()) > kMaxMarkers) {
    std::stable_sort(found.begin(), found.end(),
                     [](const SubjectMarker& a, const SubjectMarker& b) { return a.rms_mm < b.rms_mm; });
    found.resize(kMaxMarkers);
  }
  subject->extra_markers = std::move(found);
}

}  // namespace

Subject CalibrateSubject(const C3dData& data, const MarkerSet& set, const SubjectCalibrationOptions& options,
                         std::vector<std::pair<int, Eigen::VectorXd>>* poses_out) {
  std::string error;
  if (!options.IsValid(&error)) throw UsageError(error);
  const double mpu = data.MetresPerUnit();
  if (!(mpu > 0)) throw InputError(data.path, 0, "POINT:UNITS", QuoteInput(data.units) + " is not a length unit");
  if (data.num_frames < 1) throw InputError(data.path, 0, "", "the recording has no frames");

  // Frames, in the file's numbering.
  const int begin = options.frame_begin < 0 ? data.first_frame : options.frame_begin;
  const int two_s = std::max(1, static_cast<int>(std::lround(2.0 * (data.rate_hz > 0 ? data.rate_hz : 120.0))));
  const int end = options.frame_end < 0 ? std::min(begin + two_s, data.last_frame() + 1) : options.frame_end;
  if (begin < data.first_frame || begin > data.last_frame() || end > data.last_frame() + 1 || end <= begin) {
    throw UsageError(fmt::format("--frames {}:{} is outside {} (its frames are {}..{}, end exclusive {})", begin, end,
                                 data.path, data.first_frame, data.last_frame(), data.last_frame() + 1));
  }
  const int span = end - begin;
  const int used = std::min(span, options.max_frames);
  std::vector<int> frames;  // 0-based frame indices into data
  for (int i = 0; i < used; ++i) {
    const int f = begin - data.first_frame + static_cast<int>(static_cast<long>(i) * span / used);
    if (frames.empty() || frames.back() != f) frames.push_back(f);
  }

  // Labels -> marker set entries.
  Subject subject;
  subject.source = data.path;
  subject.marker_set = set.name;
  subject.method = "calibrated";
  subject.frame_begin = begin;
  subject.frame_end = end;
  subject.bone_scale.fill(1.0);
  for (int k = 1; k < kNumModelJoints; ++k) subject.bone_offset[k] = BuiltinModel().euler_offset(k);
  subject.name = data.subjects.empty() ? "" : data.subjects.front();
  const std::vector<C3dPointKind> kinds = ClassifyPoints(data);
  std::vector<int> point_of_marker;
  std::vector<Eigen::Vector3d> start_offset;  // body frame
  for (int p = 0; p < data.num_points; ++p) {
    if (kinds[p] != C3dPointKind::kMarker) continue;
    const std::string label = StripSubjectPrefix(data.labels[p]);
    if (subject.name.empty()) subject.name = SubjectPrefix(data.labels[p]);
    const int e = set.Find(label);
    const int joint = e < 0 ? -1 : ModelJointIndex(set.markers[e].segment);
    if (joint < 0 || subject.FindMarker(label) >= 0) {
      subject.unmatched_labels.push_back(label);
      continue;
    }
    SubjectMarker m;
    m.label = label;
    m.joint = joint;
    subject.markers.push_back(m);
    point_of_marker.push_back(p);
    start_offset.push_back(set.markers[e].offset_m);
  }
  if (subject.name.empty()) subject.name = std::filesystem::path(data.path).stem().string();
  const int num_markers = static_cast<int>(subject.markers.size());
  if (num_markers < 6) {
    throw InputError(data.path, 0, "POINT:LABELS",
                     fmt::format("only {} labelled trajectories are in the marker set {} (need at least 6); "
                                 "give the right one with --markerset",
                                 num_markers, QuoteInput(set.name)));
  }

  // Up axis: head markers above leg markers, summed over the frames used (body/up_axis.h).
  Eigen::Vector3d up = Eigen::Vector3d::Zero();
  {
    std::vector<int> joints(num_markers);
    for (int i = 0; i < num_markers; ++i) joints[i] = subject.markers[i].joint;
    Eigen::Matrix3Xd x(3, num_markers);
    for (int f : frames) {
      for (int i = 0; i < num_markers; ++i) {
        const int p = point_of_marker[i];
        const size_t s = data.Index(f, p);
        x.col(i) = data.Missing(f, p) ? Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN())
                                      : Eigen::Vector3d(data.xyz[3 * s], data.xyz[3 * s + 1], data.xyz[3 * s + 2]);
      }
      up += HeadAboveLegs(x, joints);
    }
  }
  const UpAxis lab_up = DominantAxis(up);
  subject.world_from_lab = lab_up.YUpFromLab();
  subject.lab_up_axis = lab_up.Name();

  // Samples, in metres and model axes.
  std::vector<Sample> samples;
  for (size_t fi = 0; fi < frames.size(); ++fi) {
    for (int i = 0; i < num_markers; ++i) {
      const int p = point_of_marker[i];
      if (data.Missing(frames[fi], p)) continue;
      const size_t s = data.Index(frames[fi], p);
      const Eigen::Vector3d x(data.xyz[3 * s], data.xyz[3 * s + 1], data.xyz[3 * s + 2]);
      samples.push_back({static_cast<int>(fi), i, subject.world_from_lab * (mpu * x)});
      ++subject.markers[i].samples;
    }
  }
  const int num_frames = static_cast<int>(frames.size());
  subject.frames_used = num_frames;

  // Parameters: offsets in each joint's Euler frame, scales, poses.
  const BodyModel& model = BuiltinModel();
  const Chain chain(model);
  std::vector<Eigen::Vector3d> offsets(num_markers);
  for (int i = 0; i < num_markers; ++i) {
    offsets[i] = chain.rest_rotation[subject.markers[i].joint].transpose() * start_offset[i];
  }
  BoneParams bones(chain);
  std::vector<Eigen::VectorXd> poses(num_frames, Eigen::VectorXd::Zero(kNumBodyParams));

  // Rest-pose marker positions (root at the origin) for the rigid start.
  Eigen::Matrix3Xd rest(3, num_markers);
  {
    Eigen::VectorXd q0 = Eigen::VectorXd::Zero(kNumBodyParams);
    for (int i = 0; i < num_markers; ++i) {
      Eigen::Matrix3d r;
      Eigen::Vector3d o;
      JointFrame(chain, subject.markers[i].joint, q0.data(), bones, &r, &o);
      rest.col(i) = r * offsets[i] + o;
    }
  }
  ceres::HuberLoss huber(options.robust_m);
  std::vector<std::vector<const Sample*>> by_frame(num_frames);
  for (const Sample& s : samples) by_frame[s.frame].push_back(&s);

  // Each frame's pose on its own (offsets and scales fixed), warm-started
  // from the previous frame; the first frame from a rigid fit of the
  // trunk's markers (all markers when the trunk has fewer than 3).
  for (int fi = 0; fi < num_frames; ++fi) {
    if (fi > 0) poses[fi] = poses[fi - 1];
    const auto& fs = by_frame[fi];
    if (fi == 0 || fs.size() < 3) {
      std::vector<int> cols;
      for (const Sample* s : fs) {
        if (subject.markers[s->marker].joint == kRootJoint) cols.push_back(static_cast<int>(s - samples.data()));
      }
      if (cols.size() < 3) {
        cols.clear();
        for (const Sample* s : fs) cols.push_back(static_cast<int>(s - samples.data()));
      }
      if (cols.size() >= 3) {
        Eigen::Matrix3Xd src(3, cols.size()), dst(3, cols.size());
        for (size_t c = 0; c < cols.size(); ++c) {
          src.col(c) = rest.col(samples[cols[c]].marker);
          dst.col(c) = samples[cols[c]].x;
        }
        Eigen::Matrix3d r;
        Eigen::Vector3d t;
        RigidAlign(src, dst, &r, &t);
        poses[fi].setZero();
        poses[fi].head<3>() = t;
        MatrixToEuler(r, chain.order[0].data(), poses[fi].data() + 3);
      }
    }
    if (fs.empty()) continue;
    ceres::Problem::Options po;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    for (const Sample* s : fs) {
      AddMarkerResidual(&problem, chain, subject.markers[s->marker].joint, s->x, &huber, poses[fi].data(), &bones,
                        offsets[s->marker].data());
      problem.SetParameterBlockConstant(offsets[s->marker].data());
    }
    HoldBones(chain, &bones, &problem);
    ceres::Solver::Summary summary;
    ceres::Solve(SolverOptions(100), &problem, &summary);
  }

  // The joint solve.
  {
    ceres::Problem::Options po;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    for (const Sample& s : samples) {
      AddMarkerResidual(&problem, chain, subject.markers[s.marker].joint, s.x, &huber, poses[s.frame].data(), &bones,
                        offsets[s.marker].data());
    }
    // Priors, weighted as if each were one more frame's worth of evidence
    // spread over the frames (so that their pull does not fade with more frames).
    const double w = 1.0;
    for (int i = 0; i < num_markers; ++i) {
      if (subject.markers[i].samples == 0) continue;
      const Eigen::Vector3d start = chain.rest_rotation[subject.markers[i].joint].transpose() * start_offset[i];
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<OffsetPrior, 3, 3>(
                                   new OffsetPrior{start, w * options.robust_m / options.offset_prior_m}),
                               nullptr, offsets[i].data());
    }
    for (int k = 1; k < kNumModelJoints; ++k) {
      double* block = bones.Block(chain, k);
      if (!problem.HasParameterBlock(block)) continue;  // no marker below that bone
      if (chain.root_child[k]) {
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<OffsetPrior, 3, 3>(new OffsetPrior{
                                     chain.offset[k], w * options.robust_m / (options.scale_prior * chain.offset[k].norm())}),
                                 nullptr, block);
        continue;
      }
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<ScalePrior, 1, 1>(
                                   new ScalePrior{w * options.robust_m / options.scale_prior}),
                               nullptr, block);
      problem.SetParameterLowerBound(block, 0, 0.5);
      problem.SetParameterUpperBound(block, 0, 2.0);
    }
    ceres::Solver::Summary summary;
    ceres::Solve(SolverOptions(options.max_iterations), &problem, &summary);
    subject.iterations = static_cast<int>(summary.iterations.size());
    subject.solver_report = summary.BriefReport();
  }

  // Residuals.
  std::vector<double> sum2(num_markers, 0.0);
  double total2 = 0;
  for (const Sample& s : samples) {
    const double d2 =
        (ModelMarker(chain, subject.markers[s.marker].joint, poses[s.frame].data(), bones, offsets[s.marker]) -
         s.x)
            .squaredNorm();
    sum2[s.marker] += d2;
    total2 += d2;
    subject.markers[s.marker].max_mm = std::max(subject.markers[s.marker].max_mm, 1000.0 * std::sqrt(d2));
  }
  for (int i = 0; i < num_markers; ++i) {
    SubjectMarker& m = subject.markers[i];
    if (m.samples > 0) m.rms_mm = 1000.0 * std::sqrt(sum2[i] / m.samples);
    m.offset_m = chain.rest_rotation[m.joint] * offsets[i];
  }
  subject.rms_mm = samples.empty() ? 0.0 : 1000.0 * std::sqrt(total2 / static_cast<double>(samples.size()));
  for (int k = 1; k < kNumModelJoints; ++k) {
    subject.bone_offset[k] = chain.root_child[k] ? bones.offset[k] : Eigen::Vector3d(bones.scale[k - 1] * chain.offset[k]);
    subject.bone_scale[k] = subject.bone_offset[k].norm() / chain.offset[k].norm();
  }
  subject.bone_scale[0] = 1.0;
  FindExtraMarkers(data, kinds, frames, chain, bones, poses, options, &subject);
  if (poses_out) {
    poses_out->clear();
    for (int fi = 0; fi < num_frames; ++fi) poses_out->emplace_back(data.first_frame + frames[fi], poses[fi]);
  }
  return subject;
}

// A pose block pulled towards its start.
struct PosePrior {
  Eigen::VectorXd start;
  double inv_sd;
  template <typename T>
  bool operator()(T const* const* params, T* r) const {
    for (int i = 0; i < start.size(); ++i) r[i] = (params[0][i] - T(start[i])) * T(inv_sd);
    return true;
  }
};

double FitSubjectPose(const Subject& subject, const Eigen::Matrix3Xd& measured, Eigen::VectorXd* q,
                      double prior_rad) {
  SWARMCAP_CHECK(measured.cols() == static_cast<Eigen::Index>(subject.markers.size()));
  SWARMCAP_CHECK(q->size() == kNumBodyParams);
  const Chain chain(BuiltinModel());
  BoneParams bones(chain);
  for (int k = 1; k < kNumModelJoints; ++k) {
    if (chain.root_child[k]) {
      bones.offset[k] = subject.bone_offset[k];
    } else {
      bones.scale[k - 1] = subject.bone_scale[k];
    }
  }
  std::vector<Eigen::Vector3d> offsets(subject.markers.size());
  ceres::HuberLoss huber(0.01);
  ceres::Problem::Options po;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  int n = 0;
  for (size_t i = 0; i < subject.markers.size(); ++i) {
    const int k = subject.markers[i].joint;
    offsets[i] = chain.rest_rotation[k].transpose() * subject.markers[i].offset_m;
    if (!measured.col(static_cast<Eigen::Index>(i)).allFinite()) continue;
    AddMarkerResidual(&problem, chain, k, measured.col(static_cast<Eigen::Index>(i)), &huber, q->data(), &bones,
                      offsets[i].data());
    problem.SetParameterBlockConstant(offsets[i].data());
    ++n;
  }
  if (n == 0) return std::numeric_limits<double>::quiet_NaN();
  HoldBones(chain, &bones, &problem);
  if (prior_rad > 0) {
    const Eigen::VectorXd start = *q;
    for (int k = 0; k < kNumModelJoints; ++k) {
      double* block = q->data() + FirstParam(k);
      if (!problem.HasParameterBlock(block)) continue;
      const int size = k == 0 ? 6 : 3;
      auto* cost = new ceres::DynamicAutoDiffCostFunction<PosePrior, 6>(
          new PosePrior{start.segment(FirstParam(k), size), 0.01 / prior_rad});
      cost->AddParameterBlock(size);
      cost->SetNumResiduals(size);
      problem.AddResidualBlock(cost, nullptr, block);
    }
  }
  ceres::Solver::Summary summary;
  ceres::Solve(SolverOptions(100), &problem, &summary);
  double sum2 = 0;
  for (size_t i = 0; i < subject.markers.size(); ++i) {
    if (!measured.col(static_cast<Eigen::Index>(i)).allFinite()) continue;
    sum2 += (ModelMarker(chain, subject.markers[i].joint, q->data(), bones, offsets[i]) -
             measured.col(static_cast<Eigen::Index>(i)))
                .squaredNorm();
  }
  return 1000.0 * std::sqrt(sum2 / n);
}

std::string SubjectToJson(const Subject& s) {
  nlohmann::ordered_json j;
  j["format"] = kSubjectFormat;
  j["version"] = kSubjectVersion;
  j["name"] = s.name;
  j["source"] = s.source;
  j["marker_set"] = s.marker_set;
  j["method"] = s.method;
  j["units"] = "metres";
  j["frames"] = {s.frame_begin, s.frame_end};
  j["frames_used"] = s.frames_used;
  j["lab_up_axis"] = s.lab_up_axis;
  j["world_from_lab"] = Matrix3ToJson(s.world_from_lab);
  j["rms_mm"] = s.rms_mm;
  nlohmann::ordered_json bones = nlohmann::ordered_json::array();
  for (int k = 1; k < kNumModelJoints; ++k) {
    bones.push_back({{"joint", std::string(ModelJointName(k))},
                     {"parent", std::string(ModelJointName(BuiltinModel().parent(k)))},
                     {"scale", s.bone_scale[k]},
                     {"length_m", s.BoneLength(k)},
                     {"offset", {s.bone_offset[k].x(), s.bone_offset[k].y(), s.bone_offset[k].z()}}});
  }
  j["bones"] = bones;
  auto markers = [](const std::vector<SubjectMarker>& list) {
    nlohmann::ordered_json a = nlohmann::ordered_json::array();
    for (const SubjectMarker& m : list) {
      a.push_back({{"label", m.label},
                   {"segment", std::string(ModelJointName(m.joint))},
                   {"offset", {m.offset_m.x(), m.offset_m.y(), m.offset_m.z()}},
                   {"rms_mm", m.rms_mm},
                   {"max_mm", m.max_mm},
                   {"samples", m.samples}});
    }
    return a;
  };
  j["markers"] = markers(s.markers);
  j["extra_markers"] = markers(s.extra_markers);
  j["unmatched_labels"] = s.unmatched_labels;
  j["solver"] = {{"iterations", s.iterations}, {"report", s.solver_report}};
  return j.dump(2) + "\n";
}

Subject ParseSubjectJson(const std::string& text, const std::string& file) {
  const nlohmann::json j = ParseJson(text, file);
  auto fail = [&](const std::string& field, const std::string& what) -> InputError {
    return InputError(file, 0, field, what);
  };
  if (!j.is_object()) throw InputError(file, 0, "", "a subject file is a JSON object");
  if (!j.contains("format") || j["format"] != kSubjectFormat) {
    throw fail("format", fmt::format("expected \"{}\"", kSubjectFormat));
  }
  if (!j.contains("version") || !j["version"].is_number_integer() || j["version"].get<int>() != kSubjectVersion) {
    throw fail("version", fmt::format("expected {}", kSubjectVersion));
  }
  auto number = [&](const nlohmann::json& v, const std::string& field, double lo, double hi) {
    if (!v.is_number()) throw fail(field, "expected a number");
    const double x = v.get<double>();
    if (!(x >= lo && x <= hi)) throw fail(field, fmt::format("{:g} is outside [{:g}, {:g}]", x, lo, hi));
    return x;
  };
  auto string = [&](const char* field) -> std::string {
    if (!j.contains(field)) return "";
    if (!j[field].is_string()) throw fail(field, "expected a string");
    return j[field].get<std::string>();
  };
  Subject s;
  s.name = string("name");
  s.source = string("source");
  s.marker_set = string("marker_set");
  s.method = string("method");
  if (j.contains("units") && j["units"] != "metres") throw fail("units", "expected \"metres\"");
  if (j.contains("frames")) {
    if (!j["frames"].is_array() || j["frames"].size() != 2) throw fail("frames", "expected [begin, end]");
    s.frame_begin = static_cast<int>(number(j["frames"][0], "frames", -1e9, 1e9));
    s.frame_end = static_cast<int>(number(j["frames"][1], "frames", -1e9, 1e9));
  }
  if (j.contains("frames_used")) s.frames_used = static_cast<int>(number(j["frames_used"], "frames_used", 0, 1e9));
  if (j.contains("rms_mm")) s.rms_mm = number(j["rms_mm"], "rms_mm", 0, 1e9);
  s.lab_up_axis = j.contains("lab_up_axis") ? string("lab_up_axis") : "+y";
  if (j.contains("world_from_lab")) {
    const auto& m = j["world_from_lab"];
    if (!m.is_array() || m.size() != 3) throw fail("world_from_lab", "expected a 3 x 3 array");
    for (int r = 0; r < 3; ++r) {
      if (!m[r].is_array() || m[r].size() != 3) throw fail("world_from_lab", "expected a 3 x 3 array");
      for (int c = 0; c < 3; ++c) s.world_from_lab(r, c) = number(m[r][c], "world_from_lab", -1, 1);
    }
    if (!((s.world_from_lab * s.world_from_lab.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-6 &&
          s.world_from_lab.determinant() > 0)) {
      throw fail("world_from_lab", "not a rotation");
    }
  }
  s.bone_scale.fill(1.0);
  for (int k = 1; k < kNumModelJoints; ++k) s.bone_offset[k] = BuiltinModel().euler_offset(k);
  if (!j.contains("bones") || !j["bones"].is_array()) throw fail("bones", "expected an array");
  std::set<int> seen;
  for (size_t i = 0; i < j["bones"].size(); ++i) {
    const auto& b = j["bones"][i];
    const std::string field = fmt::format("bones[{}]", i);
    if (!b.is_object() || !b.contains("joint") || !b["joint"].is_string()) throw fail(field, "expected {\"joint\": ...}");
    const int k = ModelJointIndex(b["joint"].get<std::string>());
    if (k < 1) throw fail(field + ".joint", QuoteInput(b["joint"].get<std::string>()) + " is not a model bone");
    if (!seen.insert(k).second) throw fail(field + ".joint", "given twice");
    if (!b.contains("scale")) throw fail(field + ".scale", "missing");
    s.bone_scale[k] = number(b["scale"], field + ".scale", 0.2, 5.0);
    const Eigen::Vector3d& builtin = BuiltinModel().euler_offset(k);
    s.bone_offset[k] = s.bone_scale[k] * builtin;
    if (b.contains("offset")) {
      if (!b["offset"].is_array() || b["offset"].size() != 3) throw fail(field + ".offset", "expected [x, y, z] in metres");
      Eigen::Vector3d v;
      for (int c = 0; c < 3; ++c) v[c] = number(b["offset"][c], field + ".offset", -2.0, 2.0);
      if (BuiltinModel().parent(k) == kRootJoint) {
        s.bone_offset[k] = v;
      } else if ((v - s.bone_offset[k]).norm() > 1e-6 + 1e-6 * v.norm()) {
        throw fail(field + ".offset", "a limb bone is its scale times the built-in bone; offset and scale disagree");
      }
    }
  }
  // markers[] and extra_markers[] (optional): the same fields.
  auto read_markers = [&](const char* key, std::vector<SubjectMarker>* into) {
    const nlohmann::json& list = j[key];
    if (!list.is_array()) throw fail(key, "expected an array");
    for (size_t i = 0; i < list.size(); ++i) {
      const auto& m = list[i];
      const std::string field = fmt::format("{}[{}]", key, i);
      if (!m.is_object() || !m.contains("label") || !m["label"].is_string() || m["label"].get<std::string>().empty()) {
        throw fail(field + ".label", "expected a non-empty string");
      }
      SubjectMarker sm;
      sm.label = m["label"].get<std::string>();
      const bool twice = std::any_of(into->begin(), into->end(), [&](const SubjectMarker& o) {
        return o.label == StripSubjectPrefix(sm.label);
      });
      if (twice) throw fail(field + ".label", QuoteInput(sm.label) + " is given twice");
      if (!m.contains("segment") || !m["segment"].is_string()) throw fail(field + ".segment", "expected a string");
      sm.joint = ModelJointIndex(m["segment"].get<std::string>());
      if (sm.joint < 0) throw fail(field + ".segment", QuoteInput(m["segment"].get<std::string>()) + " is not a model joint");
      if (!m.contains("offset") || !m["offset"].is_array() || m["offset"].size() != 3) {
        throw fail(field + ".offset", "expected [x, y, z] in metres");
      }
      for (int c = 0; c < 3; ++c) sm.offset_m[c] = number(m["offset"][c], field + ".offset", -2.0, 2.0);
      if (m.contains("rms_mm")) sm.rms_mm = number(m["rms_mm"], field + ".rms_mm", 0, 1e9);
      if (m.contains("max_mm")) sm.max_mm = number(m["max_mm"], field + ".max_mm", 0, 1e9);
      if (m.contains("samples")) sm.samples = static_cast<int>(number(m["samples"], field + ".samples", 0, 1e9));
      into->push_back(sm);
    }
  };
  if (!j.contains("markers")) throw fail("markers", "expected an array");
  read_markers("markers", &s.markers);
  if (j.contains("extra_markers")) read_markers("extra_markers", &s.extra_markers);
  if (static_cast<int>(s.extra_markers.size()) > kMaxMarkers) {
    throw fail("extra_markers", fmt::format("{} extra points; at most {}", s.extra_markers.size(), kMaxMarkers));
  }
  if (s.markers.empty()) throw fail("markers", "a subject needs at least one marker");
  if (j.contains("unmatched_labels") && j["unmatched_labels"].is_array()) {
    for (const auto& l : j["unmatched_labels"]) {
      if (l.is_string()) s.unmatched_labels.push_back(l.get<std::string>());
    }
  }
  return s;
}

Subject ReadSubjectJson(const std::string& path) { return ParseSubjectJson(ReadFileToString(path), path); }

}  // namespace swarmcap
