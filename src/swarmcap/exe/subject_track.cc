// `swarmcap fit --subject` and `swarmcap track --subject`: a calibrated
// subject's model (its skin markers, subject/subject.h) on a take of
// recorded markers (io/marker_take.h).
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <cmath>
#include <memory>
#include <utility>

#include <fmt/core.h>

#include "swarmcap/body/kinematics.h"
#include "swarmcap/body/up_axis.h"
#include "swarmcap/exe/pipeline.h"
#include "swarmcap/io/c3d.h"
#include "swarmcap/io/marker_export.h"
#include "swarmcap/io/marker_take.h"
#include "swarmcap/likelihood/frame_points.h"
#include "swarmcap/optim/marker_fit.h"
#include "swarmcap/subject/label_points.h"
#include "swarmcap/track/detection_labels.h"
#include "swarmcap/track/oracle_fit.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/progress.h"
#include "swarmcap/util/text.h"

namespace swarmcap::exe {
namespace {

namespace fs = std::filesystem;

// The subject (DIR/subject.json, or the file itself) and the take.
struct SubjectInputs {
  std::string subject_path;
  Subject subject;
  MarkerTake take;
  bool has_truth = false;
  // subject marker -> index into the take's labels (-1: not a label of the take).
  std::vector<int> take_index;
  int matched = 0;
};

std::string SubjectJsonPath(const std::string& subject_arg) {
  std::error_code ec;
  return fs::is_directory(subject_arg, ec) ? subject_arg + "/subject.json" : subject_arg;
}

std::string NamePreview(const std::vector<std::string>& names) {
  std::string out;
  const size_t n = std::min<size_t>(names.size(), 6);
  for (size_t i = 0; i < n; ++i) out += (i ? ", " : "") + names[i];
  if (names.size() > n) out += fmt::format(", ... ({} in all)", names.size());
  return out;
}

SubjectInputs ReadSubjectInputs(const std::string& take_dir, const std::string& subject_arg) {
  SubjectInputs in;
  in.subject_path = SubjectJsonPath(subject_arg);
  std::error_code ec;
  if (!fs::exists(in.subject_path, ec)) {
    throw InputError(in.subject_path, 0, "",
                     "no such file: --subject takes a folder written by `swarmcap subject` (its subject.json)");
  }
  in.subject = ReadSubjectJson(in.subject_path);
  if (in.subject.markers.empty()) {
    throw InputError(in.subject_path, 0, "markers", "the subject has no markers to track");
  }
  if (static_cast<int>(in.subject.markers.size()) > kMaxMarkers) {
    throw InputError(in.subject_path, 0, "markers",
                     fmt::format("the subject has {} markers; at most {} are supported", in.subject.markers.size(),
                                 kMaxMarkers));
  }
  in.take = ReadMarkerTake(take_dir);
  in.has_truth = fs::exists(take_dir + "/truth.csv", ec);
  const std::vector<std::string>& labels = in.take.truth.names;
  std::vector<std::string> subject_labels;
  for (const SubjectMarker& m : in.subject.markers) {
    subject_labels.push_back(m.label);
    const auto it = std::find(labels.begin(), labels.end(), m.label);
    in.take_index.push_back(it == labels.end() ? -1 : static_cast<int>(it - labels.begin()));
    in.matched += it == labels.end() ? 0 : 1;
  }
  if (in.matched == 0) {
    throw InputError(in.subject_path, 0, "markers",
                     fmt::format("none of the subject's markers ({}) is a marker of the take {} ({}); calibrate "
                                 "the subject from this take's recording",
                                 NamePreview(subject_labels), take_dir, NamePreview(labels)));
  }
  return in;
}

// The whole-axis rotation from the take's world to one with +Y up (the
// model's root turns about +Y; an upright body in a Z-up world would sit
// in the gimbal lock of its Euler angles): take.json's
// placement.rig_up_axis, written by synth --markers; identity without it.
Eigen::Matrix3d YUpFromTakeWorld(const TakeInfo& info, const std::string& take_dir) {
  if (!info.placement.is_object() || !info.placement.contains("rig_up_axis")) return Eigen::Matrix3d::Identity();
  const nlohmann::json& j = info.placement["rig_up_axis"];
  UpAxis axis;
  if (!j.is_string() || !ParseUpAxis(j.get<std::string>(), &axis)) {
    throw InputError(take_dir + "/take.json", 0, "placement.rig_up_axis",
                     "expected one of +x -x +y -y +z -z, got " + QuoteInput(j.dump()));
  }
  return axis.YUpFromLab();
}

// The take as the tracker reads a take, in its world turned Y up (rig and
// truth by `yup_from_world`): its truth in the model's marker order (NaN:
// not recorded, or not a label of the take), the subject's skeleton at
// rest as its calibration clip.
Take SubjectTake(const SubjectInputs& in, const BodyModel& model, const Eigen::Matrix3d& yup_from_world) {
  Take take;
  take.info = in.take.info;
  take.rig = in.take.rig;
  for (Camera& c : take.rig.cameras) c.R = c.R * yup_from_world.transpose();  // cam_from_yup
  take.detections = in.take.detections;
  take.points.reserve(in.take.points.points.size());
  for (const Eigen::Matrix3Xd& p : in.take.points.points) take.points.push_back(yup_from_world * p);
  if (in.has_truth) {
    MarkerTrack truth;
    truth.names = model.marker_names();
    const NamedMarkerTrack& named = in.take.truth;
    for (int i = 0; i < named.size(); ++i) {
      Eigen::Matrix3Xd p = MarkerTrack::AbsentFrame(model.num_markers());
      for (int m = 0; m < model.num_markers(); ++m) {
        if (in.take_index[m] >= 0) p.col(m) = yup_from_world * named.positions[i].col(in.take_index[m]);
      }
      truth.frames.push_back(named.frames[i]);
      truth.positions.push_back(std::move(p));
    }
    take.truth = std::move(truth);
  }
  take.subject.skeleton = SubjectSkeleton(in.subject);
  take.subject.motion.frame_time_s = 1.0 / in.take.info.fps;
  take.subject.motion.values = Eigen::MatrixXd::Zero(1, take.subject.skeleton.num_channels);
  take.subject.info.path = in.subject_path;
  take.subject.info.format = "subject";
  return take;
}

nlohmann::json Matrix3Json(const Eigen::Matrix3d& m) {
  nlohmann::json j = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) j.push_back({m(r, 0), m(r, 1), m(r, 2)});
  return j;
}

nlohmann::json SubjectJson(const SubjectInputs& in) {
  std::vector<std::string> absent;
  for (size_t m = 0; m < in.subject.markers.size(); ++m) {
    if (in.take_index[m] < 0) absent.push_back(in.subject.markers[m].label);
  }
  return {{"path", in.subject_path},
          {"name", in.subject.name},
          {"markers", in.subject.markers.size()},
          {"markers_in_take", in.matched},
          {"markers_not_in_take", absent}};
}

// --init auto with a subject: the first frame's detections triangulated
// (with --input points: the frame's 3-D points themselves), the points
// labelled with the subject (subject/label_points.h) and the model fitted
// to the labelled points. The noise of the detections is not known before
// tracking, and at 10 mm of noise the default 3 px thresholds keep a third
// of the markers (too few to tell left from right), so the triangulation
// is tried at 1, 2, then 4 x auto_init.triangulation's thresholds until 80 %
// of the subject's markers are labelled; the scale that labels the most
// points wins (ties: the smaller).
struct SubjectInit {
  Eigen::VectorXd q;
  int points = 0;
  int labelled = 0;
  double fit_rms_mm = 0.0;
  double threshold_scale = 0.0;  // 0 with --input points
  double ms = 0.0;
  bool ok = false;
};

// A frame's points (3 x N, one per column) as the labeller takes them.
std::vector<Eigen::Vector3d> PointList(const Eigen::Matrix3Xd& x) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(static_cast<size_t>(x.cols()));
  for (Eigen::Index k = 0; k < x.cols(); ++k) out.push_back(x.col(k));
  return out;
}

// Labels `points` (one frame) with the subject and fits the model to them.
SubjectInit LabelAndFit(const SubjectInputs& in, const BodyModel& model, std::vector<Eigen::Vector3d> frame_points) {
  SubjectInit out;
  out.points = static_cast<int>(frame_points.size());
  if (frame_points.size() < 3) return out;
  const std::vector<std::vector<Eigen::Vector3d>> points{std::move(frame_points)};
  const PointLabelling lab = LabelPoints(in.subject, points);
  Eigen::Matrix3Xd target = MarkerTrack::AbsentFrame(model.num_markers());
  for (size_t p = 0; p < points[0].size(); ++p) {
    const int m = lab.labels[0][p];
    if (m < 0) continue;
    target.col(m) = points[0][p];
    ++out.labelled;
  }
  if (out.labelled >= 3) {
    out.q = lab.poses[0];
    BodyData data(model);
    const MarkerFitSummary s = FitPoseToMarkers(model, target, MarkerFitOptions{}, &out.q, &data);
    out.fit_rms_mm = 1000.0 * s.final_rms_m;
    out.ok = out.q.allFinite();
  }
  return out;
}

SubjectInit InitializeFromSubjectLabels(const SubjectInputs& in, const BodyModel& model, const Take& take, int frame,
                                        const TrackerOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  SubjectInit best;
  if (options.input == TrackInput::kPoints) {
    best = LabelAndFit(in, model, PointList(take.points[frame]));
  } else {
    for (const double scale : {1.0, 2.0, 4.0}) {
      TriangulationOptions tri_options = options.auto_init.triangulation;
      tri_options.epipolar_threshold_px *= scale;
      tri_options.reprojection_threshold_px *= scale;
      std::vector<Eigen::Vector3d> points;
      for (const TriangulatedPoint& p : TriangulateDetections(take.rig, take.detections, frame, tri_options)) {
        points.push_back(p.position);
      }
      SubjectInit out = LabelAndFit(in, model, std::move(points));
      out.threshold_scale = scale;
      if (scale == 1.0 || (out.ok && (!best.ok || out.labelled > best.labelled))) best = std::move(out);
      // Most of the subject's markers labelled: the thresholds were wide enough.
      if (best.ok && best.labelled >= 0.8 * static_cast<double>(model.num_markers())) break;
    }
  }
  best.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return best;
}

// The label name of every data row (slots: DetectionRowSlots), "" for -1.
std::vector<std::string> RowLabelNames(const std::vector<std::pair<int, int>>& slots,
                                       const std::vector<std::vector<int>>& labels,
                                       const std::vector<std::string>& names) {
  std::vector<std::string> out;
  out.reserve(slots.size());
  for (const auto& [slot, index] : slots) {
    const int m = labels[static_cast<size_t>(slot)][static_cast<size_t>(index)];
    out.push_back(m >= 0 ? names[static_cast<size_t>(m)] : std::string());
  }
  return out;
}

// joints.csv: the model's joint centres (l_hip, l_knee, ...: the origins of
// its 14 joints) of every pose, in the take's world (yup: the model's frame
// from it). The format of truth.csv, so that `swarmcap eval` compares them
// with a recording's own joint centres (the take's joint_centres.csv).
void WriteJointCentresCsv(const std::string& path, const BodyModel& model, const PoseTrack& poses,
                          const Eigen::Matrix3d& yup) {
  NamedMarkerTrack joints;
  for (int k = 0; k < kNumModelJoints; ++k) joints.names.emplace_back(ModelJointName(k));
  BodyData data(model);
  for (int i = 0; i < poses.size(); ++i) {
    ForwardKinematics(model, poses.q[static_cast<size_t>(i)], &data);
    Eigen::Matrix3Xd x(3, kNumModelJoints);
    for (int k = 0; k < kNumModelJoints; ++k) {
      x.col(k) = yup.transpose() * data.joint_origin[static_cast<size_t>(k)];
    }
    joints.frames.push_back(poses.frames[static_cast<size_t>(i)]);
    joints.positions.push_back(std::move(x));
  }
  WriteNamedMarkerCsv(path, joints);
}

// Each triangulated point of each frame: the (view, detection) pairs that
// support it (TriangulatedPoint::support).
using FrameSupports = std::vector<std::vector<std::pair<int, int>>>;

// The triangulated points (TriangulateDetections) of the frames of
// `range`, numbered from range.begin = 0; *per_frame: their mean count;
// *supports: each point's (view, detection) pairs.
std::vector<Eigen::Matrix3Xd> TriangulateTake(const Take& take, const TriangulationOptions& options,
                                              const FrameRange& range, double* per_frame,
                                              std::vector<FrameSupports>* supports) {
  std::vector<Eigen::Matrix3Xd> out;
  supports->clear();
  long total = 0;
  FrameObservations obs;  // one for the take: the rig prepared once
  obs.SetRig(take.rig);
  obs.set_nearest_grid(false);  // (NearestWithin only)
  for (int f = range.begin; f < range.end; ++f) {
    obs.SetFrame(take.detections, f);
    std::vector<TriangulatedPoint> points = TriangulateDetections(obs, options);
    out.push_back(PointPositions(points));
    supports->emplace_back();
    for (TriangulatedPoint& p : points) supports->back().push_back(std::move(p.support));
    total += static_cast<long>(out.back().cols());
  }
  *per_frame = out.empty() ? 0.0 : static_cast<double>(total) / static_cast<double>(out.size());
  return out;
}

// The labels of the labelled triangulated points given to the detections
// that support them (labelling: of the points of `supports`, frames from
// first_frame; labels[frame * views + view][k], LabelDetections'): a
// detection of a labelled point takes the point's label, and in each view
// a label so given is taken from any other detection that had it. On clean
// detections a point's supports are its marker's images, and the
// labeller's labels are those of the 3-D points (F1 1.0000 there), so
// the labels no longer depend on how well the model fits the skin (the
// squat's back markers sit 30-55 mm off the rigid-torso fit: their
// detections went unlabelled). Under noise the supports gather other
// detections within the loose thresholds (F1 0.01-0.05 lower than the
// markers' projections give), so it is for clean takes only
// (kPointLabelsNoiseMm).
void OverlayPointLabels(const PointLabelling& labelling,
                        const std::vector<FrameSupports>& supports, int first_frame,
                        int views, std::vector<std::vector<int>>* labels) {
  std::vector<int> given;  // per detection of a view: the point's label, -1 none
  for (size_t i = 0; i < labelling.labels.size() && i < supports.size(); ++i) {
    const std::vector<int>& point_label = labelling.labels[i];
    const size_t f = static_cast<size_t>(first_frame) + i;
    for (int v = 0; v < views; ++v) {
      const size_t slot = f * static_cast<size_t>(views) + static_cast<size_t>(v);
      if (slot >= labels->size()) return;
      std::vector<int>& l = (*labels)[slot];
      given.assign(l.size(), -1);
      std::vector<char> marker_given;
      for (size_t p = 0; p < point_label.size() && p < supports[i].size(); ++p) {
        const int m = point_label[p];
        if (m < 0) continue;
        for (const auto& [view, k] : supports[i][p]) {
          if (view != v || k < 0 || k >= static_cast<int>(l.size()) || given[static_cast<size_t>(k)] >= 0) continue;
          given[static_cast<size_t>(k)] = m;
          if (static_cast<int>(marker_given.size()) <= m) marker_given.resize(static_cast<size_t>(m) + 1, 0);
          marker_given[static_cast<size_t>(m)] = 1;
        }
      }
      for (size_t k = 0; k < l.size(); ++k) {
        if (given[k] >= 0) {
          l[k] = given[k];
        } else if (l[k] >= 0 && l[k] < static_cast<int>(marker_given.size()) && marker_given[static_cast<size_t>(l[k])]) {
          l[k] = -1;
        }
      }
    }
  }
}

// The labeller's poses polished by the marker fit (optim/marker_fit.h),
// held to them by this many metres per radian for each mm of the
// labeller's noise estimate (per axis), at least kPolishPriorMin: on clean
// points the polish is the fit of the labelled markers (the subject's
// floor when the labels are right: squat 15.74 -> 14.23 mm), on noisy ones
// it stays near the labeller's pose. 0.005 in session 9 (before the
// trajectory filter and the relabelling: 10 mm, squat 18.43 -> 18.27 mm,
// a weak hold 19.04); with them a weaker hold is better (x 0.3: noisy
// walk 6.60 -> 6.35, squat 15.66 -> 15.57, punch 9.63 -> 8.69 mm; x 0.1:
// 6.23, 15.70, 8.58; x 3: 7.05, 16.07, 10.60).
constexpr double kPolishPriorPerNoiseMm = 0.0015;
constexpr double kPolishPriorMin = 1e-3;
double PolishPriorWeight(double noise_mm) { return std::max(kPolishPriorMin, kPolishPriorPerNoiseMm * noise_mm); }

// The automatic trajectory filter (SubjectTrackSettings::points_filter_hz
// < 0): the cut-off of gait analysis' usual low-pass (Plug-in Gait's
// pipeline filters the trajectories before its model too), on when the
// labeller's noise estimate says the points are noisy (clean recordings
// read 0.1 mm).
constexpr double kAutoFilterHz = 6.0;
constexpr double kAutoFilterNoiseMm = 1.0;
// 2-D labels.csv from the labelled points' detections at most this much
// labeller noise estimate (mm per axis; clean recordings read 0.1).
constexpr double kPointLabelsNoiseMm = 1.0;

double ResolveFilterHz(double filter_hz, double noise_mm) {
  if (filter_hz >= 0.0) return filter_hz;
  return noise_mm > kAutoFilterNoiseMm ? kAutoFilterHz : 0.0;
}

// Each marker's labelled positions (targets[f].col(m), NaN when unlabelled)
// low-passed over time by a Gaussian of sd = fps / (2 pi cutoff_hz) frames
// (its gain at cutoff_hz is e^-1/2 = 0.61; taps to 3 sd): the
// weighted mean of the labelled samples in the window, for the frames
// that have a sample (a gap stays a gap).
std::vector<Eigen::Matrix3Xd> FilterTrajectories(const std::vector<Eigen::Matrix3Xd>& targets, double fps,
                                                 double cutoff_hz) {
  if (!(cutoff_hz > 0.0) || targets.empty()) return targets;
  return LowPassColumns(targets, GaussianLowPassTaps(fps, cutoff_hz, static_cast<int>(targets.size())), false);
}

// The labeller's poses of a take's points (take.points, in the model's
// frame): swarmcap label's labeller (subject/label_points.h) labels the
// points of every frame from the markers' own trajectories and the model
// (one-to-one); each frame's pose is its fit to the labelled points
// (their trajectories filtered at filter_hz, ResolveFilterHz), polished as
// above. *labelling: the labels and the labeller's figures; *filter_hz_used:
// the cut-off used (0: none); *ms: the wall time.
std::vector<Eigen::VectorXd> LabelledPoses(const Subject& subject, const Take& take, const BodyModel& model,
                                           double filter_hz, PointLabelling* labelling, double* filter_hz_used,
                                           double* ms) {
  const auto t0 = std::chrono::steady_clock::now();
  const int n = static_cast<int>(take.points.size());
  std::vector<std::vector<Eigen::Vector3d>> points;
  for (const Eigen::Matrix3Xd& x : take.points) points.push_back(PointList(x));
  PointLabelOptions label_options;
  label_options.fps = take.info.fps;
  *labelling = LabelPoints(subject, points, label_options);
  SWARMCAP_CHECK(static_cast<int>(labelling->poses.size()) == n);
  // The labelled points of every frame as the fit's targets, filtered.
  std::vector<Eigen::Matrix3Xd> targets(static_cast<size_t>(n), MarkerTrack::AbsentFrame(model.num_markers()));
  for (int f = 0; f < n; ++f) {
    const std::vector<int>& l = labelling->labels[static_cast<size_t>(f)];
    for (size_t k = 0; k < l.size(); ++k) {
      if (l[k] >= 0) {
        targets[static_cast<size_t>(f)].col(l[k]) =
            take.points[static_cast<size_t>(f)].col(static_cast<Eigen::Index>(k));
      }
    }
  }
  *filter_hz_used = ResolveFilterHz(filter_hz, labelling->noise_mm);
  targets = FilterTrajectories(targets, take.info.fps, *filter_hz_used);
  // The polish: the marker fit of `fit --subject` to each frame's labelled
  // (filtered) points, held to the labeller's pose.
  MarkerFitOptions polish;
  polish.prior_weight = PolishPriorWeight(labelling->noise_mm);
  BodyData data(model);
  std::vector<Eigen::VectorXd> poses = labelling->poses;
  for (int f = 0; f < n; ++f) {
    FitPoseToMarkers(model, targets[static_cast<size_t>(f)], polish, &poses[static_cast<size_t>(f)], &data);
  }
  *ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return poses;
}

// Adds the labeller's time (ms, the whole take's, with the triangulation
// that fed it on 2-D detections) to the frames' times: its start (the
// search of its first frames) to the first frame, the rest spread evenly.
void AddLabellerTime(double ms, const PointLabelling& labelling, TrackResult* r) {
  if (r->frames.empty()) return;
  const double start_ms = std::min(ms, 1000.0 * labelling.start_seconds);
  const double each = (ms - start_ms) / static_cast<double>(r->frames.size());
  for (FrameEstimate& e : r->frames) e.ms += each;
  r->frames.front().ms += start_ms;
}

// --input points by the labeller (SubjectTrackSettings::points_solver
// "labeller"): the poses of LabelledPoses, each frame with the tracker's
// cost and quality record on the same points, so frames.csv and
// summary.json read as the swarm's.
TrackResult TrackPointsByLabelling(const Subject& subject, const Take& take, const BodyModel& model,
                                   const TrackerOptions& options, const TrackProgress& progress, double filter_hz,
                                   PointLabelling* labelling, double* filter_hz_used) {
  double ms = 0.0;
  const std::vector<Eigen::VectorXd> poses =
      LabelledPoses(subject, take, model, filter_hz, labelling, filter_hz_used, &ms);
  const int n = static_cast<int>(poses.size());
  TrackResult r;
  r.fps = take.info.fps;
  r.noise_options = options;
  r.markers.names = model.marker_names();
  Tracker tracker(model, take.rig, take.info.fps, options);
  BodyData data(model);
  bool lost = false;
  for (int f = 0; f < n; ++f) {
    tracker.SetFrame(take.points[static_cast<size_t>(f)], f);
    FrameEstimate est;
    est.frame = f;
    est.q = poses[static_cast<size_t>(f)];
    est.fitness = tracker.Cost(est.q);
    est.evaluations = 1;
    ForwardKinematics(model, est.q, &data);
    est.quality = AssessFrame(model, tracker.observations(), data.markers, options.quality);
    est.status = FrameStatus(est.quality, lost);
    lost = est.quality.lost;
    r.poses.frames.push_back(f);
    r.poses.q.push_back(est.q);
    r.markers.frames.push_back(f);
    r.markers.positions.push_back(data.markers);
    r.frames.push_back(std::move(est));
    if (progress) progress(f + 1, n);
  }
  AddLabellerTime(ms, *labelling, &r);
  return r;
}

}  // namespace

FitReport FitSubjectToFolder(const std::string& take_dir, const std::string& subject_arg, const std::string& out_dir,
                             const OutputRule& rule, double match_px) {
  if (!(match_px > 0.0 && match_px <= 1000.0)) {
    throw UsageError(fmt::format("--match-px must be in (0, 1000] px, got {:g}", match_px));
  }
  OutputRule r = rule;
  r.inputs.push_back(take_dir);
  r.inputs.push_back(subject_arg);
  OutputFolder out(out_dir, r);
  const SubjectInputs in = ReadSubjectInputs(take_dir, subject_arg);
  if (!in.has_truth) {
    throw InputError(take_dir + "/truth.csv", 0, "", "no such file: fit needs the take's labelled markers");
  }
  const BodyModel model = SubjectMarkerModel(in.subject);
  const Eigen::Matrix3d yup = YUpFromTakeWorld(in.take.info, take_dir);
  const Take take = SubjectTake(in, model, yup);
  OracleFitResult fit = FitTakeToTruth(take, model);
  fit.poses.names = model.param_names();
  fit.markers.names = model.marker_names();
  // The ambiguity floor of 2-D labelling: the detections labelled by the
  // oracle fit's projections, by track --subject's rule.
  DetectionLabelOptions label_options;
  label_options.match_px = match_px;
  const std::vector<std::vector<int>> labels = LabelDetections(take.rig, take.detections, fit.markers, label_options);
  const std::vector<std::pair<int, int>> slots = DetectionRowSlots(
      take_dir + "/detections.csv", take.info.num_frames, static_cast<int>(take.info.views.size()));
  for (Eigen::Matrix3Xd& x : fit.markers.positions) x = yup.transpose() * x;  // the take's world
  FitReport report = FitReportOf(fit);
  std::error_code ec;
  const std::string true_labels = take_dir + "/detection_labels.csv";
  if (fs::exists(true_labels, ec)) {
    report.label_floor =
        ScoreRowLabels(RowLabelNames(slots, labels, model.marker_names()),
                       ReadRowLabelsCsv(true_labels, static_cast<long>(slots.size()), take_dir + "/detections.csv"));
  }
  EvalOptions eo;
  eo.truth_label = take_dir + "/truth.csv";
  eo.estimate_label = "fit";
  MarkerTrack truth = *take.truth;
  for (Eigen::Matrix3Xd& x : truth.positions) x = yup.transpose() * x;
  report.eval = Evaluate(truth, fit.markers, eo);
  nlohmann::json summary;
  summary["algorithm"] = "oracle-fit";
  summary["description"] =
      "the subject's 45-DOF model with its calibrated markers fitted by Levenberg-Marquardt to the take's labelled "
      "markers of every frame (warm start from the previous frame; markers missing in a frame left out): the "
      "floor no tracker with this subject can beat";
  summary["mean_fit_rms_mm"] = report.mean_rms_mm;
  summary["take"] = take_dir;
  summary["subject"] = SubjectJson(in);
  summary["yup_from_take_world"] = Matrix3Json(yup);
  summary["frames"] = report.frames;
  summary["median_ms"] = report.median_ms;
  summary["eval"] = EvalResultToJson(report.eval);
  summary["labels"] = {{"file", "labels.csv"}, {"match_px", match_px}};
  summary["joints"] = {{"file", "joints.csv"}, {"units", "metres"}};
  if (report.label_floor) summary["label_floor"] = LabelEvalToJson(*report.label_floor);
  std::vector<long> evals(fit.iterations.begin(), fit.iterations.end());
  WriteEstimateFiles(out, fit.poses, fit.markers, fit.rms_mm, evals, fit.ms, summary);
  WriteRowLabelsCsv(out.Path("labels.csv"), slots, labels, model.marker_names());
  WriteJointCentresCsv(out.Path("joints.csv"), model, fit.poses, yup);
  out.Commit();
  return report;
}

TrackReport TrackSubjectToFolder(const std::string& take_dir, const std::string& subject_arg,
                                 const std::string& out_dir, const TrackerOptions& options_in, bool quiet,
                                 const SmootherOptions& smoother, const OutputRule& rule, const FrameRange& frames,
                                 const SubjectTrackSettings& settings) {
  std::string error;
  const int label_passes = settings.label_passes;
  if (label_passes < 0 || label_passes > 10) {
    throw UsageError(fmt::format("--label-passes must be in 0..10, got {}", label_passes));
  }
  if (settings.points_solver != "labeller" && settings.points_solver != "swarm") {
    throw UsageError("--points-solver must be labeller or swarm, got " + QuoteInput(settings.points_solver));
  }
  if (!(settings.points_filter_hz <= 1000.0) || !std::isfinite(settings.points_filter_hz)) {
    throw UsageError(fmt::format("--points-filter-hz must be auto, 0 or in (0, 1000] Hz, got {:g}",
                                 settings.points_filter_hz));
  }
  if (settings.proposals != "labeller" && settings.proposals != "first" && settings.proposals != "none") {
    throw UsageError("--proposals must be labeller, first or none, got " + QuoteInput(settings.proposals));
  }
  if (!options_in.IsValid(&error)) throw UsageError(error);
  if (!smoother.IsValid(&error)) throw UsageError(error);
  if (options_in.init != "truth" && options_in.init != "auto") {
    throw UsageError("track --subject: --init must be truth or auto");
  }
  const bool points = options_in.input == TrackInput::kPoints;
  const bool labeller = points && settings.points_solver == "labeller";
  if (labeller && options_in.init == "truth") {
    throw UsageError("--input points: the labeller starts from the points themselves; --init truth needs "
                     "--points-solver swarm");
  }
  OutputRule r = rule;
  r.inputs.push_back(take_dir);
  r.inputs.push_back(subject_arg);
  OutputFolder out(out_dir, r);
  std::error_code ec;
  if (points && !fs::exists(take_dir + "/points.csv", ec)) {
    throw InputError(take_dir + "/points.csv", 0, "",
                     "no such file: --input points tracks the take's 3-D points (points.csv, written by synth "
                     "--markers); use --input detections");
  }
  const SubjectInputs in = ReadSubjectInputs(take_dir, subject_arg);
  const BodyModel model = SubjectMarkerModel(in.subject);
  const Eigen::Matrix3d yup = YUpFromTakeWorld(in.take.info, take_dir);
  const Take take = SubjectTake(in, model, yup);
  const FrameRange range = ResolveFrameRange(frames, take.info.num_frames);
  TrackerOptions options = options_in;
  SubjectInit init;
  if (options.init == "truth") {
    if (!take.truth) {
      throw InputError(take_dir + "/truth.csv", 0, "",
                       "--init truth needs the take's labelled markers; this take has none (use --init auto)");
    }
    if (std::find(take.truth->frames.begin(), take.truth->frames.end(), range.begin) == take.truth->frames.end()) {
      throw InputError(take_dir + "/truth.csv", 0, "frame",
                       fmt::format("--init truth needs the truth of frame {}; this truth.csv has none (use --init auto)",
                                   range.begin));
    }
  } else if (!labeller) {
    init = InitializeFromSubjectLabels(in, model, take, range.begin, options);
    if (init.ok) {
      options.init = "pose";
      options.init_pose = init.q;
    }  // else: the heading search of init.h (no labelling of the points)
  }
  TrackProgress progress;
  if (!quiet) {
    auto printer = std::make_shared<ProgressPrinter>("track", ::isatty(STDERR_FILENO) != 0);
    progress = [printer](int done, int total) { printer->Update(done, total); };
  }
  // The smoother reprojects into the detections: not for 3-D points.
  SmootherOptions smooth = smoother;
  if (points) smooth.mode = SmoothMode::kOff;
  PointLabelling labelling;
  double filter_hz = 0.0;  // the trajectory filter's cut-off used (0: none)
  FrameSolver solver;
  // 2-D detections with proposals: every frame's detections triangulated
  // (at the init's threshold scale), the points labelled over time by the
  // labeller, and its pose proposed to the tracker on each frame.
  const bool propose = !points && settings.proposals != "none";
  // (A filter's particle set carries between frames: it searches every frame.)
  const TrackerAlgorithm* algorithm = FindTrackerAlgorithm(options.algorithm);
  options.proposals_first = propose && settings.proposals == "first" && algorithm && !algorithm->keeps_particles;
  std::vector<Eigen::Matrix3Xd> triangulated;
  std::vector<FrameSupports> supports;  // the points' detections
  double triangulated_per_frame = 0.0;
  double triangulate_ms = 0.0, labeller_ms = 0.0;  // the whole take's
  if (propose) {
    TriangulationOptions to = options.auto_init.triangulation;
    const double scale = init.ok ? init.threshold_scale : 1.0;
    to.epipolar_threshold_px *= scale;
    to.reprojection_threshold_px *= scale;
    const auto t0 = std::chrono::steady_clock::now();
    triangulated = TriangulateTake(take, to, range, &triangulated_per_frame, &supports);
    triangulate_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    solver = [&](const Take& t, const BodyModel& m, const TrackerOptions& o, const TrackProgress& p) {
      Take with_points = t;
      with_points.points = triangulated;
      // The trajectory filter as for 3-D points (auto: on noisy points) when
      // the proposals come first: every noisy take measured better with it.
      // After a search they stay unfiltered: there the filter measured better
      // on two noisy takes and worse on three (docs/RESULTS.md).
      const double proposal_filter_hz = options.proposals_first ? -1.0 : 0.0;
      const std::vector<Eigen::VectorXd> proposed =
          LabelledPoses(in.subject, with_points, m, proposal_filter_hz, &labelling, &filter_hz, &labeller_ms);
      TrackResult r = TrackTake(t, m, o, p, nullptr, &proposed);
      // The frames' times include the triangulation and the labeller.
      AddLabellerTime(labeller_ms + triangulate_ms, labelling, &r);
      return r;
    };
  }
  if (labeller) {
    solver = [&](const Take& t, const BodyModel& m, const TrackerOptions& o, const TrackProgress& p) {
      return TrackPointsByLabelling(in.subject, t, m, o, p, settings.points_filter_hz, &labelling, &filter_hz);
    };
  }
  TrackReport report = TrackLoadedTake(take, take_dir, options, "", progress, smooth, range, &model, solver);
  if (labeller) {
    report.summary["algorithm"] = "point-labeller";
    report.summary["points_solver"] = {
        {"name", "labeller"},
        {"description",
         "swarmcap label's labeller (subject/label_points.h): the points labelled over time from the markers' "
         "own trajectories and the model, one-to-one; each frame's pose is its fit to the labelled points"},
        {"starts", labelling.starts},
        {"start_s", labelling.start_seconds},
        {"extra_markers", labelling.extra_markers},
        {"noise_estimate_mm", labelling.noise_mm},
        {"polish_prior_m_per_rad", PolishPriorWeight(labelling.noise_mm)},
        {"filter_hz", filter_hz}};
    report.summary["init"] = {{"mode", "auto"}, {"method", "point-labeller-start"}, {"starts", labelling.starts}};
  } else if (points) {
    report.summary["points_solver"] = {{"name", "swarm"}};
  } else {
    nlohmann::json pj = {{"mode", settings.proposals}};
    if (propose) {
      long won = 0, unsearched = 0;
      for (const FrameEstimate& e : report.result.frames) {
        won += e.proposal_won ? 1 : 0;
        unsearched += e.searched ? 0 : 1;
      }
      pj["triangulated_points_per_frame"] = triangulated_per_frame;
      pj["threshold_scale"] = init.ok ? init.threshold_scale : 1.0;
      pj["starts"] = labelling.starts;
      pj["noise_estimate_mm"] = labelling.noise_mm;
      pj["frames_won"] = won;
      pj["frames_not_searched"] = unsearched;
      const double frames = std::max<double>(1.0, static_cast<double>(report.result.frames.size()));
      pj["triangulate_ms_per_frame"] = triangulate_ms / frames;
      pj["labeller_ms_per_frame"] = labeller_ms / frames;
      pj["labeller_start_s"] = labelling.start_seconds;
      pj["filter_hz"] = filter_hz;
    }
    report.summary["proposals"] = pj;
  }
  if (options_in.init == "auto" && !labeller) {
    nlohmann::json& j = report.summary["init"];
    j["mode"] = "auto";
    j["method"] = init.ok ? "subject-labelling" : "heading-search";
    j["subject_labelling"] = {{points ? "points" : "triangulated_points", init.points},
                              {"labelled_points", init.labelled},
                              {"threshold_scale", init.threshold_scale},
                              {"fit_rms_mm", init.fit_rms_mm},
                              {"ms", init.ms}};
  }
  report.summary["subject"] = SubjectJson(in);
  report.summary["yup_from_take_world"] = Matrix3Json(yup);
  std::vector<std::vector<int>> labels;
  DetectionLabelOptions label_options;
  bool point_labels = false;  // 2-D: the labelled points' labels given to their detections
  if (points) {
    report.summary["input"] = "points";
    report.summary["likelihood_points"] = {{"gate_m", options.likelihood.point_gate_m},
                                           {"kernel_scale_m", options.likelihood.point_kernel_scale_m}};
    report.summary["quality"]["thresholds"]["match_m"] = options.quality.match_m;
    if (labeller) {
      // The labeller's own labels (frames outside --frames: none).
      labels.resize(take.points.size());
      for (size_t f = 0; f < take.points.size(); ++f) {
        const long i = static_cast<long>(f) - range.begin;
        labels[f] = i >= 0 && i < static_cast<long>(labelling.labels.size())
                        ? labelling.labels[static_cast<size_t>(i)]
                        : std::vector<int>(static_cast<size_t>(take.points[f].cols()), -1);
      }
    } else {
      // Within the likelihood's gate: a point the tracked marker explains.
      labels = LabelFramePoints(take.points, report.result.markers, options.likelihood.point_gate_m);
    }
  } else {
    label_options.match_px = std::max(options.quality.match_px, report.result.noise_options.quality.match_px);
    label_options.refine_passes = label_passes;
    labels = LabelDetections(take.rig, take.detections, report.result.markers, label_options);
    point_labels = propose && labelling.noise_mm <= kPointLabelsNoiseMm;
    if (point_labels) {
      OverlayPointLabels(labelling, supports, range.begin, static_cast<int>(take.rig.num_cameras()), &labels);
    }
  }
  long labelled = 0, total = 0;
  for (const std::vector<int>& l : labels) {
    total += static_cast<long>(l.size());
    for (int m : l) labelled += m >= 0 ? 1 : 0;
  }
  if (points) {
    report.summary["labels"] = {{"file", "labels.csv"}, {"match_m", options.likelihood.point_gate_m},
                                {"labelled", labelled}, {"points", total}};
  } else {
    report.summary["labels"] = {{"file", "labels.csv"},         {"match_px", label_options.match_px},
                                {"refine_passes", label_passes}, {"labelled", labelled},
                                {"detections", total},           {"from_labelled_points", point_labels}};
  }
  for (Eigen::Matrix3Xd& x : report.result.markers.positions) x = yup.transpose() * x;  // the take's world
  report.summary["c3d"] = {{"file", "markers.c3d"}, {"units", "mm"}};
  report.summary["joints"] = {{"file", "joints.csv"}, {"units", "metres"}};
  WriteTrackFiles(out, report.result, report.motion, report.summary);
  const std::vector<std::pair<int, int>> slots =
      points ? PointRowSlots(take_dir + "/points.csv", take.info.num_frames)
             : DetectionRowSlots(take_dir + "/detections.csv", take.info.num_frames,
                                 static_cast<int>(take.info.views.size()));
  WriteRowLabelsCsv(out.Path("labels.csv"), slots, labels, model.marker_names());
  // The tracked markers as a labelled C3D (what Vicon, Qualisys, Visual3D
  // and OpenSim open), on the take's frame grid.
  const MarkerTable table =
      MarkerTableFromTrack(report.result.markers, take.info.fps, out.Path("markers.csv"));
  WriteC3d(C3dFromMarkerTable(table, "mm"), out.Path("markers.c3d"));
  WriteJointCentresCsv(out.Path("joints.csv"), model, report.result.poses, yup);
  out.Commit();
  return report;
}

}  // namespace swarmcap::exe
