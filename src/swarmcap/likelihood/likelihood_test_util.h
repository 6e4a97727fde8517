// Test-only fixtures of the likelihood tests: a short built-in take, its
// body model and the truth poses (the oracle fit). Header-only; not part of
// the library.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "swarmcap/body/body_model.h"
#include "swarmcap/body/joint_mapping.h"
#include "swarmcap/io/take.h"
#include "swarmcap/optim/marker_fit.h"
#include "swarmcap/synth/synthesize.h"

namespace swarmcap::testing {

struct LikelihoodFixture {
  Take take;
  SynthSummary summary;
  std::unique_ptr<BodyModel> model;
  std::vector<Eigen::VectorXd> truth_poses;  // per frame: the model fitted to the truth

  const Eigen::VectorXd& TruthPose(int frame) const { return truth_poses[frame]; }
};

// A builtin take (4 views, 25 fps, truth "model": exactly representable
// poses) of `duration_s` seconds (or a clip, up to output frame
// `frame_end`), with its oracle fit (truth poses).
inline std::unique_ptr<LikelihoodFixture> MakeLikelihoodFixture(
    const std::string& motion = "builtin:walk", double detection_rate = 1.0,
    double false_positives_pct = 0.0, double duration_s = 0.24, double noise_mm = 0.0,
    uint64_t seed = 1, int frame_end = -1) {
  auto fx = std::make_unique<LikelihoodFixture>();
  SynthOptions o;
  o.motion = motion;
  o.builtin_duration_s = duration_s;
  o.detection_rate = detection_rate;
  o.false_positives_pct = false_positives_pct;
  o.noise_mm = noise_mm;
  o.truth = "model";
  o.seed = seed;
  o.frame_end = frame_end;
  fx->take = Synthesize(o, &fx->summary);
  // As track/oracle_fit.h (BuildTakeBodyModel, FitTakeToTruth), written
  // out here so that these tests depend on the modules below the tracker
  // only: the subject's model with the clip-mean lock rule, every truth
  // frame fitted, warm-started from the previous one.
  const Skeleton& skeleton = fx->take.subject.skeleton;
  fx->model = std::make_unique<BodyModel>(
      BodyModel::Build(skeleton, MapSkeleton(skeleton), BodyModelOptions{}, &fx->take.subject.motion));
  BodyData data(*fx->model);
  const MarkerTrack& truth = *fx->take.truth;
  Eigen::VectorXd q = InitialPoseFromMarkers(*fx->model, truth.positions[0]);
  for (int f = 0; f < truth.size(); ++f) {
    FitPoseToMarkers(*fx->model, truth.positions[f], MarkerFitOptions{}, &q, &data);
    fx->truth_poses.push_back(q);
  }
  return fx;
}

}  // namespace swarmcap::testing
