#include "swarmcap/track/oracle_fit.h"

#include <chrono>
#include <filesystem>

#include "swarmcap/body/joint_mapping.h"
#include "swarmcap/body/kinematics.h"
#include "swarmcap/geometry/triangulation.h"
#include "swarmcap/likelihood/likelihood.h"
#include "swarmcap/io/bvh.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap {

BodyModel BuildTakeBodyModel(const Take& take, const std::string& mapping_path, LockRule lock_rule) {
  const JointMapping mapping = MapSkeleton(take.subject.skeleton, mapping_path);
  BodyModelOptions options;
  options.lock_rule = lock_rule;
  return BodyModel::Build(take.subject.skeleton, mapping, options, &take.subject.motion);
}

OracleFitResult FitTakeToTruth(const Take& take, const BodyModel& model, const MarkerFitOptions& options) {
  if (!take.truth) throw InputError("truth.csv", 0, "", "the take has no ground truth to fit");
  const MarkerTrack& truth = *take.truth;
  OracleFitResult out;
  BodyData data(model);
  Eigen::VectorXd q;
  for (int i = 0; i < truth.size(); ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const Eigen::Matrix3Xd& target = truth.positions[i];
    if (i == 0) q = InitialPoseFromMarkers(model, target);
    MarkerFitSummary s = FitPoseToMarkers(model, target, options, &q, &data);
    const auto t1 = std::chrono::steady_clock::now();
    out.poses.frames.push_back(truth.frames[i]);
    out.poses.q.push_back(q);
    out.markers.frames.push_back(truth.frames[i]);
    out.markers.positions.push_back(Eigen::Matrix3Xd(data.markers));
    out.rms_mm.push_back(1000.0 * s.final_rms_m);
    out.iterations.push_back(s.iterations);
    out.ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
  }
  return out;
}

RefineOptions DetectionFitOptions() {
  RefineOptions o;
  o.max_iterations = 50;
  o.huber_px = 4.0;
  o.prior_weight = 0.05;
  o.min_views = 1;
  return o;
}

OracleFitResult FitTakeToDetections(const Take& take, const DetectionLabels& labels, const BodyModel& model,
                                    const RefineOptions& options) {
  const Detections& det = take.detections;
  const int nv = det.num_views();
  SWARMCAP_CHECK(labels.num_views == nv);
  SWARMCAP_CHECK(labels.labels.size() == static_cast<size_t>(det.num_frames()) * nv);
  FrameObservations obs;
  obs.SetRig(take.rig);
  obs.set_nearest_grid(false);  // (NearestWithin only)
  std::vector<Matrix34d> proj(nv);
  for (int v = 0; v < nv; ++v) proj[v] = take.rig.cameras[v].ProjectionMatrix();
  OracleFitResult out;
  BodyData data(model);
  Eigen::VectorXd q;
  std::vector<RefinePair> pairs;
  for (int f = 0; f < det.num_frames(); ++f) {
    const auto t0 = std::chrono::steady_clock::now();
    obs.SetFrame(det, f);
    pairs.clear();
    std::vector<std::vector<int>> seen(model.num_markers());  // pair indices per marker
    for (int v = 0; v < nv; ++v) {
      const std::vector<int>& l = labels.At(f, v);
      SWARMCAP_CHECK(static_cast<int>(l.size()) == obs.num_detections(v));
      for (int k = 0; k < static_cast<int>(l.size()); ++k) {
        if (l[k] < 0) continue;
        seen[l[k]].push_back(static_cast<int>(pairs.size()));
        pairs.push_back({l[k], v, obs.undistorted(v).col(k)});
      }
    }
    // The labelled markers' 3-D positions (>= 2 views), for the start.
    Eigen::Matrix3Xd target = MarkerTrack::AbsentFrame(model.num_markers());
    int triangulated = 0;
    for (int m = 0; m < model.num_markers(); ++m) {
      if (seen[m].size() < 2) continue;
      std::vector<Matrix34d> p;
      std::vector<Eigen::Vector2d> x;
      for (int i : seen[m]) {
        p.push_back(proj[pairs[i].view]);
        x.push_back(pairs[i].detection);
      }
      const TriangulationResult t = TriangulateDlt(p, x);
      if (!t.ok || !t.in_front_of_all) continue;
      target.col(m) = t.point_world;
      ++triangulated;
    }
    if (q.size() == 0) {
      q = triangulated > 0 ? InitialPoseFromMarkers(model, target) : model.RestPose();
    }
    int iterations = 0;
    if (triangulated > 0) iterations += FitPoseToMarkers(model, target, MarkerFitOptions{}, &q, &data).iterations;
    RefineSummary s;
    if (!pairs.empty()) {
      s = RefinePoseToPairs(model, obs, options, pairs, &q, &data);
    } else {
      ForwardKinematics(model, q, &data);
    }
    iterations += s.iterations;
    const auto t1 = std::chrono::steady_clock::now();
    out.poses.frames.push_back(f);
    out.poses.q.push_back(q);
    out.markers.frames.push_back(f);
    out.markers.positions.push_back(Eigen::Matrix3Xd(data.markers));
    out.rms_mm.push_back(s.final_rms_px);
    out.iterations.push_back(iterations);
    out.ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
  }
  return out;
}

std::string FramesCsvCells(int frame, double fitness, long evaluations, double ms) {
  char buf[128];
  std::snprintf(buf, sizeof(buf), "%d,%.9g,%ld,%.4f", frame, fitness, evaluations, ms);
  return buf;
}

void WriteEstimateFiles(const OutputFolder& out, const PoseTrack& poses, const MarkerTrack& markers,
                        const std::vector<double>& fitness, const std::vector<long>& evaluations,
                        const std::vector<double>& ms, const nlohmann::json& summary,
                        const MotionClip* motion, const std::string& extra_header,
                        const std::vector<std::string>& extra_cells) {
  SWARMCAP_CHECK(poses.size() == markers.size());
  SWARMCAP_CHECK(fitness.size() == static_cast<size_t>(poses.size()));
  SWARMCAP_CHECK(evaluations.size() == fitness.size() && ms.size() == fitness.size());
  SWARMCAP_CHECK(extra_header.empty() || extra_cells.size() == fitness.size());
  WritePoseCsv(out.Path("poses.csv"), poses);
  WriteMarkerCsv(out.Path("markers.csv"), markers);
  if (motion) WriteBvh(*motion, out.Path("motion.bvh"));
  std::string frames = "frame,fitness,evaluations,ms";
  if (!extra_header.empty()) frames += "," + extra_header;
  frames += "\n";
  for (int i = 0; i < poses.size(); ++i) {
    frames += FramesCsvCells(poses.frames[i], fitness[i], evaluations[i], ms[i]);
    if (!extra_header.empty()) frames += "," + extra_cells[i];
    frames += "\n";
  }
  WriteFileAtomically(out.Path("frames.csv"), frames);
  WriteFileAtomically(out.Path("summary.json"),
                      summary.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
}

void WriteEstimateFolder(const std::string& dir, const PoseTrack& poses, const MarkerTrack& markers,
                         const std::vector<double>& fitness, const std::vector<long>& evaluations,
                         const std::vector<double>& ms, const nlohmann::json& summary,
                         const MotionClip* motion, const OutputRule& rule) {
  OutputFolder out(dir, rule);
  WriteEstimateFiles(out, poses, markers, fitness, evaluations, ms, summary, motion);
  out.Commit();
}

}  // namespace swarmcap
