#include "swarmcap/track/init.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>

#include "swarmcap/body/kinematics.h"
#include "swarmcap/geometry/rotation.h"
#include "swarmcap/optim/marker_fit.h"
#include "swarmcap/track/tracker.h"
#include "swarmcap/util/error.h"

namespace swarmcap {
namespace {

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// Streams of the automatic initialisation, apart from the frames' (which
// use the frame index).
constexpr uint64_t kInitStreamBase = uint64_t{1} << 40;

// The 3-D likelihood's gate during the hypothesis search on 3-D points
// (the wide 2-D gate's role: 150 px is ~0.6 m at the subject; half of it,
// since a 3-D distance has no depth ambiguity).
constexpr double kWidePointGateM = 0.3;

}  // namespace

Eigen::VectorXd FitPoseToPoints(const BodyModel& model, const Eigen::Matrix3Xd& points, Eigen::VectorXd q,
                                int iterations, double max_pair_m) {
  BodyData data(model);
  const Eigen::Index np = points.cols();
  std::vector<int> previous;
  MarkerFitOptions fo;
  fo.max_iterations = 30;
  for (int it = 0; it < iterations; ++it) {
    ForwardKinematics(model, q, &data);
    struct Pair {
      double d2;
      int marker, point;
    };
    std::vector<Pair> pairs;
    for (int m = 0; m < model.num_markers(); ++m) {
      for (Eigen::Index p = 0; p < np; ++p) {
        const double d2 = (data.markers.col(m) - points.col(p)).squaredNorm();
        if (d2 <= max_pair_m * max_pair_m) pairs.push_back({d2, m, static_cast<int>(p)});
      }
    }
    std::stable_sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) { return a.d2 < b.d2; });
    std::vector<int> match(model.num_markers(), -1);
    std::vector<bool> used(np, false);
    for (const Pair& pr : pairs) {
      if (match[pr.marker] >= 0 || used[pr.point]) continue;
      match[pr.marker] = pr.point;
      used[pr.point] = true;
    }
    if (match == previous) break;
    previous = match;
    Eigen::Matrix3Xd target = MarkerTrack::AbsentFrame(model.num_markers());
    int matched = 0;
    for (int m = 0; m < model.num_markers(); ++m) {
      if (match[m] < 0) continue;
      target.col(m) = points.col(match[m]);
      ++matched;
    }
    if (matched < 4) break;
    FitPoseToMarkers(model, target, fo, &q, &data);
  }
  return q;
}

namespace {

// How much the feet point forward: the sum over the feet of the unit
// ankle -> toe direction dotted with the torso's normal
// (r_hip - l_hip) x (neck - mid-hip) (the shoulders when a hip is
// missing). Its sign for the rest pose says which way is forward. Absent
// markers (NaN) are skipped; 0 when nothing can be said.
double FeetForward(const Eigen::Matrix3Xd& m) {
  auto ok = [&](int k) { return m.col(k).allFinite(); };
  Eigen::Vector3d right, up;
  if (ok(kLHip) && ok(kRHip) && ok(kNeck)) {
    right = m.col(kRHip) - m.col(kLHip);
    up = m.col(kNeck) - 0.5 * (m.col(kLHip) + m.col(kRHip));
  } else if (ok(kLShoulder) && ok(kRShoulder) && ok(kPelvis)) {
    right = m.col(kRShoulder) - m.col(kLShoulder);
    up = 0.5 * (m.col(kLShoulder) + m.col(kRShoulder)) - m.col(kPelvis);
  } else {
    return 0.0;
  }
  const Eigen::Vector3d normal = right.cross(up).normalized();
  double sum = 0.0;
  for (const auto& [ankle, toe] : {std::pair{kLAnkle, kLToe}, std::pair{kRAnkle, kRToe}}) {
    if (!ok(ankle) || !ok(toe)) continue;
    const Eigen::Vector3d d = m.col(toe) - m.col(ankle);
    if (d.norm() > 0.0) sum += d.normalized().dot(normal);
  }
  return sum;
}

}  // namespace

bool AutoInitOptions::IsValid(std::string* error) const {
  auto fail = [&](const char* m) {
    if (error) *error = m;
    return false;
  };
  if (!triangulation.IsValid(error)) return false;
  if (yaw_hypotheses < 1) return fail("yaw_hypotheses must be >= 1");
  if (rounds < 1) return fail("rounds must be >= 1");
  if (!(start_sigma_scale >= 1.0) || !std::isfinite(start_sigma_scale)) {
    return fail("start_sigma_scale must be >= 1");
  }
  if (final_rounds < 0) return fail("final_rounds must be >= 0");
  if (!(label_tolerance_m > 0.0)) return fail("label_tolerance_m must be > 0");
  if (label_candidates < 1) return fail("label_candidates must be >= 1");
  if (icp_iterations < 0) return fail("icp_iterations must be >= 0");
  if (!(icp_max_pair_m > 0.0)) return fail("icp_max_pair_m must be > 0");
  if (!std::isfinite(wide_gate_px)) return fail("wide_gate_px must be finite");
  if (!(point_prior_scale_m > 0.0)) return fail("point_prior_scale_m must be > 0");
  if (!(point_prior_weight >= 0.0)) return fail("point_prior_weight must be >= 0");
  if (!(distinct_mm > 0.0) || !std::isfinite(distinct_mm)) return fail("distinct_mm must be > 0");
  if (!(ambiguity_ratio > 0.0 && ambiguity_ratio <= 1.0)) return fail("ambiguity_ratio must be in (0, 1]");
  return true;
}

nlohmann::json InitResult::ToJson() const {
  nlohmann::json j;
  j["mode"] = mode;
  j["cost"] = cost;
  j["evaluations"] = evaluations;
  j["ms"] = ms;
  if (mode == "truth") {
    j["fit_rms_mm"] = fit_rms_mm;
  } else if (mode == "pose") {
    // Given by the caller (TrackerOptions::init_pose): nothing more to say here.
  } else {
    j["triangulated_points"] = triangulated_points;
    j["labellings"] = labellings;
    j["root_guess"] = {root_guess.x(), root_guess.y(), root_guess.z()};
    j["hypothesis_yaw_deg"] = nlohmann::json::array();
    for (double y : hypothesis_yaw_rad) j["hypothesis_yaw_deg"].push_back(RadToDeg(y));
    j["hypothesis_cost"] = hypothesis_cost;
    j["best_hypothesis"] = best_hypothesis;
    // How sure the labelling is (init.h): best cost / best distinct other's.
    j["confidence"] = {{"cost_ratio", cost_ratio >= 0.0 ? nlohmann::json(cost_ratio) : nlohmann::json()},
                       {"second_cost", second_cost >= 0.0 ? nlohmann::json(second_cost) : nlohmann::json()},
                       {"second_distance_mm",
                        second_distance_mm >= 0.0 ? nlohmann::json(second_distance_mm) : nlohmann::json()},
                       {"ambiguous", ambiguous}};
  }
  return j;
}

InitResult InitializeFromTruth(const Take& take, const BodyModel& model) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!take.truth) {
    throw InputError("truth.csv", 0, "", "--init truth needs the take's ground truth (truth.csv); use --init auto");
  }
  const MarkerTrack& truth = *take.truth;
  int index = -1;
  for (int i = 0; i < truth.size(); ++i) {
    if (truth.frames[i] == 0) index = i;
  }
  if (index < 0) throw InputError("truth.csv", 0, "frame", "--init truth needs the truth of frame 0");
  // The oracle fit of frame 0, as FitTakeToTruth does it.
  InitResult out;
  out.mode = "truth";
  const Eigen::Matrix3Xd& target = truth.positions[index];
  out.q = InitialPoseFromMarkers(model, target);
  BodyData data(model);
  const MarkerFitSummary s = FitPoseToMarkers(model, target, MarkerFitOptions{}, &out.q, &data);
  out.fit_rms_mm = 1000.0 * s.final_rms_m;
  out.ms = MsSince(t0);
  return out;
}

namespace {

// InitializeAuto on the frame that set_frame puts into a tracker (the
// given one and the searches' own).
InitResult InitializeAutoOn(Tracker& tracker, const std::function<void(Tracker&)>& set_frame) {
  const auto t0 = std::chrono::steady_clock::now();
  const BodyModel& model = tracker.model();
  const TrackerOptions& options = tracker.options();
  const AutoInitOptions& ao = options.auto_init;
  InitResult out;
  out.mode = "auto";

  // Where the subject stands: the frame's detections as the tracker holds them.
  set_frame(tracker);
  const std::vector<TriangulatedPoint> points = tracker.frame_points();
  out.triangulated_points = static_cast<int>(points.size());
  Eigen::VectorXd rest = model.RestPose();
  BodyData data(model);
  ForwardKinematics(model, rest, &data);
  // (The root's origin is the pelvis marker of the 19.)
  const double rest_pelvis_above_lowest = data.joint_origin[kRootJoint](1) - data.markers.row(1).minCoeff();
  Eigen::Vector3d root = rest.head<3>();
  if (!points.empty()) {
    // Median horizontally (robust to a stray point), the lowest point for the floor.
    std::vector<double> xs, zs;
    double lowest = points[0].position.y();
    for (const TriangulatedPoint& p : points) {
      xs.push_back(p.position.x());
      zs.push_back(p.position.z());
      lowest = std::min(lowest, p.position.y());
    }
    auto median = [](std::vector<double> v) {
      std::sort(v.begin(), v.end());
      const size_t n = v.size();
      return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
    };
    root = Eigen::Vector3d(median(xs), lowest + rest_pelvis_above_lowest, median(zs));
  }
  out.root_guess = root;

  // The hypothesis search, with a widened gate for a wide basin.
  TrackerOptions wide = options;
  if (wide.likelihood.type == "robust" && ao.wide_gate_px > 0.0) {
    wide.likelihood.gate_px = std::max(wide.likelihood.gate_px, ao.wide_gate_px);
    if (wide.likelihood.miss_penalty_px2 >= 0.0) wide.likelihood.miss_penalty_px2 = -1.0;  // rho(gate)
  }
  if (wide.likelihood.type == "points" && ao.wide_gate_px > 0.0) {
    wide.likelihood.point_gate_m = std::max(wide.likelihood.point_gate_m, kWidePointGateM);
  }
  // Anatomical limits keep knees and elbows from bending backwards, which
  // would let a body facing the other way (left and right swapped) explain
  // the detections as well as the right one.
  const BodyModel limited = ao.anatomical_limits ? model.WithLimits(AnatomicalLimits(model)) : model;
  Tracker search(limited, tracker.rig(), tracker.fps(), wide);
  set_frame(search);
  const Eigen::Matrix3Xd pts = PointPositions(points);
  if (ao.point_prior_weight > 0.0 && !points.empty()) search.SetPointPrior(pts, ao.point_prior_scale_m, ao.point_prior_weight);
  Eigen::VectorXd best_q;
  double best_cost = 0.0;
  std::vector<std::pair<double, Eigen::VectorXd>> eligible;  // (cost, pose) of every hypothesis
  // Hypotheses from labelled points: each labelling is fitted by
  // Levenberg-Marquardt, put into the limits and swept once. (The labeller
  // knows the 19 markers' geometry only: a model with a subject's markers
  // takes the heading search.)
  if (ao.label_points && model.builtin_markers() && !points.empty()) {
    const std::vector<Eigen::Matrix3Xd> labelled = LabelPoints(model, pts, ao.label_tolerance_m, ao.label_candidates);
    out.labellings = static_cast<int>(labelled.size());
    MarkerFitOptions fo;
    Tracker free_search(model, tracker.rig(), tracker.fps(), wide);
    set_frame(free_search);
    if (ao.point_prior_weight > 0.0) free_search.SetPointPrior(pts, ao.point_prior_scale_m, ao.point_prior_weight);
    // A torso facing the wrong way (left and right swapped) fits the points
    // nearly as well; its feet then point backwards. Labellings whose feet
    // point forward are preferred.
    const double rest_sign = FeetForward(data.markers) >= 0.0 ? 1.0 : -1.0;  // data: the rest pose
    std::vector<bool> forward(labelled.size());
    bool any_forward = false;
    for (size_t h = 0; h < labelled.size(); ++h) {
      forward[h] = rest_sign * FeetForward(labelled[h]) > 0.0;
      any_forward = any_forward || forward[h];
    }
    bool have = false;
    for (size_t h = 0; h < labelled.size(); ++h) {
      Eigen::VectorXd q = InitialPoseFromMarkers(model, labelled[h]);
      FitPoseToMarkers(model, labelled[h], fo, &q, &data);
      const SweepResult s = free_search.Sweep(q, 1.0, kInitStreamBase + (uint64_t{1} << 29) + h);
      out.evaluations += s.evaluations + 1;
      const double cost = free_search.Cost(s.q);
      out.hypothesis_yaw_rad.push_back(s.q[3]);
      out.hypothesis_cost.push_back(cost);
      eligible.emplace_back(cost, s.q);  // every hypothesis, also one the feet rule rejects
      if (any_forward && !forward[h]) continue;
      if (!have || cost < best_cost) {
        have = true;
        best_cost = cost;
        best_q = s.q;
        out.best_hypothesis = static_cast<int>(h);
      }
    }
  }
  // Without a labelling: the search over headings.
  const int nh = out.labellings > 0 ? 0 : ao.yaw_hypotheses;
  for (int h = 0; h < nh; ++h) {
    Eigen::VectorXd q = rest;
    q.head<3>() = root;
    const double yaw = 2.0 * kPi * h / nh;
    q[3] = yaw;
    q[4] = 0.0;
    q[5] = 0.0;
    for (int r = 0; r < ao.rounds; ++r) {
      const double t = ao.rounds > 1 ? static_cast<double>(r) / (ao.rounds - 1) : 1.0;
      const double scale = std::pow(ao.start_sigma_scale, 1.0 - t);
      const SweepResult s = search.Sweep(q, scale, kInitStreamBase + static_cast<uint64_t>(h) * 1024 + r);
      out.evaluations += s.evaluations;
      q = s.q;
    }
    if (ao.icp_iterations > 0 && !points.empty()) {
      Eigen::VectorXd fitted = FitPoseToPoints(model, pts, q, ao.icp_iterations, ao.icp_max_pair_m);
      limited.ClampToLimits(&fitted);
      const SweepResult s = search.Sweep(fitted, 1.0, kInitStreamBase + static_cast<uint64_t>(h) * 1024 + 512);
      out.evaluations += s.evaluations;
      if (search.Cost(s.q) < search.Cost(q)) q = s.q;
      out.evaluations += 2;
    }
    // Rank the hypotheses (with the point prior).
    const double cost = search.Cost(q);
    ++out.evaluations;
    out.hypothesis_yaw_rad.push_back(yaw);
    out.hypothesis_cost.push_back(cost);
    eligible.emplace_back(cost, q);
    if (h == 0 || cost < best_cost) {
      best_cost = cost;
      best_q = q;
      out.best_hypothesis = static_cast<int>(out.hypothesis_cost.size()) - 1;
    }
  }
  // How sure: the best distinct other hypothesis.
  if (eligible.size() > 1) {
    ForwardKinematics(model, best_q, &data);
    const Eigen::Matrix3Xd best_markers = data.markers;
    for (const auto& [cost, q] : eligible) {
      ForwardKinematics(model, q, &data);
      const double d_mm = 1000.0 * (data.markers - best_markers).colwise().norm().mean();
      if (d_mm <= ao.distinct_mm) continue;
      if (out.second_cost < 0.0 || cost < out.second_cost) {
        out.second_cost = cost;
        out.second_distance_mm = d_mm;
      }
    }
    if (out.second_cost > 0.0) {
      out.cost_ratio = best_cost / out.second_cost;
      out.ambiguous = out.cost_ratio >= ao.ambiguity_ratio;
    }
  }
  for (int r = 0; r < ao.final_rounds; ++r) {
    const SweepResult s = tracker.Sweep(best_q, 1.0, kInitStreamBase + (uint64_t{1} << 30) + r);
    out.evaluations += s.evaluations;
    best_q = s.q;
    best_cost = s.cost;
  }
  out.q = best_q;
  out.cost = ao.final_rounds > 0 ? best_cost : tracker.Cost(best_q);
  out.ms = MsSince(t0);
  return out;
}

}  // namespace

InitResult InitializeAuto(Tracker& tracker, const Detections& detections, int frame) {
  return InitializeAutoOn(tracker, [&](Tracker& t) { t.SetFrame(detections, frame); });
}

InitResult InitializeAuto(Tracker& tracker, const Eigen::Matrix3Xd& points, int frame) {
  return InitializeAutoOn(tracker, [&](Tracker& t) { t.SetFrame(points, frame); });
}

}  // namespace swarmcap
