#include "swarmcap/synth/marker_synth.h"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "swarmcap/body/body_model.h"
#include "swarmcap/camera/calibration_check.h"
#include "swarmcap/camera/calibration_io.h"
#include "swarmcap/synth/synthesize.h"
#include "swarmcap/synth/detection_draws.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/random.h"
#include "swarmcap/util/text.h"

namespace swarmcap {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// The stream of a frame's points.csv shuffle: beside the (frame, view) streams (views < 2^32).
constexpr uint64_t kPointsStream = uint64_t{1} << 32;

int JointOfSegment(const std::string& segment) {
  for (int k = 0; k < kNumModelJoints; ++k) {
    if (ModelJointName(k) == segment) return k;
  }
  return -1;
}

nlohmann::json MatrixJson(const Eigen::Matrix3d& m) {
  nlohmann::json j = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) j.push_back({m(r, 0), m(r, 1), m(r, 2)});
  return j;
}
nlohmann::json VecJson(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// The joint centres a Plug-in Gait model writes as segment points
// (docs.vicon.com "Plug-in Gait bones"): the femur's proximal point is
// the hip joint centre and its origin the knee's; the tibia's origin the
// ankle's; the humerus' proximal point the shoulder's and its origin the
// elbow's; the radius' origin the wrist's.
struct PigJointPoint {
  const char* point;
  int joint;
};
constexpr PigJointPoint kPigJointPoints[] = {
    {"LFEP", kLHipJoint},      {"LFEO", kLKneeJoint},  {"LTIO", kLAnkleJoint}, {"RFEP", kRHipJoint},
    {"RFEO", kRKneeJoint},     {"RTIO", kRAnkleJoint}, {"LHUP", kLShoulderJoint}, {"LHUO", kLElbowJoint},
    {"LRAO", kLWristJoint},    {"RHUP", kRShoulderJoint}, {"RHUO", kRElbowJoint}, {"RRAO", kRWristJoint},
};

// Which points of the file are Plug-in Gait joint centres: (point, model
// joint) in kPigJointPoints' order, the first point of each name.
std::vector<std::pair<int, int>> PigJointCentrePoints(const C3dData& data, const std::vector<C3dPointKind>& kinds) {
  std::vector<std::pair<int, int>> out;
  for (const PigJointPoint& j : kPigJointPoints) {
    for (int p = 0; p < data.num_points; ++p) {
      if (kinds[p] == C3dPointKind::kSegmentAxis && StripSubjectPrefix(data.labels[p]) == j.point) {
        out.emplace_back(p, j.joint);
        break;
      }
    }
  }
  return out;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  return v[mid];
}

// A label usable as a CSV field: ',' and control characters become '_'.
std::string CsvSafe(std::string s) {
  for (char& c : s) {
    if (c == ',' || c == '"' || static_cast<unsigned char>(c) < 0x20) c = '_';
  }
  return s;
}

}  // namespace

UpAxis RigUpAxis(const Rig& rig) {
  Eigen::Vector3d up = Eigen::Vector3d::Zero();
  for (const Camera& c : rig.cameras) up -= c.R.row(1).transpose();  // image y points down
  return DominantAxis(up);
}

bool MarkerSynthOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (c3d_path.empty()) return fail("--markers is required");
  if (rig.empty()) return fail("--rig must be pear16 or a calibration file");
  if (!(fps == 0.0 || (fps > 0.0 && fps <= kMaxSynthFps))) {
    return fail(fmt::format("--fps must be in (0, {:g}], got {:g}", kMaxSynthFps, fps));
  }
  for (size_t i = 0; i < views.size(); ++i) {
    if (views[i] < 0) return fail(fmt::format("--views: view {} is negative", views[i]));
    if (std::count(views.begin(), views.begin() + i, views[i]) > 0) {
      return fail(fmt::format("--views: view {} is listed twice", views[i]));
    }
  }
  if (place != "auto" && place != "none")
    return fail("--place must be auto or none, got " + QuoteInput(place));
  if (!(detection_rate >= 0.0 && detection_rate <= 1.0)) return fail("--detection-rate must be in [0, 1]");
  if (!(false_positives_pct >= 0.0 && false_positives_pct <= kMaxFalsePositivesPct)) {
    return fail(
        fmt::format("--false-positives must be in [0, {:g}] (percent of the labelled markers per view and "
                    "frame), got {:g}",
                    kMaxFalsePositivesPct, false_positives_pct));
  }
  if (clutter != "uniform" && clutter != "body") return fail("--clutter must be uniform or body");
  if (!(clutter_sigma_px > 0.0 && clutter_sigma_px <= 1e4))
    return fail("clutter sigma must be in (0, 10000] px");
  if (!(noise_mm >= 0.0 && noise_mm <= kMaxNoise))
    return fail(fmt::format("--noise-mm must be in [0, {:g}]", kMaxNoise));
  if (!(noise_px >= 0.0 && noise_px <= kMaxNoise))
    return fail(fmt::format("--noise-px must be in [0, {:g}]", kMaxNoise));
  if (frame_begin < 0 || frame_begin >= kMaxTakeFrames) {
    return fail(fmt::format("--frames start must be in [0, {})", kMaxTakeFrames));
  }
  if (frame_end >= 0 && frame_end <= frame_begin) return fail("--frames A:B needs B > A");
  if (!(margin_px >= 0.0 && margin_px <= 1e4)) return fail("margin must be in [0, 10000] px");
  if (!(min_visible_fraction >= 0.0 && min_visible_fraction <= 1.0))
    return fail("visible fraction must be in [0, 1]");
  return true;
}

ResampledPoints ResampleC3dPoints(const C3dData& data, const std::vector<int>& point_ids, double fps) {
  ResampledPoints out;
  const int n_src = data.num_frames;
  if (n_src <= 0) return out;
  const double rate = data.rate_hz;
  SWARMCAP_CHECK(rate > 0.0 && fps > 0.0);
  const bool same = std::abs(fps - rate) <= 1e-9 * rate;
  const double n_out_d = same ? n_src : std::floor((n_src - 1) * fps / rate + 1e-9) + 1.0;
  if (!(n_out_d <= kMaxTakeFrames)) {
    throw UsageError(
        fmt::format("--fps {:g} on {} ({} frames at {:g} Hz) gives {:.0f} frames, more than the limit of {}",
                    fps, QuoteInput(data.path), n_src, rate, n_out_d, kMaxTakeFrames));
  }
  out.num_frames = static_cast<int>(n_out_d);
  auto sample = [&](int f, int p) -> Eigen::Vector3d {
    if (data.Missing(f, p)) return Eigen::Vector3d::Constant(kNaN);
    const size_t s = data.Index(f, p);
    return Eigen::Vector3d(data.xyz[3 * s], data.xyz[3 * s + 1], data.xyz[3 * s + 2]);
  };
  for (int p : point_ids) {
    Eigen::Matrix3Xd x(3, out.num_frames);
    for (int k = 0; k < out.num_frames; ++k) {
      if (same) {
        x.col(k) = sample(k, p);
        continue;
      }
      const double s = k * rate / fps;
      int i0 = static_cast<int>(std::floor(s + 1e-9));
      double a = s - i0;
      if (a < 1e-9) a = 0.0;
      i0 = std::min(i0, n_src - 1);
      if (a == 0.0) {
        x.col(k) = sample(i0, p);
      } else if (i0 + 1 >= n_src) {
        x.col(k) = Eigen::Vector3d::Constant(kNaN);
      } else {
        const Eigen::Vector3d x0 = sample(i0, p), x1 = sample(i0 + 1, p);
        // A missing neighbour stays missing (NaN propagates): a gap is never filled.
        x.col(k) = (1.0 - a) * x0 + a * x1;
      }
    }
    out.points.push_back(std::move(x));
  }
  return out;
}

MarkerTake SynthesizeFromMarkers(const C3dData& data, const MarkerSynthOptions& options,
                                 MarkerSynthSummary* summary_out) {
  std::string error;
  if (!options.IsValid(&error)) throw UsageError(error);
  MarkerSynthSummary summary;
  const double mpu = data.MetresPerUnit();
  if (!(mpu > 0.0)) {
    throw InputError(data.path, 0, "POINT:UNITS",
                     "unknown unit " + QuoteInput(data.units) + " (expected mm, cm or m)");
  }
  if (!(data.rate_hz > 0.0 && std::isfinite(data.rate_hz))) {
    throw InputError(data.path, 0, "POINT:RATE",
                     fmt::format("needs a positive frame rate, got {:g}", data.rate_hz));
  }

  // The recorded points: labelled markers first (their names), then the unlabelled ones.
  const std::vector<C3dPointKind> kinds = ClassifyPoints(data);
  std::vector<int> marker_points, ghost_points;
  std::vector<std::string> names;
  for (int p = 0; p < data.num_points; ++p) {
    if (kinds[p] == C3dPointKind::kUnlabelled) ghost_points.push_back(p);
    if (kinds[p] != C3dPointKind::kMarker) continue;
    std::string name = CsvSafe(StripSubjectPrefix(data.labels[p]));
    // Two subjects' markers of the same name keep their prefixes apart.
    if (std::find(names.begin(), names.end(), name) != names.end()) name = CsvSafe(data.labels[p]);
    if (std::find(names.begin(), names.end(), name) != names.end()) name += fmt::format("#{}", p + 1);
    names.push_back(name);
    marker_points.push_back(p);
  }
  const int num_markers = static_cast<int>(names.size());
  if (num_markers == 0) {
    throw InputError(
        data.path, 0, "POINT:LABELS",
        fmt::format("no labelled marker trajectory among its {} points (a take needs the labelled "
                    "markers as its truth)",
                    data.num_points));
  }
  if (data.num_frames == 0) throw InputError(data.path, 0, "POINT:FRAMES", "holds no frame");

  // Resample, then keep the frames asked for.
  const double fps = options.fps > 0.0 ? options.fps : data.rate_hz;
  if (!(fps <= kMaxSynthFps)) {
    throw UsageError(fmt::format("the recording's rate {:g} Hz is above --fps's limit {:g}: give --fps", fps,
                                 kMaxSynthFps));
  }
  std::vector<int> all_points = marker_points;
  all_points.insert(all_points.end(), ghost_points.begin(), ghost_points.end());
  const ResampledPoints rs = ResampleC3dPoints(data, all_points, fps);
  const int total = rs.num_frames;
  const int begin = options.frame_begin;
  const int end = options.frame_end < 0 ? total : std::min(options.frame_end, total);
  if (begin >= end) {
    throw UsageError(
        fmt::format("--frames {}:{} selects no frame (the recording has {} frames at {:g} fps)", begin,
                    options.frame_end < 0 ? std::string() : std::to_string(options.frame_end), total, fps));
  }
  const int n = end - begin;
  const int num_all = static_cast<int>(all_points.size());
  // lab[f] : 3 x num_all, metres, file axes; NaN = missing.
  std::vector<Eigen::Matrix3Xd> lab(n, Eigen::Matrix3Xd(3, num_all));
  for (int i = 0; i < num_all; ++i) {
    for (int f = 0; f < n; ++f) lab[f].col(i) = mpu * rs.points[i].col(begin + f);
  }

  // The marker set decides which markers are head and legs (the up axis).
  const MarkerSet set = options.marker_set.markers.empty() ? BestBuiltinMarkerSet(names) : options.marker_set;
  std::vector<int> joints(num_markers, -1);
  int matched = 0;
  std::vector<std::string> unmatched;
  for (int m = 0; m < num_markers; ++m) {
    const int e = set.Find(names[m]);
    if (e >= 0) {
      joints[m] = JointOfSegment(set.markers[e].segment);
      ++matched;
    } else {
      unmatched.push_back(names[m]);
    }
  }

  // The rig.
  Rig full;
  const bool preset_rig = options.rig == "pear16";
  RigPreset preset;
  CalibrationReport cal_report;
  if (!preset_rig) {
    full = ReadCalibrationChecked(options.rig, CalibrationReadOptions{}, &cal_report);
    summary.rig_warnings = cal_report.warnings;
    summary.rig_up = RigUpAxis(full);
  } else {
    summary.rig_up = DominantAxis(Eigen::Vector3d::UnitY());  // Pear16Rig: world Y up
  }
  std::vector<int> views = options.views;
  if (views.empty()) {
    if (preset_rig) {
      views = {0, 4, 8, 12};
    } else {
      for (int v = 0; v < full.num_cameras(); ++v) views.push_back(v);
    }
  }
  const int rig_size = preset_rig ? preset.num_cameras : full.num_cameras();
  for (int v : views) {
    if (v >= rig_size) {
      throw UsageError(fmt::format("--views: view {} is not a view of the rig {} (it has views 0..{})", v,
                                   QuoteInput(options.rig), rig_size - 1));
    }
  }

  // Placement: world = R (metres, file axes) + t.
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Vector3d up_sum = Eigen::Vector3d::Zero();
  for (int f = 0; f < n; ++f) up_sum += HeadAboveLegs(lab[f].leftCols(num_markers), joints);
  summary.lab_up = DominantAxis(up_sum);
  Eigen::Vector3d trial_center_lab = Eigen::Vector3d::Zero(), volume_center = Eigen::Vector3d::Zero();
  bool any_sample = false;
  {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    for (int f = 0; f < n; ++f) {
      for (int m = 0; m < num_markers; ++m) {
        if (!lab[f].col(m).allFinite()) continue;
        lo = lo.cwiseMin(lab[f].col(m));
        hi = hi.cwiseMax(lab[f].col(m));
        any_sample = true;
      }
    }
    if (any_sample) trial_center_lab = 0.5 * (lo + hi);
  }
  if (!any_sample) {
    throw InputError(
        data.path, 0, "POINT:DATA",
        fmt::format("every labelled marker is missing in the frames {}..{} used", begin, end - 1));
  }
  if (options.place == "auto") {
    if (summary.lab_up.found) R = summary.rig_up.YUpFromLab().transpose() * summary.lab_up.YUpFromLab();
    if (preset_rig) {
      volume_center = preset.volume_center;
    } else {
      const RigScale scale = MeasureRigScale(full);
      if (!scale.has_volume) {
        throw UsageError(
            fmt::format("--place auto: the cameras of {} do not look at a common volume (their optical "
                        "axes do not meet); give --place none",
                        QuoteInput(options.rig)));
      }
      volume_center = scale.volume_center;
    }
    t = volume_center - R * trial_center_lab;
  }
  std::vector<Eigen::Matrix3Xd> world(n);
  for (int f = 0; f < n; ++f) world[f] = (R * lab[f]).colwise() + t;

  // The recording's own joint centres (evaluation only), placed like the markers.
  NamedMarkerTrack joint_centres;
  const std::vector<std::pair<int, int>> pig = PigJointCentrePoints(data, kinds);
  nlohmann::json pig_points = nlohmann::json::object();
  if (!pig.empty()) {
    std::vector<int> ids;
    for (const auto& [p, joint] : pig) {
      ids.push_back(p);
      joint_centres.names.emplace_back(ModelJointName(joint));
      pig_points[joint_centres.names.back()] = data.labels[p];
    }
    const ResampledPoints jc = ResampleC3dPoints(data, ids, fps);
    for (int f = 0; f < n; ++f) {
      Eigen::Matrix3Xd x(3, static_cast<Eigen::Index>(ids.size()));
      for (size_t i = 0; i < ids.size(); ++i) {
        x.col(static_cast<Eigen::Index>(i)) = R * (mpu * jc.points[i].col(begin + f)) + t;
      }
      joint_centres.frames.push_back(f);
      joint_centres.positions.push_back(std::move(x));
    }
  }

  // Truth and the pear16 fit (labelled markers only: a far reflection must not shrink the subject).
  NamedMarkerTrack truth;
  truth.names = names;
  long marker_samples = 0, marker_missing = 0;
  std::vector<Eigen::Vector3d> cloud_cols;
  for (int f = 0; f < n; ++f) {
    truth.frames.push_back(f);
    truth.positions.push_back(world[f].leftCols(num_markers));
    for (int m = 0; m < num_markers; ++m) {
      ++marker_samples;
      if (world[f].col(m).allFinite()) {
        cloud_cols.push_back(world[f].col(m));
      } else {
        ++marker_missing;
      }
    }
  }
  summary.gap_pct = 100.0 * static_cast<double>(marker_missing) / static_cast<double>(marker_samples);
  Rig rig;
  if (preset_rig) {
    Eigen::Matrix3Xd cloud(3, static_cast<Eigen::Index>(cloud_cols.size()));
    for (size_t i = 0; i < cloud_cols.size(); ++i) cloud.col(static_cast<Eigen::Index>(i)) = cloud_cols[i];
    rig = SelectViews(FitRigToPoints(preset, cloud, options.margin_px), views);
  } else {
    rig = SelectViews(full, views);
  }
  const int num_views = rig.num_cameras();

  // Detections.
  Detections det(n, num_views);
  DetectionLabels labels;
  labels.num_views = num_views;
  labels.names = names;
  labels.labels.resize(static_cast<size_t>(n) * num_views);
  const double fp_mean = options.false_positives_pct / 100.0 * num_markers;
  const double noise_m = options.noise_mm / 1000.0;
  std::vector<CameraProjector> proj;
  for (const Camera& c : rig.cameras) proj.emplace_back(c);
  summary.detections_per_view.assign(num_views, 0);
  std::vector<long> visible(num_views, 0);
  std::vector<double> nn_px;
  for (int f = 0; f < n; ++f) {
    for (int v = 0; v < num_views; ++v) {
      Rng rng(DeriveSeed(options.seed, {static_cast<uint64_t>(f), static_cast<uint64_t>(v)}));
      const Camera& cam = rig.cameras[v];
      std::vector<Eigen::Vector2d> pts;
      std::vector<int> who;
      std::vector<Eigen::Vector2d> true_proj;  // clean projections of the labelled markers in the image
      for (int i = 0; i < num_all; ++i) {
        // Every random number is drawn whatever happens (as synthesize.cc).
        const MarkerDraws draws = DrawMarker(options.detection_rate, &rng);
        const bool labelled = i < num_markers;
        const Eigen::Vector3d x = world[f].col(i);
        if (!x.allFinite()) {  // a recorded gap: missed in every view
          if (labelled) ++summary.gap_misses;
          continue;
        }
        Eigen::Vector2d clean, px;
        bool clean_visible = false;
        const DrawnDetection d =
            DrawDetection(proj[v], cam, x, draws, noise_m, options.noise_px, &clean, &clean_visible, &px);
        if (labelled && clean_visible) {
          true_proj.push_back(clean);
          ++visible[v];
        }
        if (d != DrawnDetection::kDetected) {
          ++(d == DrawnDetection::kMissed ? summary.missed : summary.outside_image);
          continue;
        }
        pts.push_back(px);
        who.push_back(labelled ? i : -1);
        ++(labelled ? summary.marker_detections : summary.ghost_detections);
      }
      const int num_fp = rng.Poisson(fp_mean);
      AddClutterAndShuffle(cam, options.clutter, options.clutter_sigma_px, true_proj, num_fp, &rng, &pts, &who);
      summary.false_detections += num_fp;
      // Crowding of the labelled markers' projections (the 2-D labelling's ambiguity).
      for (size_t a = 0; a < true_proj.size(); ++a) {
        double best = std::numeric_limits<double>::infinity();
        for (size_t b = 0; b < true_proj.size(); ++b) {
          if (a != b) best = std::min(best, (true_proj[a] - true_proj[b]).squaredNorm());
        }
        if (std::isfinite(best)) nn_px.push_back(std::sqrt(best));
      }
      summary.detections_per_view[v] += static_cast<long>(pts.size());
      labels.labels[static_cast<size_t>(f) * num_views + v] = std::move(who);
      Eigen::Matrix2Xd& out = det.Mutable(f, v);
      out.resize(2, static_cast<Eigen::Index>(pts.size()));
      for (size_t i = 0; i < pts.size(); ++i) out.col(static_cast<Eigen::Index>(i)) = pts[i];
    }
  }
  const long present = marker_samples - marker_missing;
  for (int v = 0; v < num_views; ++v) {
    const double frac = present > 0 ? static_cast<double>(visible[v]) / present : 0.0;
    summary.visible_fraction.push_back(frac);
    if (frac < options.min_visible_fraction) summary.views_not_seeing.push_back(v);
  }
  summary.median_nn_px = Median(nn_px);
  summary.within_3px_pct =
      nn_px.empty() ? 0.0 : 100.0 * std::count_if(nn_px.begin(), nn_px.end(), [](double d) {
                              return d <= 3.0;
                            }) / static_cast<double>(nn_px.size());

  // 3-D points: every recorded point present in the frame (with perturb_points
  // DR, noise and FP applied in 3-D from a stream of their own), shuffled.
  PointFrames points;
  points.names = names;
  points.points.resize(n);
  points.labels.resize(n);
  const double fp3_mean = options.false_positives_pct / 100.0 * num_markers;
  for (int f = 0; f < n; ++f) {
    std::vector<Eigen::Vector3d> xs;
    std::vector<int> who;
    Rng perturb(DeriveSeed(options.seed, {static_cast<uint64_t>(f), kPointsStream + 1}));
    for (int i = 0; i < num_all; ++i) {
      const bool kept = !options.perturb_points || perturb.Uniform() < options.detection_rate;
      Eigen::Vector3d d3 = Eigen::Vector3d::Zero();
      if (options.perturb_points) d3 = Eigen::Vector3d(perturb.Normal(), perturb.Normal(), perturb.Normal());
      if (!world[f].col(i).allFinite() || !kept) continue;
      xs.push_back(world[f].col(i) + noise_m * d3);
      who.push_back(i < num_markers ? i : -1);
    }
    if (options.perturb_points) {
      // False points: uniform in the box of the frame's labelled markers grown by 0.5 m.
      Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
      for (int m = 0; m < num_markers; ++m) {
        if (!world[f].col(m).allFinite()) continue;
        lo = lo.cwiseMin(world[f].col(m));
        hi = hi.cwiseMax(world[f].col(m));
      }
      const int num_fp = perturb.Poisson(fp3_mean);
      for (int k = 0; k < num_fp && lo.allFinite(); ++k) {
        Eigen::Vector3d x;
        for (int a = 0; a < 3; ++a) x[a] = perturb.Uniform(lo[a] - 0.5, hi[a] + 0.5);
        xs.push_back(x);
        who.push_back(-1);
        ++summary.false_points;
      }
    }
    Rng rng(DeriveSeed(options.seed, {static_cast<uint64_t>(f), kPointsStream}));
    for (size_t i = xs.size(); i > 1; --i) {
      const size_t k = rng.UniformInt(i);
      std::swap(xs[i - 1], xs[k]);
      std::swap(who[i - 1], who[k]);
    }
    points.points[f].resize(3, static_cast<Eigen::Index>(xs.size()));
    for (size_t k = 0; k < xs.size(); ++k) points.points[f].col(static_cast<Eigen::Index>(k)) = xs[k];
    points.labels[f] = std::move(who);
    summary.points += static_cast<long>(xs.size());
  }

  MarkerTake take;
  take.info.fps = fps;
  take.info.num_frames = n;
  for (const Camera& c : rig.cameras) take.info.views.push_back(c.name);
  nlohmann::json src;
  src["c3d"] = options.c3d_path;
  src["format"] = "c3d";
  src["processor"] = std::string(C3dProcessorName(data.processor));
  src["sample_type"] = std::string(C3dSampleTypeName(data.sample_type));
  src["rate_hz"] = data.rate_hz;
  src["units"] = data.units;
  src["metres_per_unit"] = mpu;
  src["first_frame"] = data.first_frame;
  src["source_frames"] = data.num_frames;
  src["subjects"] = data.subjects;
  src["resampled_frames"] = total;
  src["resampled"] = std::abs(fps - data.rate_hz) > 1e-9 * data.rate_hz;
  src["frames_used"] = {begin, end};
  // Take frame k is at time (frames_used[0] + k) / fps from the recording's first frame.
  src["first_time_s"] = begin / fps;
  take.info.source = src;
  nlohmann::json mk;
  mk["model"] = kRecordedMarkerModel;
  mk["count"] = num_markers;
  mk["labels"] = names;
  std::vector<std::string> raw;
  for (int p : marker_points) raw.push_back(data.labels[p]);
  mk["c3d_labels"] = raw;
  mk["marker_set"] = set.name;
  mk["marker_set_matched"] = matched;
  mk["unmatched_labels"] = unmatched;
  mk["unlabelled_points"] = static_cast<int>(ghost_points.size());
  mk["gap_pct"] = summary.gap_pct;
  if (!pig.empty()) {
    mk["joint_centres"] = {{"file", "joint_centres.csv"},
                           {"model", "plug-in-gait"},
                           {"points", pig_points},
                           {"use", "evaluation only: swarmcap eval --truth joint_centres.csv --estimate "
                                   "EST/joints.csv"}};
  }
  take.info.markers = mk;
  nlohmann::json pl;
  pl["mode"] = options.place;
  pl["lab_up_axis"] = summary.lab_up.Name();
  pl["lab_up_axis_found"] = summary.lab_up.found;
  pl["rig_up_axis"] = summary.rig_up.Name();
  pl["world_from_lab_R"] = MatrixJson(R);
  pl["world_from_lab_t_m"] = VecJson(t);
  pl["lab_scale_m_per_unit"] = mpu;
  pl["rule"] = "x_world = R (lab_scale x_file) + t";
  pl["trial_center_lab_m"] = VecJson(trial_center_lab);
  pl["trial_center_world_m"] = VecJson(R * trial_center_lab + t);
  if (options.place == "auto") {
    pl["volume_center_m"] = VecJson(volume_center);
    pl["volume"] = preset_rig ? "pear16: (0, 1, 0), the ring then fitted around the markers"
                              : "the point nearest (least squares) to every camera's optical axis";
  }
  take.info.placement = pl;
  nlohmann::json syn;
  syn["generator"] = "swarmcap synth 0.1.0";
  syn["markers_c3d"] = options.c3d_path;
  syn["rig"] = options.rig;
  syn["rig_views"] = views;
  if (preset_rig) {
    syn["rig_preset"] = {{"num_cameras", preset.num_cameras},
                         {"width_px", preset.width_px},
                         {"height_px", preset.height_px},
                         {"horizontal_fov_deg", preset.horizontal_fov_deg},
                         {"margin_px", options.margin_px}};
  } else {
    syn["rig_format"] = CalibrationFormatName(cal_report.format);
    syn["rig_warnings"] = cal_report.warnings;
  }
  syn["fps"] = fps;
  syn["detection_rate"] = options.detection_rate;
  syn["false_positives_pct"] = options.false_positives_pct;
  syn["false_positives_unit"] = "percent of the labelled markers, per view per frame (Poisson mean)";
  syn["clutter"] = options.clutter;
  if (options.clutter == "body") syn["clutter_sigma_px"] = options.clutter_sigma_px;
  syn["noise_mm"] = options.noise_mm;
  syn["noise_px"] = options.noise_px;
  syn["perturb_points"] = options.perturb_points;
  syn["seed"] = options.seed;
  syn["visible_fraction"] = summary.visible_fraction;
  nlohmann::json not_seeing = nlohmann::json::array();
  for (int v : summary.views_not_seeing) {
    not_seeing.push_back(
        {{"view", v}, {"name", rig.cameras[v].name}, {"visible_fraction", summary.visible_fraction[v]}});
  }
  syn["min_visible_fraction"] = options.min_visible_fraction;
  syn["cameras_not_seeing_subject"] = not_seeing;
  syn["marker_nn_median_px"] = summary.median_nn_px;
  syn["marker_nn_within_3px_pct"] = summary.within_3px_pct;
  take.info.synthesis = syn;
  take.rig = rig;
  take.detections = std::move(det);
  take.detection_labels = std::move(labels);
  take.truth = std::move(truth);
  take.points = std::move(points);
  take.joint_centres = std::move(joint_centres);

  summary.frames = n;
  summary.views = num_views;
  summary.markers = num_markers;
  summary.unlabelled_points = static_cast<int>(ghost_points.size());
  summary.source_rate_hz = data.rate_hz;
  if (summary_out) *summary_out = summary;
  return take;
}

}  // namespace swarmcap
