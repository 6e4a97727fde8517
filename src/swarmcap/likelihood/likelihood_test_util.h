// Test-only fixtures of the likelihood tests: a short built-in take, its
// body model and the truth poses (the oracle fit). Header-only; not part of
// the library.
#pragma once

#include <memory>
#include <string>

#include <Eigen/Core>

#include "swarmcap/body/body_model.h"
#include "swarmcap/io/take.h"
#include "swarmcap/synth/synthesize.h"
#include "swarmcap/track/oracle_fit.h"

namespace swarmcap::testing {

struct LikelihoodFixture {
  Take take;
  SynthSummary summary;
  std::unique_ptr<BodyModel> model;
  OracleFitResult fit;  // fit.poses.q[f]: the truth pose of frame f

  const Eigen::VectorXd& TruthPose(int frame) const { return fit.poses.q[frame]; }
};

// A builtin take (4 views, 25 fps, truth "model": exactly representable
// poses) of `duration_s` seconds, with its oracle fit.
inline std::unique_ptr<LikelihoodFixture> MakeLikelihoodFixture(
    const std::string& motion = "builtin:walk", double detection_rate = 1.0,
    double false_positives_pct = 0.0, double duration_s = 0.24, double noise_mm = 0.0,
    uint64_t seed = 1) {
  auto fx = std::make_unique<LikelihoodFixture>();
  SynthOptions o;
  o.motion = motion;
  o.builtin_duration_s = duration_s;
  o.detection_rate = detection_rate;
  o.false_positives_pct = false_positives_pct;
  o.noise_mm = noise_mm;
  o.truth = "model";
  o.seed = seed;
  fx->take = Synthesize(o, &fx->summary);
  fx->model = std::make_unique<BodyModel>(BuildTakeBodyModel(fx->take));
  fx->fit = FitTakeToTruth(fx->take, *fx->model);
  return fx;
}

}  // namespace swarmcap::testing
