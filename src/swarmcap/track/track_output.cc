#include "swarmcap/track/track_output.h"

#include <algorithm>
#include <map>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>

#include <fmt/core.h>

#include "swarmcap/body/kinematics.h"
#include "swarmcap/geometry/rotation.h"
#include "swarmcap/io/bvh.h"
#include "swarmcap/io/take_stream.h"
#include "swarmcap/track/oracle_fit.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap {
namespace {

// Writes the rotation `local` (the joint's whole local rotation, A R(c) A^T)
// into the joint's rotation channels of `frame`.
void SetJointRotation(const SkeletonJoint& j, const Eigen::Matrix3d& local, Eigen::VectorXd* frame) {
  const int n = static_cast<int>(j.rotation_order.size());
  if (n == 0) return;
  const Eigen::Matrix3d m = j.axis.transpose() * local * j.axis;
  int axes[3] = {0, 1, 2};
  for (int i = 0; i < n; ++i) axes[i] = ChannelAxis(j.channels[j.rotation_order[i]]);
  if (n == 1) {
    // The angle about the one axis u: from the rotation's components in the
    // plane (v, w) orthogonal to it.
    const int u = axes[0], v = (u + 1) % 3, w = (u + 2) % 3;
    (*frame)[j.first_channel + j.rotation_order[0]] = std::atan2(m(w, v) - m(v, w), m(v, v) + m(w, w));
    return;
  }
  if (n == 2) {
    axes[2] = 3 - axes[0] - axes[1];  // complete the order with the missing axis, then drop it
  }
  double a[3];
  MatrixToEuler(m, axes, a);
  for (int i = 0; i < std::min(n, 3); ++i) (*frame)[j.first_channel + j.rotation_order[i]] = a[i];
}

// Adds `first` to every frame number of a result computed on a slice of a
// take (SliceTake), so that it carries the take's own numbers.
void ShiftFrameNumbers(int first, TrackResult* r) {
  if (first == 0) return;
  for (int& f : r->poses.frames) f += first;
  for (int& f : r->markers.frames) f += first;
  for (FrameEstimate& f : r->frames) f.frame += first;
  r->init.frame += first;
  for (InitResult& i : r->reinits) i.frame += first;
}

}  // namespace

Eigen::VectorXd SourceFrameFromModelPose(const BodyModel& model, const Skeleton& skeleton,
                                         const Eigen::VectorXd& calibration_frame, const Eigen::VectorXd& q) {
  SWARMCAP_CHECK(calibration_frame.size() == skeleton.num_channels);
  SWARMCAP_CHECK(q.size() == kNumBodyParams);
  Eigen::VectorXd frame = calibration_frame;
  for (int k = 1; k < kNumModelJoints; ++k) {
    const SkeletonJoint& j = skeleton.joints[model.source_joint(k)];
    const Eigen::Matrix3d& a = model.euler_frame(k);
    const Eigen::Matrix3d r = EulerToMatrix(model.axis_order(k).data(), q.data() + FirstParam(k));
    SetJointRotation(j, a * r * a.transpose(), &frame);
  }
  // The pelvis's desired world pose, and the chain from the top joint to it.
  Eigen::Isometry3d world_from_pelvis = Eigen::Isometry3d::Identity();
  world_from_pelvis.translation() = q.head<3>();
  world_from_pelvis.linear() = EulerToMatrix(model.axis_order(0).data(), q.data() + 3) * model.root_rest_rotation();
  const int pelvis = model.source_joint(0);
  int top = pelvis;
  while (skeleton.joints[top].parent >= 0) top = skeleton.joints[top].parent;
  Eigen::Isometry3d top_from_pelvis = Eigen::Isometry3d::Identity();
  if (top != pelvis) {
    std::vector<Eigen::Isometry3d> world_from_joint;
    SkeletonForwardKinematics(skeleton, frame, &world_from_joint);
    top_from_pelvis = world_from_joint[top].inverse() * world_from_joint[pelvis];
  }
  const Eigen::Isometry3d world_from_top = world_from_pelvis * top_from_pelvis.inverse();
  const SkeletonJoint& tj = skeleton.joints[top];
  for (size_t c = 0; c < tj.channels.size(); ++c) {
    if (!IsRotation(tj.channels[c])) {
      frame[tj.first_channel + static_cast<int>(c)] = world_from_top.translation()[ChannelAxis(tj.channels[c])];
    }
  }
  SetJointRotation(tj, world_from_top.linear(), &frame);
  return frame;
}

MotionClip EstimateMotionClip(const BodyModel& model, const MotionClip& subject, const PoseTrack& poses,
                              double fps) {
  SWARMCAP_CHECK(subject.motion.num_frames() >= 1);
  SWARMCAP_CHECK(fps > 0.0);
  MotionClip clip;
  clip.skeleton = subject.skeleton;
  clip.info = subject.info;
  clip.motion.frame_time_s = 1.0 / fps;
  const Eigen::VectorXd calibration = subject.motion.values.row(0).transpose();
  clip.motion.values.resize(poses.size(), subject.skeleton.num_channels);
  for (int i = 0; i < poses.size(); ++i) {
    clip.motion.values.row(i) = SourceFrameFromModelPose(model, subject.skeleton, calibration, poses.q[i]).transpose();
  }
  return clip;
}

double Percentile(std::vector<double> v, double pct) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = std::clamp(pct, 0.0, 100.0) / 100.0 * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

nlohmann::json NoiseJson(const TrackerOptions& options, const TrackResult& result) {
  // What the observation model was derived from, and what it gave the last frame.
  const TrackerOptions& o = result.noise_options;
  std::vector<double> per_frame;
  for (const FrameEstimate& f : result.frames) per_frame.push_back(f.noise_px);
  return {{"mode", result.noise_mode},
          {"px", result.noise_px},
          {"px_per_frame", {{"median", Percentile(per_frame, 50)},
                            {"min", per_frame.empty() ? 0.0 : *std::min_element(per_frame.begin(), per_frame.end())},
                            {"max", per_frame.empty() ? 0.0 : *std::max_element(per_frame.begin(), per_frame.end())}}},
          {"window", options.noise.window},
          {"derived",
           {{"kernel_scale_px", o.likelihood.kernel_scale_px},
            {"gate_px", o.likelihood.gate_px},
            {"epipolar_threshold_px", o.auto_init.triangulation.epipolar_threshold_px},
            {"reprojection_threshold_px", o.auto_init.triangulation.reprojection_threshold_px},
            {"refine_gate_px", o.refine_options.gate_px},
            {"refine_kernel_px", o.refine_options.huber_px},
            {"match_px", o.quality.match_px},
            {"point_prior_scale_m", o.point_prior_scale_m}}}};
}

nlohmann::json TrackSummaryJson(const TrackerOptions& options, const TrackResult& result, const EvalResult* eval) {
  nlohmann::json j;
  j["algorithm"] = options.algorithm;
  j["likelihood"] = options.likelihood.type;
  j["likelihood_options"] = {{"gate_px", options.likelihood.gate_px},
                             {"kernel_scale_px", options.likelihood.kernel_scale_px},
                             {"miss_penalty_px2", options.likelihood.miss_penalty_px2},
                             {"epipolar_weight", options.likelihood.epipolar_weight},
                             {"epipolar_scale", options.likelihood.epipolar_scale}};
  j["config"] = options.config;
  nlohmann::json stages = nlohmann::json::array();
  long budget = 0;
  for (int s = 0; s < result.num_stages; ++s) {
    stages.push_back({{"stage", StageName(result.num_stages, s)},
                      {"particles", result.budgets[s].particles},
                      {"iterations", result.budgets[s].iterations}});
    budget += result.budgets[s].evaluations();
  }
  j["stages"] = stages;
  j["seed"] = options.seed;
  j["threads"] = options.threads;
  j["fps"] = result.fps;
  j["motion_model"] = {{"sigma_angle_rad", result.sigma_angle_rad},
                       {"sigma_translation_m", result.sigma_translation_m},
                       {"p0_scale", result.p0_scale},
                       {"prediction", options.prediction},
                       {"velocity_factor", options.velocity_factor},
                       {"refine_root", options.refine_root},
                       {"root_refine_factor", options.root_refine_factor},
                       {"include_center", options.include_center},
                       {"point_prior_weight", options.point_prior_weight},
                       {"point_prior_scale_m", options.point_prior_scale_m}};
  j["refine"] = {{"enabled", options.refine},
                 {"max_iterations", options.refine_options.max_iterations},
                 {"gate_px", options.refine_options.gate_px},
                 {"kernel_px", options.refine_options.huber_px},
                 {"prior_weight", options.refine_options.prior_weight}};
  j["init"] = result.init.ToJson();
  j["noise"] = NoiseJson(options, result);
  const int n = static_cast<int>(result.frames.size());
  j["frames"] = n;
  std::vector<double> ms, evals, fitness;
  std::array<std::vector<double>, kNumPartitions> stage_ms;
  std::vector<double> refine_ms;
  int refined = 0, recovery_frames = 0, recovered = 0, proposal_frames = 0;
  for (const FrameEstimate& f : result.frames) {
    proposal_frames += f.proposal_won ? 1 : 0;
    refine_ms.push_back(f.refine_ms);
    refined += f.refined ? 1 : 0;
    recovery_frames += f.recovery_sweeps > 0 ? 1 : 0;
    recovered += f.recovered ? 1 : 0;
    ms.push_back(f.ms);
    evals.push_back(static_cast<double>(f.evaluations));
    fitness.push_back(f.fitness);
    for (int s = 0; s < kNumPartitions; ++s) stage_ms[s].push_back(f.stage_ms[s]);
  }
  double sum_evals = 0, sum_ms = 0;
  for (double e : evals) sum_evals += e;
  for (double m : ms) sum_ms += m;
  j["evaluations_per_frame"] = {{"budget", budget},
                                {"mean", n ? sum_evals / n : 0.0},
                                {"min", n ? *std::min_element(evals.begin(), evals.end()) : 0.0},
                                {"max", n ? *std::max_element(evals.begin(), evals.end()) : 0.0}};
  j["ms_per_frame"] = {{"median", Percentile(ms, 50)}, {"p95", Percentile(ms, 95)}, {"mean", n ? sum_ms / n : 0.0}};
  j["median_ms"] = Percentile(ms, 50);
  j["p95_ms"] = Percentile(ms, 95);
  nlohmann::json sm;
  for (int s = 0; s < result.num_stages; ++s) {
    double sum = 0;
    for (double v : stage_ms[s]) sum += v;
    sm[StageName(result.num_stages, s)] = {{"median", Percentile(stage_ms[s], 50)}, {"mean", n ? sum / n : 0.0}};
  }
  j["stage_ms"] = sm;
  j["refine"]["ms"] = {{"median", Percentile(refine_ms, 50)}};
  j["refine"]["frames_kept"] = refined;
  // Frames whose estimate is a proposed pose (TrackerOptions::point_fit_proposal,
  // or TrackTake's proposals).
  j["point_fit_proposal"] = options.point_fit_proposal;
  j["proposal_frames"] = proposal_frames;
  j["recovery"] = {{"sweeps", options.recovery_sweeps},
                   {"ratio", options.recovery_ratio},
                   {"margin", options.recovery_margin},
                   {"sigma_scale", options.recovery_sigma_scale},
                   {"frames_tried", recovery_frames},
                   {"frames_recovered", recovered}};
  j["fitness"] = {{"median", Percentile(fitness, 50)}, {"max", n ? *std::max_element(fitness.begin(), fitness.end()) : 0.0}};
  j["quality"] = QualityJson(options, result);
  j["eval"] = eval ? EvalResultToJson(*eval) : nlohmann::json();
  return j;
}

std::vector<StatusRange> NonTrackedRanges(const TrackResult& result) {
  std::vector<StatusRange> out;
  for (const FrameEstimate& f : result.frames) {
    if (f.status == "tracked") continue;
    if (!out.empty() && out.back().status == f.status && out.back().last + 1 == f.frame) {
      out.back().last = f.frame;
    } else {
      out.push_back({f.status, f.frame, f.frame});
    }
  }
  return out;
}

nlohmann::json QualityJson(const TrackerOptions& options, const TrackResult& result) {
  nlohmann::json q;
  std::map<std::string, int> counts = {{"tracked", 0}, {"uncertain", 0}, {"lost", 0}, {"recovered", 0}};
  std::vector<double> support;
  for (const FrameEstimate& f : result.frames) {
    ++counts[f.status];
    support.push_back(f.quality.support);
  }
  q["counts"] = counts;
  nlohmann::json ranges = nlohmann::json::array();
  for (const StatusRange& r : NonTrackedRanges(result)) {
    ranges.push_back({{"status", r.status}, {"first", r.first}, {"last", r.last}});
  }
  q["non_tracked"] = ranges;
  q["support"] = {{"median", Percentile(support, 50)}, {"p5", Percentile(support, 5)}};
  q["thresholds"] = {{"match_px", options.quality.match_px},
                     {"lost_support", options.quality.lost_support},
                     {"limb_support", options.quality.limb_support}};
  nlohmann::json reinits = nlohmann::json::array();
  for (const InitResult& r : result.reinits) {
    reinits.push_back({{"frame", r.frame}, {"used", r.used}, {"cost", r.cost}, {"evaluations", r.evaluations},
                       {"ms", r.ms}, {"triangulated_points", r.triangulated_points}});
  }
  q["reinit"] = {{"enabled", options.reinit}, {"interval", options.reinit_interval}, {"runs", reinits}};
  return q;
}

namespace {

constexpr const char* kQualityHeader = "support,reproj_px,status,unsupported";

// A frame's quality cells of frames.csv (after its first four).
std::string QualityCells(const FrameEstimate& f) {
  std::string unsupported;
  for (const std::string& p : f.quality.unsupported) unsupported += (unsupported.empty() ? "" : "|") + p;
  return fmt::format("{:.4f},{},{},{}", f.quality.support,
                     std::isfinite(f.quality.reproj_px) ? fmt::format("{:.3f}", f.quality.reproj_px) : "", f.status,
                     unsupported);
}

}  // namespace

void WriteTrackFiles(const OutputFolder& out, const TrackResult& result, const MotionClip& motion,
                     const nlohmann::json& summary) {
  SWARMCAP_CHECK(result.poses.size() == result.markers.size());
  SWARMCAP_CHECK(result.frames.size() == static_cast<size_t>(result.poses.size()));
  std::vector<double> fitness, ms;
  std::vector<long> evaluations;
  std::vector<std::string> quality;
  for (const FrameEstimate& f : result.frames) {
    fitness.push_back(f.fitness);
    evaluations.push_back(f.evaluations);
    ms.push_back(f.ms);
    quality.push_back(QualityCells(f));
  }
  WriteEstimateFiles(out, result.poses, result.markers, fitness, evaluations, ms, summary, &motion, kQualityHeader,
                     quality);
}

SmootherOptions TrackSmootherOptions(const TrackerOptions& options, const std::string& mode) {
  SmootherOptions smooth;
  std::string error;
  if (!ParseSmoothMode(mode, &smooth, &error)) throw UsageError(error);
  smooth.gate_px = options.refine_options.gate_px;
  smooth.kernel_px = options.refine_options.huber_px;
  return smooth;
}

namespace {

void FillTrackSummary(const Take& take, const std::string& take_dir, const TrackerOptions& options,
                      const SmootherOptions& smoother, const BodyModel& model, TrackReport* report) {
  report->summary = TrackSummaryJson(options, report->result, report->eval ? &*report->eval : nullptr);
  report->summary["smooth"] = report->smooth.ToJson(smoother, take.info.fps);
  report->summary["take"] = take_dir;
  report->summary["lock_rule"] = LockRuleName(model.lock_rule());
  report->summary["joint_mapping"] = model.mapping().method;
  report->summary["take_warnings"] = take.warnings.ToJson();
}

EvalOptions TrackEvalOptions(const std::string& take_dir) {
  EvalOptions eo;
  eo.truth_label = take_dir + "/truth.csv";
  eo.estimate_label = "track";
  eo.allow_missing = true;  // a truth.csv may hold only some frames: evaluate those
  return eo;
}

// --init truth needs the take's truth of the first frame tracked (frame A
// of --frames A:B): checked before the work.
void CheckInitTruth(const Take& take, const std::string& take_dir, const TrackerOptions& options, int first) {
  if (options.init == "truth" && !take.truth) {
    throw InputError(take_dir + "/truth.csv", 0, "",
                     "--init truth needs the take's ground truth; this take has none (use --init auto)");
  }
  if (options.init == "truth" &&
      std::find(take.truth->frames.begin(), take.truth->frames.end(), first) == take.truth->frames.end()) {
    throw InputError(take_dir + "/truth.csv", 0, "frame",
                     fmt::format("--init truth needs the truth of frame {}; this truth.csv has none (use --init auto)",
                                 first));
  }
}

// The smoother's residuals follow the noise as the refinement's do.
void RaiseSmootherScales(const TrackerOptions& noise_options, SmootherOptions* so) {
  so->gate_px = std::max(so->gate_px, noise_options.refine_options.gate_px);
  so->kernel_px = std::max(so->kernel_px, noise_options.refine_options.huber_px);
}

// TrackLoadedTake + WriteTrackFiles for a take read as it is tracked: the
// detections a frame at a time, every output file written a frame at a
// time (into the staging folder: nothing is in place before Commit), the
// smoother in bounded windows (StreamingSmoother), the eval a frame at a
// time. Only a small record per frame stays (the summary's medians and
// percentiles, the quality ranges, the eval's per-frame errors). The
// files are byte for byte those of the in-memory path.
TrackReport TrackStreamingToFolder(const TakeHeader& header, const std::string& take_dir, const OutputFolder& out,
                                   const TrackerOptions& options, const std::string& mapping_path,
                                   const TrackProgress& progress, const SmootherOptions& smoother) {
  const Take& take = header.take;
  const int n = take.info.num_frames;
  const int views = static_cast<int>(take.info.views.size());
  const BodyModel model = BuildTakeBodyModel(take, mapping_path);
  TrackReport report;
  report.warnings = take.warnings;

  DetectionsFrameReader detections(take_dir + "/detections.csv", n, views);
  const Detections* current = nullptr;
  TextFileWriter poses(out.Path("poses.csv")), markers(out.Path("markers.csv")), bvh(out.Path("motion.bvh")),
      frames(out.Path("frames.csv"));
  *poses.buffer() = PoseCsvHeader(model.param_names(), kNumBodyParams);
  *markers.buffer() = kMarkerCsvHeader;
  *frames.buffer() = std::string("frame,fitness,evaluations,ms,") + kQualityHeader + "\n";
  const MotionClip& subject = take.subject;
  SWARMCAP_CHECK(subject.motion.num_frames() >= 1);
  const BvhStreamWriter bvh_writer(subject.skeleton, subject.info.metres_per_unit);
  *bvh.buffer() = bvh_writer.Header(n, 1.0 / take.info.fps);
  const Eigen::VectorXd calibration = subject.motion.values.row(0).transpose();

  std::optional<MarkerFrameReader> truth;
  if (take.truth) truth.emplace(take_dir + "/truth.csv", n);
  int truth_frame = -1;
  Eigen::Matrix3Xd truth_positions;
  bool truth_left = truth.has_value() && truth->Next(&truth_frame, &truth_positions);
  EvalAccumulator eval(TrackEvalOptions(take_dir));

  StreamingSmoother smooth(model, take.rig, take.info.fps, smoother, n);
  BodyData data(model);
  // A final frame: its rows of poses.csv, markers.csv and motion.bvh, and its eval.
  auto emit = [&](int f, const Eigen::VectorXd& q, const Eigen::Matrix3Xd& m) {
    AppendPoseCsvRow(f, q, poses.buffer());
    poses.Flush();
    AppendMarkerCsvRows(f, m, markers.buffer());
    markers.Flush();
    bvh_writer.AppendFrame(SourceFrameFromModelPose(model, subject.skeleton, calibration, q), bvh.buffer());
    bvh.Flush();
    if (!truth) return;
    while (truth_left && truth_frame < f) truth_left = truth->Next(&truth_frame, &truth_positions);
    if (truth_left && truth_frame == f) {
      eval.Add(f, truth_positions, m);
    } else {
      eval.AddMissingInTruth(f);
    }
  };
  auto emit_smoothed = [&](const std::vector<SmoothedFrame>& final_frames) {
    for (const SmoothedFrame& s : final_frames) {
      ForwardKinematics(model, s.q, &data);
      emit(s.frame, s.q, data.markers);
    }
  };
  std::vector<FrameEstimate> records;
  TrackStream stream;
  stream.frame = [&](int f) -> const Detections& {
    current = &detections.Frame(f);
    return *current;
  };
  stream.sink = [&](FrameEstimate&& est, const Eigen::Matrix3Xd& m) {
    *frames.buffer() += FramesCsvCells(est.frame, est.fitness, est.evaluations, est.ms) + "," + QualityCells(est) + "\n";
    frames.Flush();
    if (smoother.mode == SmoothMode::kOff) {
      emit(est.frame, est.q, m);
    } else {
      SWARMCAP_CHECK(current && current->first_frame() == est.frame);
      if (est.noise_px > 0 && n > smoother.offline_window) {  // windows: the noise so far
        SmootherOptions raised = smoother;
        RaiseSmootherScales(NoiseScaledOptions(options, est.noise_px), &raised);
        smooth.RaiseResidualScales(raised.gate_px, raised.kernel_px);
      }
      emit_smoothed(smooth.Push(*current, est.frame, est.q));
    }
    // What the summary needs of the frame.
    est.q.resize(0);
    std::vector<std::string>().swap(est.quality.unsupported);
    records.push_back(std::move(est));
  };
  report.result = TrackTake(take, model, options, progress, &stream);
  SmootherOptions so = smoother;
  if (smoother.mode != SmoothMode::kOff) {
    // The last noise estimate for what is still to solve (the whole take, up
    // to one window: what the in-memory path does).
    RaiseSmootherScales(report.result.noise_options, &so);
    smooth.RaiseResidualScales(so.gate_px, so.kernel_px);
    so = smoother.mode == SmoothMode::kOffline ? smooth.options() : smoother;
    emit_smoothed(smooth.Finish());
  }
  if (smoother.mode != SmoothMode::kOff) report.smooth = smooth.summary();  // off: the default summary, as TrackLoadedTake
  report.result.frames = std::move(records);
  if (take.truth) report.eval = eval.Finish(header.truth_frames, n);
  FillTrackSummary(take, take_dir, options, so, model, &report);
  report.summary["frame_range"] = {{"begin", 0}, {"end", n}, {"take_frames", n}};
  report.motion.skeleton = subject.skeleton;
  report.motion.info = subject.info;
  report.motion.motion.frame_time_s = 1.0 / take.info.fps;
  report.motion.motion.values.resize(0, subject.skeleton.num_channels);
  poses.Close();
  markers.Close();
  bvh.Close();
  frames.Close();
  WriteFileAtomically(out.Path("summary.json"),
                      report.summary.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
  return report;
}

}  // namespace

TrackReport TrackLoadedTake(const Take& whole_take, const std::string& take_dir, const TrackerOptions& options,
                            const std::string& mapping_path, const TrackProgress& progress,
                            const SmootherOptions& smoother, const FrameRange& frames,
                            const BodyModel* given_model, const FrameSolver& solver) {
  // --frames A:B: the tracker sees a take of frames A..B-1 numbered from 0;
  // the take's own numbers are put back on everything it returns.
  const FrameRange range = ResolveFrameRange(frames, whole_take.info.num_frames);
  const bool whole = range.begin == 0 && range.end == whole_take.info.num_frames;
  std::optional<Take> sliced;
  if (!whole) sliced = SliceTake(whole_take, range);
  const Take& take = whole ? whole_take : *sliced;
  std::optional<BodyModel> built;
  if (!given_model) built.emplace(BuildTakeBodyModel(take, mapping_path));
  const BodyModel& model = given_model ? *given_model : *built;
  TrackReport report;
  report.warnings = take.warnings;
  report.result = solver ? solver(take, model, options, progress) : TrackTake(take, model, options, progress);
  if (!model.builtin_markers()) report.result.markers.names = model.marker_names();  // markers.csv's names
  SmootherOptions so = smoother;
  if (smoother.mode != SmoothMode::kOff) {
    TrackResult& r = report.result;
    RaiseSmootherScales(r.noise_options, &so);
    r.poses = SmoothTrackedPoses(model, take.rig, take.detections, take.info.fps, r.poses, so, &report.smooth);
    BodyData data(model);
    for (int i = 0; i < r.poses.size(); ++i) {
      ForwardKinematics(model, r.poses.q[i], &data);
      r.markers.positions[i] = data.markers;
    }
  }
  report.result.poses.names = model.param_names();  // poses.csv's header
  ShiftFrameNumbers(range.begin, &report.result);
  if (take.truth) {
    MarkerTrack truth = *take.truth;
    for (int& f : truth.frames) f += range.begin;
    report.eval = Evaluate(truth, report.result.markers, TrackEvalOptions(take_dir));
  }
  FillTrackSummary(take, take_dir, options, so, model, &report);
  report.summary["frame_range"] = {{"begin", range.begin}, {"end", range.end}, {"take_frames", whole_take.info.num_frames}};
  report.motion = EstimateMotionClip(model, take.subject, report.result.poses, take.info.fps);
  return report;
}

TrackReport TrackTakeToFolder(const std::string& take_dir, const std::string& out_dir,
                              const TrackerOptions& options, const std::string& mapping_path,
                              const TrackProgress& progress, const SmootherOptions& smoother,
                              const OutputRule& rule, const FrameRange& frames) {
  std::string error;
  if (!options.IsValid(&error)) throw UsageError(error);
  if (!smoother.IsValid(&error)) throw UsageError(error);
  OutputRule r = rule;
  r.inputs.push_back(take_dir);
  if (!mapping_path.empty()) r.inputs.push_back(mapping_path);
  OutputFolder out(out_dir, r);
  // A whole take whose rows are in frame order (as swarmcap writes them) is
  // read and written as it is tracked, in bounded memory; any other, or
  // --frames A:B, is read whole. A truth.csv may hold only some frames: the
  // tracking is evaluated on those.
  if (const std::optional<TakeHeader> header = ReadTakeHeader(take_dir)) {
    const FrameRange range = ResolveFrameRange(frames, header->take.info.num_frames);
    if (range.begin == 0 && range.end == header->take.info.num_frames) {
      CheckInitTruth(header->take, take_dir, options, 0);
      TrackReport report =
          TrackStreamingToFolder(*header, take_dir, out, options, mapping_path, progress, smoother);
      out.Commit();
      return report;
    }
  }
  const Take take = ReadTake(take_dir);
  const FrameRange range = ResolveFrameRange(frames, take.info.num_frames);
  CheckInitTruth(take, take_dir, options, range.begin);
  TrackReport report = TrackLoadedTake(take, take_dir, options, mapping_path, progress, smoother, range);
  WriteTrackFiles(out, report.result, report.motion, report.summary);
  out.Commit();
  return report;
}

}  // namespace swarmcap
