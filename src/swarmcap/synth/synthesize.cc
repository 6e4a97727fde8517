#include "swarmcap/synth/synthesize.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <fmt/core.h>

#include "swarmcap/body/body_model.h"
#include "swarmcap/body/builtin_skeleton.h"
#include "swarmcap/body/joint_mapping.h"
#include "swarmcap/body/kinematics.h"
#include "swarmcap/body/source_markers.h"
#include "swarmcap/camera/rig.h"
#include "swarmcap/geometry/rotation.h"
#include "swarmcap/io/motion_io.h"
#include "swarmcap/optim/marker_fit.h"
#include "swarmcap/synth/procedural.h"
#include "swarmcap/synth/resample.h"
#include "swarmcap/synth/detection_draws.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/random.h"
#include "swarmcap/util/text.h"

namespace swarmcap {

bool SynthOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  // Ranges: docs/FORMATS.md, "Numeric arguments". Written so that NaN fails.
  if (motion.empty()) return fail("--motion is required");
  if (rig != "pear16") return fail("unknown rig " + QuoteInput(rig) + " (available: pear16)");
  constexpr int kRigViews = 16;  // Pear16RigOptions::num_cameras
  if (views.empty()) return fail("--views must list at least one view");
  for (size_t i = 0; i < views.size(); ++i) {
    if (views[i] < 0 || views[i] >= kRigViews) {
      return fail(fmt::format("--views: view {} is not a view of the {} rig (it has views 0..{})", views[i], rig,
                              kRigViews - 1));
    }
    if (std::count(views.begin(), views.begin() + i, views[i]) > 0) {
      return fail(fmt::format("--views: view {} is listed twice", views[i]));
    }
  }
  if (!(fps > 0.0 && fps <= kMaxSynthFps)) return fail(fmt::format("--fps must be in (0, {:g}], got {:g}", kMaxSynthFps, fps));
  if (!(detection_rate >= 0.0 && detection_rate <= 1.0)) return fail("--detection-rate must be in [0, 1]");
  if (!(false_positives_pct >= 0.0 && false_positives_pct <= kMaxFalsePositivesPct)) {
    return fail(fmt::format("--false-positives must be in [0, {:g}] (percent of the 19 markers per view and frame), "
                            "got {:g}",
                            kMaxFalsePositivesPct, false_positives_pct));
  }
  if (clutter != "uniform" && clutter != "body") return fail("--clutter must be uniform or body");
  if (!(clutter_sigma_px > 0.0 && clutter_sigma_px <= 1e4)) return fail("clutter sigma must be in (0, 10000] px");
  if (!(noise_mm >= 0.0 && noise_mm <= kMaxNoise)) return fail(fmt::format("--noise-mm must be in [0, {:g}]", kMaxNoise));
  if (!(noise_px >= 0.0 && noise_px <= kMaxNoise)) return fail(fmt::format("--noise-px must be in [0, {:g}]", kMaxNoise));
  if (frame_begin < 0 || frame_begin >= kMaxTakeFrames) {
    return fail(fmt::format("--frames start must be in [0, {})", kMaxTakeFrames));
  }
  if (frame_end >= 0 && frame_end <= frame_begin) return fail("--frames A:B needs B > A");
  if (frame_end > kMaxTakeFrames) return fail(fmt::format("--frames end must be at most {}", kMaxTakeFrames));
  if (truth != "source" && truth != "model") return fail("--truth must be source or model");
  if (!(builtin_duration_s > 0.0 && builtin_duration_s <= kMaxBuiltinDurationS)) {
    return fail(fmt::format("--duration-s must be in (0, {:g}], got {:g}", kMaxBuiltinDurationS, builtin_duration_s));
  }
  if (StartsWith(motion, "builtin:") && builtin_duration_s * fps > kMaxTakeFrames) {
    return fail(fmt::format("--duration-s {:g} at --fps {:g} gives {:.0f} frames, more than the limit of {}",
                            builtin_duration_s, fps, builtin_duration_s * fps, kMaxTakeFrames));
  }
  if (!(margin_px >= 0.0 && margin_px <= 1e4)) return fail("margin must be in [0, 10000] px");
  return true;
}

void ParseFrameRange(const std::string& text, int* begin, int* end) {
  *begin = 0;
  *end = -1;
  if (text.empty()) return;
  const FrameRangeArg r = SplitFrameRangeArg(text);
  const long lb = r.begin.value_or(0);
  const long le = r.end.value_or(-1);
  if (lb < 0 || lb >= kMaxTakeFrames || le > kMaxTakeFrames || (r.end && le < 0)) {
    throw UsageError(fmt::format("--frames A:B needs 0 <= A < B <= {}, got {}", kMaxTakeFrames, QuoteInput(text)));
  }
  *begin = static_cast<int>(lb);
  *end = static_cast<int>(le);
  if (*begin < 0 || (*end >= 0 && *end <= *begin)) {
    throw UsageError("--frames A:B needs 0 <= A < B, got " + QuoteInput(text));
  }
}

Eigen::VectorXd CalibrationFrame(const Skeleton& skeleton, const Motion& motion,
                                 const std::vector<int>& moved_joints) {
  Eigen::VectorXd frame = Eigen::VectorXd::Zero(skeleton.num_channels);
  const int n = motion.num_frames();
  if (n == 0) return frame;
  for (size_t ji = 0; ji < skeleton.joints.size(); ++ji) {
    const SkeletonJoint& j = skeleton.joints[ji];
    if (j.parent < 0) continue;  // the root stays at zero
    // A position channel (on any non-root joint, moved by the model or not)
    // is part of the bone: it keeps its clip mean, never 0.
    const bool moved =
        std::find(moved_joints.begin(), moved_joints.end(), static_cast<int>(ji)) != moved_joints.end();
    int num_rot = 0;
    for (size_t k = 0; k < j.channels.size(); ++k) {
      const int c = j.first_channel + static_cast<int>(k);
      if (moved && IsRotation(j.channels[k])) continue;
      if (IsRotation(j.channels[k])) {
        ++num_rot;
        double s = 0, co = 0;
        for (int f = 0; f < n; ++f) {
          s += std::sin(motion.values(f, c));
          co += std::cos(motion.values(f, c));
        }
        frame[c] = std::atan2(s, co);
      } else {
        frame[c] = motion.values.col(c).mean();
      }
    }
    if (moved || num_rot != 3 || j.rotation_order.size() != 3) continue;
    int order[3];
    for (int k = 0; k < 3; ++k) order[k] = ChannelAxis(j.channels[j.rotation_order[k]]);
    if (order[0] == order[1] || order[1] == order[2] || order[0] == order[2]) continue;
    // Chordal mean of the channel rotation: project the mean matrix onto SO(3).
    Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
    for (int f = 0; f < n; ++f) {
      double a[3];
      for (int k = 0; k < 3; ++k) a[k] = motion.values(f, j.first_channel + j.rotation_order[k]);
      sum += EulerToMatrix(order, a);
    }
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(sum, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
    if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) d(2, 2) = -1;
    const Eigen::Matrix3d mean = svd.matrixU() * d * svd.matrixV().transpose();
    double a[3];
    MatrixToEuler(mean, order, a);
    for (int k = 0; k < 3; ++k) frame[j.first_channel + j.rotation_order[k]] = a[k];
  }
  return frame;
}

namespace {

MotionClip LoadMotion(const SynthOptions& o) {
  const std::string prefix = "builtin:";
  if (StartsWith(o.motion, prefix)) {
    ProceduralOptions po;
    po.fps = o.fps;
    po.duration_s = o.builtin_duration_s;
    return ProceduralMotion(o.motion.substr(prefix.size()), BuiltinSkeleton(), po);
  }
  MotionReadOptions ro;
  ro.units = o.units;
  ro.skeleton_path = o.skeleton_path;
  return ReadMotion(o.motion, ro);
}

std::vector<int> ModelSourceJoints(const Skeleton& s, const JointMapping& mapping) {
  std::vector<int> out;
  for (std::string_view key : kMappingKeys) {
    if (IsEndKey(key)) continue;
    auto it = mapping.source.find(std::string(key));
    if (it == mapping.source.end()) continue;
    const int j = s.FindJoint(it->second);
    if (j >= 0) out.push_back(j);
  }
  return out;
}

}  // namespace

Take Synthesize(const SynthOptions& options, SynthSummary* summary_out) {
  std::string error;
  if (!options.IsValid(&error)) throw UsageError(error);
  SynthSummary summary;
  MotionClip clip = LoadMotion(options);
  const Skeleton& skel = clip.skeleton;

  // Resample (the built-in motions are generated at the target rate).
  Motion motion;
  if (clip.info.format == "builtin") {
    motion = clip.motion;
  } else {
    // Bound the resampled length before it is allocated.
    const double out_frames = clip.motion.num_frames() * clip.motion.frame_time_s * options.fps;
    if (!(out_frames <= kMaxTakeFrames)) {
      throw UsageError(fmt::format("--fps {:g} on {} ({:.1f} s) gives {:.0f} frames, more than the limit of {}",
                                   options.fps, QuoteInput(options.motion),
                                   clip.motion.num_frames() * clip.motion.frame_time_s, out_frames, kMaxTakeFrames));
    }
    ResampleOptions ro;
    ro.fps = options.fps;
    motion = ResampleMotion(skel, clip.motion, clip.info, ro);
  }
  const int total = motion.num_frames();
  const int begin = options.frame_begin;
  const int end = options.frame_end < 0 ? total : std::min(options.frame_end, total);
  if (begin >= end) {
    throw UsageError("--frames " + std::to_string(begin) + ":" + std::to_string(options.frame_end) +
                     " selects no frame (the clip has " + std::to_string(total) + " frames at " +
                     std::to_string(options.fps) + " fps)");
  }
  Motion used;
  used.frame_time_s = motion.frame_time_s;
  used.values = motion.values.middleRows(begin, end - begin);
  const int n = used.num_frames();

  const JointMapping mapping = MapSkeleton(skel, options.mapping_path);
  const SourceMarkerSet source_markers = SourceMarkerSet::Make(skel, mapping);

  // The subject: the skeleton with its calibration pose, in metres.
  MotionClip subject;
  subject.skeleton = skel;
  subject.info = clip.info;
  subject.info.metres_per_unit = 1.0;
  subject.motion.frame_time_s = used.frame_time_s;
  subject.motion.values = CalibrationFrame(skel, used, ModelSourceJoints(skel, mapping)).transpose();

  // Ground truth.
  MarkerTrack truth;
  truth.frames.resize(n);
  truth.positions.resize(n);
  {
    std::vector<Eigen::Isometry3d> fk;
    Eigen::Matrix3Xd m;
    for (int f = 0; f < n; ++f) {
      source_markers.Compute(skel, used.values.row(f).transpose(), &fk, &m);
      truth.frames[f] = f;
      truth.positions[f] = m;
    }
  }
  if (options.truth == "model") {
    BodyModelOptions bo;
    const BodyModel model = BodyModel::Build(subject.skeleton, mapping, bo, &subject.motion);
    BodyData data(model);
    Eigen::VectorXd q = InitialPoseFromMarkers(model, truth.positions[0]);
    MarkerFitOptions fo;
    double sum_mm = 0;
    for (int f = 0; f < n; ++f) {
      FitPoseToMarkers(model, truth.positions[f], fo, &q, &data);
      Eigen::Matrix3Xd fitted = data.markers;
      sum_mm += 1000.0 * (fitted - truth.positions[f]).colwise().norm().mean();
      truth.positions[f] = fitted;
    }
    summary.model_floor_mean_mm = sum_mm / n;
  }

  // The rig, fitted to every marker of every frame.
  Eigen::Matrix3Xd cloud(3, static_cast<Eigen::Index>(n) * kNumMarkers);
  for (int f = 0; f < n; ++f) cloud.middleCols(static_cast<Eigen::Index>(f) * kNumMarkers, kNumMarkers) = truth.positions[f];
  RigPreset preset;
  const Rig full = FitRigToPoints(preset, cloud, options.margin_px);
  const Rig rig = SelectViews(full, options.views);
  const int num_views = rig.num_cameras();

  // Detections.
  Detections det(n, num_views);
  DetectionLabels labels;  // the true marker of every detection, -1 = false positive
  labels.num_views = num_views;
  labels.labels.resize(static_cast<size_t>(n) * num_views);
  const double fp_mean = options.false_positives_pct / 100.0 * kNumMarkers;
  const double noise_m = options.noise_mm / 1000.0;
  std::vector<CameraProjector> proj;
  for (const Camera& c : rig.cameras) proj.emplace_back(c);
  for (int f = 0; f < n; ++f) {
    for (int v = 0; v < num_views; ++v) {
      Rng rng(DeriveSeed(options.seed, {static_cast<uint64_t>(f), static_cast<uint64_t>(v)}));
      const Camera& cam = rig.cameras[v];
      std::vector<Eigen::Vector2d> pts;
      std::vector<int> who;  // pts' markers
      std::vector<Eigen::Vector2d> true_proj;
      for (int m = 0; m < kNumMarkers; ++m) {
        const MarkerDraws draws = DrawMarker(options.detection_rate, &rng);
        Eigen::Vector2d clean, px;
        bool clean_visible = false;
        const DrawnDetection d = DrawDetection(proj[v], cam, truth.positions[f].col(m), draws, noise_m, options.noise_px,
                                               &clean, &clean_visible, &px);
        if (clean_visible) true_proj.push_back(clean);
        if (d != DrawnDetection::kDetected) {
          ++(d == DrawnDetection::kMissed ? summary.missed : summary.outside_image);
          continue;
        }
        pts.push_back(px);
        who.push_back(m);
        ++summary.true_detections;
      }
      const int num_fp = rng.Poisson(fp_mean);
      AddClutterAndShuffle(cam, options.clutter, options.clutter_sigma_px, true_proj, num_fp, &rng, &pts, &who);
      summary.false_detections += num_fp;
      labels.labels[static_cast<size_t>(f) * num_views + v] = std::move(who);
      Eigen::Matrix2Xd& out = det.Mutable(f, v);
      out.resize(2, static_cast<Eigen::Index>(pts.size()));
      for (size_t i = 0; i < pts.size(); ++i) out.col(static_cast<Eigen::Index>(i)) = pts[i];
    }
  }

  Take take;
  take.info.fps = options.fps;
  take.info.num_frames = n;
  for (const Camera& c : rig.cameras) take.info.views.push_back(c.name);
  nlohmann::json src;
  src["clip"] = clip.info.path;
  src["format"] = clip.info.format;
  src["family"] = clip.info.family;
  if (!options.skeleton_path.empty()) src["skeleton"] = options.skeleton_path;
  src["metres_per_unit"] = clip.info.metres_per_unit;
  src["units_source"] = clip.info.units_source;
  src["source_fps"] = clip.motion.NominalFps();
  src["source_frames"] = clip.motion.num_frames();
  src["skipped_tpose_frame"] = clip.info.first_frame_is_tpose && clip.info.format != "builtin";
  src["resampled_frames"] = total;
  src["frames_used"] = {begin, end};
  src["joint_mapping"] = mapping.method;
  take.info.source = src;
  nlohmann::json syn;
  syn["generator"] = "swarmcap synth 0.1.0";
  syn["motion"] = options.motion;
  syn["rig"] = options.rig;
  syn["rig_views"] = options.views;
  syn["rig_preset"] = {{"num_cameras", preset.num_cameras}, {"width_px", preset.width_px},
                       {"height_px", preset.height_px}, {"horizontal_fov_deg", preset.horizontal_fov_deg},
                       {"margin_px", options.margin_px}};
  syn["fps"] = options.fps;
  syn["detection_rate"] = options.detection_rate;
  syn["false_positives_pct"] = options.false_positives_pct;
  syn["false_positives_unit"] = "percent of the 19 true markers, per view per frame (Poisson mean)";
  syn["clutter"] = options.clutter;
  if (options.clutter == "body") syn["clutter_sigma_px"] = options.clutter_sigma_px;
  syn["noise_mm"] = options.noise_mm;
  syn["noise_px"] = options.noise_px;
  syn["truth"] = options.truth;
  if (clip.info.format == "builtin") syn["builtin_duration_s"] = options.builtin_duration_s;
  syn["seed"] = options.seed;
  take.info.synthesis = syn;
  take.rig = rig;
  take.detections = std::move(det);
  take.truth = std::move(truth);
  take.detection_labels = std::move(labels);
  take.subject = std::move(subject);
  summary.frames = n;
  summary.views = num_views;
  if (summary_out) *summary_out = summary;
  return take;
}

}  // namespace swarmcap
