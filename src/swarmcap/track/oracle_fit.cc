#include "swarmcap/track/oracle_fit.h"

#include <chrono>
#include <filesystem>

#include "swarmcap/body/joint_mapping.h"
#include "swarmcap/body/kinematics.h"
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

void WriteEstimateFiles(const OutputFolder& out, const PoseTrack& poses, const MarkerTrack& markers,
                        const std::vector<double>& fitness, const std::vector<long>& evaluations,
                        const std::vector<double>& ms, const nlohmann::json& summary,
                        const MotionClip* motion) {
  SWARMCAP_CHECK(poses.size() == markers.size());
  SWARMCAP_CHECK(fitness.size() == static_cast<size_t>(poses.size()));
  SWARMCAP_CHECK(evaluations.size() == fitness.size() && ms.size() == fitness.size());
  WritePoseCsv(out.Path("poses.csv"), poses);
  WriteMarkerCsv(out.Path("markers.csv"), markers);
  if (motion) WriteBvh(*motion, out.Path("motion.bvh"));
  std::string frames = "frame,fitness,evaluations,ms\n";
  char buf[128];
  for (int i = 0; i < poses.size(); ++i) {
    std::snprintf(buf, sizeof(buf), "%d,%.9g,%ld,%.4f\n", poses.frames[i], fitness[i], evaluations[i], ms[i]);
    frames += buf;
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
