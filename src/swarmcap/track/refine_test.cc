#include "swarmcap/track/refine.h"

#include <gtest/gtest.h>

#include "swarmcap/body/kinematics.h"
#include "swarmcap/synth/synthesize.h"
#include "swarmcap/track/oracle_fit.h"
#include "swarmcap/util/random.h"

namespace swarmcap {
namespace {

double MeanErrorMm(const BodyData& d, const Eigen::Matrix3Xd& truth) {
  return 1000.0 * (d.markers - truth).colwise().norm().mean();
}

void CheckRefinesToTruth(const SynthOptions& o, double tolerance_mm, const RefineOptions& ro = {}) {
  const Take take = Synthesize(o);
  const BodyModel model = BuildTakeBodyModel(take);
  const OracleFitResult truth_fit = FitTakeToTruth(take, model);
  FrameObservations obs;
  obs.SetRig(take.rig);
  BodyData data(model);
  Rng rng(7);
  for (int f = 0; f < take.info.num_frames; f += 5) {
    obs.SetFrame(take.detections, f);
    Eigen::VectorXd q = truth_fit.poses.q[f];
    for (int i = 0; i < 3; ++i) q[i] += 0.01 * rng.Normal();
    for (int i = 3; i < kNumBodyParams; ++i) q[i] += 0.03 * rng.Normal();
    ForwardKinematics(model, q, &data);
    const double before = MeanErrorMm(data, take.truth->positions[f]);
    const RefineSummary s = RefinePose(model, obs, ro, &q, &data);
    const double after = MeanErrorMm(data, take.truth->positions[f]);
    EXPECT_LT(after, tolerance_mm) << "frame " << f << " before " << before << " mm; per marker (mm): "
                                   << 1000.0 * (data.markers - take.truth->positions[f]).colwise().norm();
    EXPECT_LT(after, before) << "frame " << f;
    EXPECT_LE(s.final_rms_px, s.initial_rms_px + 1e-9);
    EXPECT_GT(s.pairs, 50);
  }
}

TEST(Refine, PolishesAPerturbedPoseOntoCleanDetections) {
  SynthOptions o;
  o.motion = "builtin:walk";
  o.builtin_duration_s = 1.2;
  o.truth = "model";
  CheckRefinesToTruth(o, 0.5);
}

TEST(Refine, StaysAccurateWithMissesAndClutter) {
  SynthOptions o;
  o.motion = "builtin:wave";
  o.builtin_duration_s = 1.2;
  o.truth = "model";
  o.detection_rate = 0.8;
  o.false_positives_pct = 40;
  o.noise_px = 0.5;
  // 0.5 px of noise alone leaves ~2 mm (a pixel is ~8 mm at 5 m, averaged
  // over 4 views); with a fifth of the detections missing some markers are
  // seen in only two views, and a 30-50 mm start: 6 mm bounds every frame.
  CheckRefinesToTruth(o, 6.0);
}

TEST(Refine, OptionsValidation) {
  RefineOptions o;
  std::string e;
  EXPECT_TRUE(o.IsValid(&e));
  o.gate_px = 0;
  EXPECT_FALSE(o.IsValid(&e));
  EXPECT_NE(e.find("gate"), std::string::npos);
}

}  // namespace
}  // namespace swarmcap
