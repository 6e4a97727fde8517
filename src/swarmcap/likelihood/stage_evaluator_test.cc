#include "swarmcap/likelihood/stage_evaluator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <string>
#include <vector>

#include "swarmcap/body/kinematics.h"
#include "swarmcap/likelihood/likelihood_test_util.h"
#include "swarmcap/likelihood/point_prior.h"
#include "swarmcap/util/random.h"

// Counts heap allocations of the calling thread while enabled: malloc is
// interposed (operator new and Eigen both end up in it). Not under
// AddressSanitizer, which owns malloc.
#if defined(__SANITIZE_ADDRESS__)
#define SWARMCAP_COUNT_MALLOC 0
#else
#define SWARMCAP_COUNT_MALLOC 1
namespace {
thread_local bool g_count_allocations = false;
thread_local long g_allocations = 0;
}  // namespace
extern "C" void* __libc_malloc(size_t size);
extern "C" void* malloc(size_t size) {
  if (g_count_allocations) ++g_allocations;
  return __libc_malloc(size);
}
#endif

namespace swarmcap {
namespace {

const testing::LikelihoodFixture& Fixture() {
  // Clutter and misses, so that gated misses and false positives are exercised.
  static const auto fx = testing::MakeLikelihoodFixture("builtin:walk", 0.8, 40.0, 0.12);
  return *fx;
}

std::vector<LikelihoodOptions> AllLikelihoods() {
  LikelihoodOptions robust, robust_epi, epipolar;
  robust_epi.epipolar_weight = 0.3;
  epipolar.type = "epipolar";
  return {robust, robust_epi, epipolar};
}

// The stages of the tracker: each partition, and each partition with the
// root refined (root's 6 + the partition's, which moves every marker).
std::vector<std::pair<std::string, std::vector<int>>> Stages(const BodyModel& model) {
  std::vector<std::pair<std::string, std::vector<int>>> stages;
  for (const BodyPartition& p : model.partitions()) {
    stages.emplace_back(p.name, p.params);
    if (p.name != "torso") {
      std::vector<int> with_root = {0, 1, 2, 3, 4, 5};
      with_root.insert(with_root.end(), p.params.begin(), p.params.end());
      stages.emplace_back("root+" + p.name, with_root);
    }
  }
  return stages;
}

TEST(StageEvaluator, StageLocalEqualsFullEvaluationExactlyWithoutTheRoot) {
  const auto& fx = Fixture();
  const BodyModel& model = *fx.model;
  FrameObservations obs;
  obs.SetRig(fx.take.rig);
  obs.SetFrame(fx.take.detections, 1);
  Rng rng(11);
  for (const LikelihoodOptions& o : AllLikelihoods()) {
    const auto lik = MakeLikelihood(o);
    StageEvaluator eval(model, *lik, obs);
    StageEvaluator reference(model, *lik, obs);
    for (const auto& [name, params] : Stages(model)) {
      const bool with_root = std::find(params.begin(), params.end(), 0) != params.end();
      for (int base_trial = 0; base_trial < 3; ++base_trial) {
        // A base near the truth (small noise) or far from it.
        const double spread = base_trial == 0 ? 0.02 : 0.3;
        Eigen::VectorXd base = fx.TruthPose(1);
        for (int p = 0; p < kNumBodyParams; ++p) base[p] += spread * (p < 3 ? 0.3 : 1.0) * rng.Normal();
        eval.SetStage(params);
        eval.SetBase(base);
        EXPECT_EQ(eval.EvaluateFull(base), reference.EvaluateFull(base));
        for (int trial = 0; trial < 12; ++trial) {
          Eigen::VectorXd q = base;
          for (const int p : params) q[p] += (trial % 2 ? 0.05 : 0.4) * (p < 3 ? 0.2 : 1.0) * rng.Normal();
          const double local = eval.Evaluate(q);
          const double full = reference.EvaluateFull(q);
          if (!with_root) {
            ASSERT_EQ(local, full) << lik->name() << " " << name << " trial " << trial;
            ASSERT_EQ(eval.last_scores(), reference.last_scores());
            ASSERT_EQ(eval.last_data().markers, reference.last_data().markers);
          } else {
            // The root's rigid motion: the same up to rounding.
            ASSERT_NEAR(local, full, 1e-12 * std::max(1.0, full)) << lik->name() << " " << name << " trial " << trial;
            ASSERT_LE((eval.last_data().markers - reference.last_data().markers).cwiseAbs().maxCoeff(), 1e-13);
          }
          // An EvaluateFull in between must not spoil the next Evaluate.
          if (trial == 5) {
            Eigen::VectorXd other = base;
            other[7] += 0.3;
            other[30] -= 0.2;
            eval.EvaluateFull(other);
          }
        }
        // The base itself.
        EXPECT_NEAR(eval.Evaluate(base), reference.EvaluateFull(base), with_root ? 1e-12 : 0.0);
      }
    }
  }
}

TEST(StageEvaluator, MovedMarkersFollowThePartitions) {
  const auto& fx = Fixture();
  const BodyModel& model = *fx.model;
  FrameObservations obs;
  obs.SetRig(fx.take.rig);
  obs.SetFrame(fx.take.detections, 0);
  const auto lik = MakeLikelihood({});
  StageEvaluator eval(model, *lik, obs);
  for (const BodyPartition& p : model.partitions()) {
    eval.SetStage(p.params);
    EXPECT_EQ(eval.moved_markers(), p.markers) << p.name;
  }
  const int left_arm = model.PartitionIndex("left_arm");
  ASSERT_GE(left_arm, 0);
  eval.SetStage(model.partitions()[left_arm].params);
  EXPECT_EQ(eval.moved_markers(), (std::vector<int>{kLShoulder, kLElbow, kLWrist, kLHand}));
  std::vector<int> root_arm = {0, 1, 2, 3, 4, 5};
  for (int p : model.partitions()[left_arm].params) root_arm.push_back(p);
  EXPECT_EQ(eval.free_markers(), eval.moved_markers());
  eval.SetStage(root_arm);
  EXPECT_EQ(static_cast<int>(eval.moved_markers().size()), kNumMarkers);
  // With the root, only the arm's markers move other than rigidly.
  EXPECT_EQ(eval.free_markers(), (std::vector<int>{kLShoulder, kLElbow, kLWrist, kLHand}));
  eval.SetStage(std::vector<int>{});
  EXPECT_TRUE(eval.moved_markers().empty());
  EXPECT_TRUE(eval.free_markers().empty());
}

// The point prior of a stage's evaluations (PointPriorStage at the
// stage's base, with its free markers) is the full scan's, bit for bit,
// and allocates nothing.
TEST(StageEvaluator, PointPriorStageEqualsTheFullScanOnEveryStage) {
  const auto& fx = Fixture();
  const BodyModel& model = *fx.model;
  FrameObservations obs;
  obs.SetRig(fx.take.rig);
  obs.SetFrame(fx.take.detections, 2);
  const auto lik = MakeLikelihood({});
  StageEvaluator eval(model, *lik, obs);
  // The points: the truth's markers, jittered, and a few ghosts.
  BodyData truth(model);
  ForwardKinematics(model, fx.TruthPose(2), &truth);
  Rng rng(5);
  Eigen::Matrix3Xd points(3, model.num_markers() + 4);
  for (Eigen::Index p = 0; p < points.cols(); ++p) {
    const Eigen::Vector3d jitter(rng.Normal(), rng.Normal(), rng.Normal());
    points.col(p) = p < model.num_markers() ? Eigen::Vector3d(truth.markers.col(p) + 0.01 * jitter)
                                             : Eigen::Vector3d(truth.markers.col(0) + 0.5 * jitter);
  }
  PointPrior prior;
  prior.Set(points, 0.02, 1.0, 10.0);
  PointPriorStage stage;
  for (const auto& [name, params] : Stages(model)) {
    for (const double step : {0.01, 0.2}) {
      Eigen::VectorXd q = fx.TruthPose(2);
      eval.SetStage(params);
      eval.SetBase(q);
      stage.SetBase(prior, eval.last_data().markers, eval.free_markers());
      EXPECT_EQ(stage.Cost(prior, eval.last_data().markers), prior.Cost(eval.last_data().markers)) << name;
#if SWARMCAP_COUNT_MALLOC
      g_allocations = 0;
#endif
      for (int trial = 0; trial < 10; ++trial) {
        Eigen::VectorXd x = q;
        for (const int p : params) x[p] += step * (p < 3 ? 0.3 : 1.0) * rng.Normal();
        eval.Evaluate(x);
#if SWARMCAP_COUNT_MALLOC
        g_count_allocations = true;
#endif
        const double staged = stage.Cost(prior, eval.last_data().markers);
#if SWARMCAP_COUNT_MALLOC
        g_count_allocations = false;
#endif
        ASSERT_EQ(staged, prior.Cost(eval.last_data().markers)) << name << " step " << step << " trial " << trial;
      }
#if SWARMCAP_COUNT_MALLOC
      EXPECT_EQ(g_allocations, 0) << name;
#endif
    }
  }
}

TEST(StageEvaluator, CountsEvaluationsAndMatchesTheLikelihoodCost) {
  const auto& fx = Fixture();
  FrameObservations obs;
  obs.SetRig(fx.take.rig);
  obs.SetFrame(fx.take.detections, 2);
  const auto lik = MakeLikelihood({});
  StageEvaluator eval(*fx.model, *lik, obs);
  const Eigen::VectorXd& q = fx.TruthPose(2);
  eval.SetStage(fx.model->partitions()[1].params);
  eval.SetBase(q);
  EXPECT_EQ(eval.evaluations(), 0);
  const double c = eval.Evaluate(q);
  eval.EvaluateFull(q);
  EXPECT_EQ(eval.evaluations(), 2);
  BodyData data(*fx.model);
  ForwardKinematics(*fx.model, q, &data);
  EXPECT_EQ(c, lik->Cost(obs, data));
}

TEST(StageEvaluator, EvaluateDoesNotAllocate) {
#if !SWARMCAP_COUNT_MALLOC
  GTEST_SKIP() << "allocation counting is off under AddressSanitizer";
#else
  const auto& fx = Fixture();
  const BodyModel& model = *fx.model;
  FrameObservations obs;
  obs.SetRig(fx.take.rig);
  obs.SetFrame(fx.take.detections, 0);
  // The counter itself works.
  g_count_allocations = true;
  { std::vector<int> probe(100); (void)probe; }
  g_count_allocations = false;
  ASSERT_EQ(g_allocations, 1);
  g_allocations = 0;
  for (const LikelihoodOptions& o : AllLikelihoods()) {
    const auto lik = MakeLikelihood(o);
    StageEvaluator eval(model, *lik, obs);
    for (const auto& [name, params] : Stages(model)) {
      eval.SetStage(params);
      eval.SetBase(fx.TruthPose(0));
      Eigen::VectorXd q = fx.TruthPose(0);
      double sum = 0;
      g_count_allocations = true;
      for (int trial = 0; trial < 20; ++trial) {
        for (const int p : params) q[p] += 0.01;
        sum += eval.Evaluate(q);
        if (trial == 10) sum += eval.EvaluateFull(q);
      }
      g_count_allocations = false;
      EXPECT_EQ(g_allocations, 0) << o.type << " " << name;
      EXPECT_TRUE(std::isfinite(sum));
      g_allocations = 0;
    }
  }
#endif
}

}  // namespace
}  // namespace swarmcap
