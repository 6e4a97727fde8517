#include "swarmcap/track/oracle_fit.h"

#include <gtest/gtest.h>

#include "swarmcap/eval/metrics.h"
#include "swarmcap/synth/synthesize.h"
#include "tests/testing.h"

namespace swarmcap {
namespace {

EvalResult FloorOf(const SynthOptions& o, LockRule rule = LockRule::kClipMean) {
  const Take take = Synthesize(o);
  const BodyModel model = BuildTakeBodyModel(take, "", rule);
  const OracleFitResult fit = FitTakeToTruth(take, model);
  EXPECT_EQ(fit.poses.size(), take.info.num_frames);
  return Evaluate(*take.truth, fit.markers, EvalOptions{});
}

TEST(OracleFit, RecoversExactlyRepresentablePoses) {
  SynthOptions o;
  o.motion = "builtin:jog";
  o.builtin_duration_s = 1.0;
  o.truth = "model";
  const EvalResult r = FloorOf(o);
  EXPECT_LT(r.mean_mm, 0.01);
  EXPECT_DOUBLE_EQ(r.mmta_pct, 100.0);
}

TEST(OracleFit, SourceTruthLeavesTheModelsApproximationError) {
  SynthOptions o;
  o.motion = "builtin:walk";
  o.builtin_duration_s = 2.0;
  const EvalResult r = FloorOf(o);
  // The built-in walk twists the spine, which the model cannot: a small floor.
  EXPECT_GT(r.mean_mm, 0.05);
  EXPECT_LT(r.mean_mm, 5.0);
}

TEST(OracleFit, MatchesTheReferenceFloorsOfSharedClips) {
  SWARMCAP_REQUIRE_SHARED_MOCAP(mocap);
  // SOURCES.md section 5 (independent implementation): mean floor in mm,
  // locked at the clip's mean rotation / at rest.
  struct Case {
    const char* clip;
    double clip_mean_mm, rest_mm;
  };
  for (const Case& c : {Case{"cmu_s02_walk_t01.bvh", 2.5, 3.5}, Case{"accad_female1_walk_B03.bvh", 4.6, 27.0},
                        Case{"cmumrl_s16_jump_t01.bvh", 1.9, 3.3}}) {
    SynthOptions o;
    o.motion = mocap + "/" + c.clip;
    EXPECT_NEAR(FloorOf(o).mean_mm, c.clip_mean_mm, 0.15) << c.clip;
    EXPECT_NEAR(FloorOf(o, LockRule::kRest).mean_mm, c.rest_mm, 0.15) << c.clip;
  }
}

}  // namespace
}  // namespace swarmcap
