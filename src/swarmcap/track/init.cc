#include "swarmcap/track/init.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include "swarmcap/body/kinematics.h"
#include "swarmcap/geometry/epipolar.h"
#include "swarmcap/geometry/rotation.h"
#include "swarmcap/geometry/triangulation.h"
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

}  // namespace

bool TriangulationOptions::IsValid(std::string* error) const {
  auto fail = [&](const char* m) {
    if (error) *error = m;
    return false;
  };
  if (!(epipolar_threshold_px > 0.0)) return fail("epipolar_threshold_px must be > 0");
  if (!(reprojection_threshold_px > 0.0)) return fail("reprojection_threshold_px must be > 0");
  if (min_views < 2) return fail("min_views must be >= 2");
  if (!(merge_distance_m >= 0.0)) return fail("merge_distance_m must be >= 0");
  return true;
}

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
  if (!std::isfinite(wide_gate_px)) return fail("wide_gate_px must be finite");
  return true;
}

std::vector<TriangulatedPoint> TriangulateDetections(const Rig& rig, const Detections& detections, int frame,
                                                     const TriangulationOptions& options) {
  const int nv = rig.num_cameras();
  SWARMCAP_CHECK(detections.num_views() == nv);
  SWARMCAP_CHECK(frame >= 0 && frame < detections.num_frames());
  // Undistorted detections, projection matrices and fundamental matrices.
  std::vector<std::vector<Eigen::Vector2d>> px(nv);
  std::vector<Matrix34d> proj(nv);
  for (int v = 0; v < nv; ++v) {
    const Camera& cam = rig.cameras[v];
    proj[v] = cam.ProjectionMatrix();
    const Eigen::Matrix2Xd& d = detections.At(frame, v);
    for (Eigen::Index k = 0; k < d.cols(); ++k) {
      px[v].push_back(cam.HasDistortion() ? cam.Undistort(d.col(k)) : Eigen::Vector2d(d.col(k)));
    }
  }
  const double thr2 = options.reprojection_threshold_px * options.reprojection_threshold_px;
  // The detection of view v nearest to the projection of x (undistorted), or -1.
  auto support = [&](int v, const Eigen::Vector3d& x, double* d2_out) {
    Eigen::Vector2d p;
    if (!rig.cameras[v].ProjectUndistorted(x, &p)) return -1;
    int best = -1;
    double best_d2 = thr2;
    for (int k = 0; k < static_cast<int>(px[v].size()); ++k) {
      const double d2 = (px[v][k] - p).squaredNorm();
      if (d2 < best_d2) {
        best_d2 = d2;
        best = k;
      }
    }
    *d2_out = best_d2;
    return best;
  };

  std::vector<TriangulatedPoint> candidates;
  std::vector<Matrix34d> sel_proj;
  std::vector<Eigen::Vector2d> sel_px;
  for (int i = 0; i < nv; ++i) {
    for (int j = i + 1; j < nv; ++j) {
      const Eigen::Matrix3d f = FundamentalMatrix(rig.cameras[i], rig.cameras[j]);
      for (const Eigen::Vector2d& a : px[i]) {
        for (const Eigen::Vector2d& b : px[j]) {
          if (SymmetricEpipolarDistance(f, a, b) > options.epipolar_threshold_px) continue;
          const Matrix34d pair_p[2] = {proj[i], proj[j]};
          const Eigen::Vector2d pair_x[2] = {a, b};
          const TriangulationResult t = TriangulateDlt(pair_p, pair_x);
          if (!t.ok || !t.in_front_of_all) continue;
          // Every view that has a detection where the point projects.
          sel_proj.clear();
          sel_px.clear();
          for (int v = 0; v < nv; ++v) {
            double d2 = 0;
            const int k = support(v, t.point_world, &d2);
            if (k < 0) continue;
            sel_proj.push_back(proj[v]);
            sel_px.push_back(px[v][k]);
          }
          if (static_cast<int>(sel_proj.size()) < options.min_views) continue;
          const TriangulationResult all = TriangulateDlt(sel_proj, sel_px);
          if (!all.ok || !all.in_front_of_all) continue;
          // Keep it when every supporting view still agrees.
          double sum2 = 0;
          int views = 0;
          for (int v = 0; v < nv; ++v) {
            double d2 = 0;
            if (support(v, all.point_world, &d2) < 0) continue;
            sum2 += d2;
            ++views;
          }
          if (views < options.min_views) continue;
          TriangulatedPoint p;
          p.position = all.point_world;
          p.views = views;
          p.rms_px = std::sqrt(sum2 / views);
          candidates.push_back(p);
        }
      }
    }
  }
  // Most-supported, most-consistent first; merge duplicates (the same point
  // found from several view pairs).
  std::stable_sort(candidates.begin(), candidates.end(), [](const TriangulatedPoint& a, const TriangulatedPoint& b) {
    if (a.views != b.views) return a.views > b.views;
    return a.rms_px < b.rms_px;
  });
  std::vector<TriangulatedPoint> out;
  const double merge2 = options.merge_distance_m * options.merge_distance_m;
  for (const TriangulatedPoint& c : candidates) {
    bool dup = false;
    for (const TriangulatedPoint& o : out) {
      if ((o.position - c.position).squaredNorm() <= merge2) {
        dup = true;
        break;
      }
    }
    if (!dup) out.push_back(c);
  }
  return out;
}

nlohmann::json InitResult::ToJson() const {
  nlohmann::json j;
  j["mode"] = mode;
  j["cost"] = cost;
  j["evaluations"] = evaluations;
  j["ms"] = ms;
  if (mode == "truth") {
    j["fit_rms_mm"] = fit_rms_mm;
  } else {
    j["triangulated_points"] = triangulated_points;
    j["root_guess"] = {root_guess.x(), root_guess.y(), root_guess.z()};
    j["hypothesis_yaw_deg"] = nlohmann::json::array();
    for (double y : hypothesis_yaw_rad) j["hypothesis_yaw_deg"].push_back(RadToDeg(y));
    j["hypothesis_cost"] = hypothesis_cost;
    j["best_hypothesis"] = best_hypothesis;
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

InitResult InitializeAuto(Tracker& tracker, const Detections& detections, int frame) {
  const auto t0 = std::chrono::steady_clock::now();
  const BodyModel& model = tracker.model();
  const TrackerOptions& options = tracker.options();
  const AutoInitOptions& ao = options.auto_init;
  InitResult out;
  out.mode = "auto";

  // Where the subject stands.
  const std::vector<TriangulatedPoint> points =
      TriangulateDetections(tracker.rig(), detections, frame, ao.triangulation);
  out.triangulated_points = static_cast<int>(points.size());
  Eigen::VectorXd rest = model.RestPose();
  BodyData data(model);
  ForwardKinematics(model, rest, &data);
  const double rest_pelvis_above_lowest = data.markers(1, kPelvis) - data.markers.row(1).minCoeff();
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
  Tracker search(model, tracker.rig(), tracker.fps(), wide);
  search.SetFrame(detections, frame);
  tracker.SetFrame(detections, frame);
  const int nh = ao.yaw_hypotheses;
  Eigen::VectorXd best_q;
  double best_cost = 0.0;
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
    // Rank the hypotheses with the tracking likelihood.
    const double cost = tracker.Cost(q);
    ++out.evaluations;
    out.hypothesis_yaw_rad.push_back(yaw);
    out.hypothesis_cost.push_back(cost);
    if (h == 0 || cost < best_cost) {
      best_cost = cost;
      best_q = q;
      out.best_hypothesis = h;
    }
  }
  for (int r = 0; r < ao.final_rounds; ++r) {
    const SweepResult s = tracker.Sweep(best_q, 1.0, kInitStreamBase + (uint64_t{1} << 30) + r);
    out.evaluations += s.evaluations;
    best_q = s.q;
    best_cost = s.cost;
  }
  out.q = best_q;
  out.cost = best_cost;
  out.ms = MsSince(t0);
  return out;
}

}  // namespace swarmcap
