#include "swarmcap/likelihood/noise.h"

#include <gtest/gtest.h>

#include "swarmcap/body/kinematics.h"
#include "swarmcap/likelihood/likelihood_test_util.h"
#include "swarmcap/synth/synthesize.h"

namespace swarmcap {
namespace {

// A built-in walk with `noise_px` of 2-D pixel noise per axis, misses and
// clutter; the truth markers of each frame.
struct NoisyTake {
  Take take;
  FrameObservations obs;
};

std::unique_ptr<NoisyTake> MakeNoisyTake(double noise_px, double detection_rate, double fp_pct, uint64_t seed) {
  auto t = std::make_unique<NoisyTake>();
  SynthOptions o;
  o.motion = "builtin:walk";
  o.builtin_duration_s = 0.8;
  o.detection_rate = detection_rate;
  o.false_positives_pct = fp_pct;
  o.noise_px = noise_px;
  o.seed = seed;
  t->take = Synthesize(o);
  t->obs.SetRig(t->take.rig);
  return t;
}

TEST(FrameNoisePx, MatchesThePixelNoiseAtTheTruth) {
  NoiseEstimatorOptions no;
  no.fit_factor = 1.0;  // the truth absorbs nothing
  for (double sigma : {1.0, 3.0, 6.0}) {
    auto t = MakeNoisyTake(sigma, 0.9, 20.0, 3);
    const MarkerTrack& truth = *t->take.truth;
    double sum = 0.0;
    for (int f = 0; f < truth.size(); ++f) {
      t->obs.SetFrame(t->take.detections, truth.frames[f]);
      const double e = FrameNoisePx(t->obs, truth.positions[f], no, 6.0 * sigma + 10.0);
      ASSERT_GT(e, 0.0) << f;
      sum += e;
    }
    const double mean = sum / truth.size();
    // Misses and clutter (20 %) inside the gate bias the median a little.
    EXPECT_NEAR(mean, sigma, 0.12 * sigma) << sigma;
  }
}

TEST(FrameNoisePx, CleanDetectionsGiveNearlyZeroAndTooFewPairsNone) {
  auto t = MakeNoisyTake(0.0, 1.0, 0.0, 1);
  const MarkerTrack& truth = *t->take.truth;
  t->obs.SetFrame(t->take.detections, truth.frames[0]);
  EXPECT_LT(FrameNoisePx(t->obs, truth.positions[0], NoiseEstimatorOptions{}), 0.05);
  // A pose 2 m away pairs with nothing inside the gate: no estimate.
  Eigen::Matrix3Xd far = truth.positions[0];
  far.row(0).array() += 2.0;
  EXPECT_LT(FrameNoisePx(t->obs, far, NoiseEstimatorOptions{}), 0.0);
}

TEST(NoiseEstimator, RunningMedianFollowsTheTakeAndIsDeterministic) {
  auto t = MakeNoisyTake(4.0, 0.9, 20.0, 5);
  const MarkerTrack& truth = *t->take.truth;
  NoiseEstimatorOptions no;
  no.window = 5;
  NoiseEstimator a(no), b(no);
  EXPECT_LT(a.px(), 0.0);
  for (int f = 0; f < truth.size(); ++f) {
    t->obs.SetFrame(t->take.detections, truth.frames[f]);
    a.AddFrame(t->obs, truth.positions[f]);
    b.AddFrame(t->obs, truth.positions[f]);
    EXPECT_EQ(a.px(), b.px());
  }
  EXPECT_EQ(a.frames(), truth.size());
  // fit_factor x the truth's 4 px.
  EXPECT_NEAR(a.px(), no.fit_factor * 4.0, 0.15 * no.fit_factor * 4.0);
}

TEST(NoiseEstimatorOptions, RejectsBadValues) {
  std::string error;
  NoiseEstimatorOptions o;
  EXPECT_TRUE(o.IsValid(&error));
  o.gate_px = 0;
  EXPECT_FALSE(o.IsValid(&error));
  o = NoiseEstimatorOptions{};
  o.window = 0;
  EXPECT_FALSE(o.IsValid(&error));
  o = NoiseEstimatorOptions{};
  o.fit_factor = -1;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("fit_factor"), std::string::npos);
}

}  // namespace
}  // namespace swarmcap
