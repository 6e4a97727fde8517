// Benchmarks of the tracker's inner loop: forward kinematics and one
// likelihood evaluation (full: 19 markers; stage-local: an arm stage), for
// both likelihoods, on a built-in walk take (4 views, 25 fps).
//
// Each benchmark cycles through 256 poses drawn around the truth pose with
// the motion model's spread (0.1 rad per angle, 2 cm per root axis), so
// that nearest-detection searches and branches see realistic, varying
// inputs. The tracker's budget is about 4300 evaluations per frame in
// <= 5 ms on one core, i.e. ~1 us per evaluation including kinematics.
//
//   bin/swarmcap_bench --benchmark_filter=Likelihood
//       --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
//
// On a shared machine read the "_min" aggregate (the least disturbed
// repetition).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "swarmcap/body/kinematics.h"
#include "swarmcap/likelihood/likelihood.h"
#include "swarmcap/likelihood/stage_evaluator.h"
#include "swarmcap/likelihood/likelihood_test_util.h"
#include "swarmcap/util/random.h"

namespace swarmcap {
namespace {

constexpr int kNumPoses = 256;

// Adds a "min" aggregate over repetitions: on a shared machine the least
// disturbed repetition is the best estimate of the cost.
void WithMin(benchmark::internal::Benchmark* b) {
  b->ComputeStatistics("min", [](const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); });
}
constexpr int kFrame = 10;

// A built-in walk take with its model, truth poses and pose samples.
struct BenchTake {
  Take take;
  std::unique_ptr<BodyModel> model;
  Eigen::VectorXd truth;
  std::vector<Eigen::VectorXd> poses;  // around the truth
  FrameObservations obs;
};

const BenchTake& GetTake(bool clean) {
  auto make = [](bool c) {
    auto bt = std::make_unique<BenchTake>();
    // clean: DR 1, FP 0, no noise; noisy: DR 0.9, FP 20, 20 mm.
    auto fx = c ? testing::MakeLikelihoodFixture("builtin:walk", 1.0, 0.0, 1.0)
                : testing::MakeLikelihoodFixture("builtin:walk", 0.9, 20.0, 1.0, 20.0);
    bt->take = std::move(fx->take);
    bt->model = std::move(fx->model);
    bt->truth = fx->TruthPose(kFrame);
    Rng rng(42);
    for (int i = 0; i < kNumPoses; ++i) {
      Eigen::VectorXd q = bt->truth;
      for (int p = 0; p < kNumBodyParams; ++p) q[p] += (p < 3 ? 0.02 : 0.1) * rng.Normal();
      bt->poses.push_back(q);
    }
    bt->obs.SetRig(bt->take.rig);
    LikelihoodOptions robust;
    MakeLikelihood(robust)->ConfigureObservations(&bt->obs);  // the default gate's fast path
    bt->obs.SetFrame(bt->take.detections, kFrame);
    return bt;
  };
  static const std::unique_ptr<BenchTake> clean_take = make(true);
  static const std::unique_ptr<BenchTake> noisy_take = make(false);
  return clean ? *clean_take : *noisy_take;
}

std::unique_ptr<Likelihood> Make(const char* type) {
  LikelihoodOptions o;
  o.type = type;
  return MakeLikelihood(o);
}

// Poses that differ from the truth only in `params`, taken from the samples.
std::vector<Eigen::VectorXd> StagePoses(const BenchTake& bt, const std::vector<int>& params) {
  std::vector<Eigen::VectorXd> out;
  for (const Eigen::VectorXd& s : bt.poses) {
    Eigen::VectorXd q = bt.truth;
    for (int p : params) q[p] = s[p];
    out.push_back(q);
  }
  return out;
}

std::vector<int> StageParams(const BodyModel& model, const std::string& stage) {
  if (stage == "root+left_arm") {
    std::vector<int> p = {0, 1, 2, 3, 4, 5};
    for (int i : model.partitions()[model.PartitionIndex("left_arm")].params) p.push_back(i);
    return p;
  }
  return model.partitions()[model.PartitionIndex(stage)].params;
}

void BM_ForwardKinematicsFull(benchmark::State& state) {
  const BenchTake& bt = GetTake(true);
  BodyData data(*bt.model);
  int i = 0;
  for (auto _ : state) {
    ForwardKinematics(*bt.model, bt.poses[i++ & (kNumPoses - 1)], &data);
    benchmark::DoNotOptimize(data.markers(0, 0));
  }
}
BENCHMARK(BM_ForwardKinematicsFull)->Apply(WithMin);

void BM_ForwardKinematicsLeftArm(benchmark::State& state) {
  const BenchTake& bt = GetTake(true);
  const int partition = bt.model->PartitionIndex("left_arm");
  const std::vector<Eigen::VectorXd> poses = StagePoses(bt, StageParams(*bt.model, "left_arm"));
  BodyData data(*bt.model);
  ForwardKinematics(*bt.model, bt.truth, &data);
  int i = 0;
  for (auto _ : state) {
    ForwardKinematicsPartition(*bt.model, poses[i++ & (kNumPoses - 1)], partition, &data);
    benchmark::DoNotOptimize(data.markers(0, 0));
  }
}
BENCHMARK(BM_ForwardKinematicsLeftArm)->Apply(WithMin);

// Preparing one frame: undistortion, grids, pair table (4 views).
void BM_SetFrame(benchmark::State& state, bool clean) {
  const BenchTake& bt = GetTake(clean);
  FrameObservations obs;
  obs.SetRig(bt.take.rig);
  MakeLikelihood({})->ConfigureObservations(&obs);
  int frame = 0;
  for (auto _ : state) {
    obs.SetFrame(bt.take.detections, frame);
    frame = (frame + 1) % bt.take.info.num_frames;
    benchmark::DoNotOptimize(obs.num_detections(0));
  }
}
BENCHMARK_CAPTURE(BM_SetFrame, clean, true)->Apply(WithMin);
BENCHMARK_CAPTURE(BM_SetFrame, noisy, false)->Apply(WithMin);

// The likelihood alone (19 markers; the kinematics done beforehand).
void BM_LikelihoodScoresOnly(benchmark::State& state, const char* type, bool clean) {
  const BenchTake& bt = GetTake(clean);
  const auto lik = Make(type);
  std::vector<BodyData> data;
  data.reserve(kNumPoses);
  for (int i = 0; i < kNumPoses; ++i) {
    data.emplace_back(*bt.model);
    ForwardKinematics(*bt.model, bt.poses[i], &data.back());
  }
  int i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(lik->Cost(bt.obs, data[i++ & (kNumPoses - 1)]));
}
BENCHMARK_CAPTURE(BM_LikelihoodScoresOnly, robust_clean, "robust", true)->Apply(WithMin);
BENCHMARK_CAPTURE(BM_LikelihoodScoresOnly, epipolar_clean, "epipolar", true)->Apply(WithMin);
BENCHMARK_CAPTURE(BM_LikelihoodScoresOnly, robust_noisy, "robust", false)->Apply(WithMin);
BENCHMARK_CAPTURE(BM_LikelihoodScoresOnly, epipolar_noisy, "epipolar", false)->Apply(WithMin);

// One full evaluation: full kinematics + 19 markers (StageEvaluator::EvaluateFull).
void BM_LikelihoodFull(benchmark::State& state, const char* type, bool clean) {
  const BenchTake& bt = GetTake(clean);
  const auto lik = Make(type);
  StageEvaluator eval(*bt.model, *lik, bt.obs);
  int i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(eval.EvaluateFull(bt.poses[i++ & (kNumPoses - 1)]));
}
BENCHMARK_CAPTURE(BM_LikelihoodFull, robust_clean, "robust", true)->Apply(WithMin);
BENCHMARK_CAPTURE(BM_LikelihoodFull, epipolar_clean, "epipolar", true)->Apply(WithMin);
BENCHMARK_CAPTURE(BM_LikelihoodFull, robust_noisy, "robust", false)->Apply(WithMin);
BENCHMARK_CAPTURE(BM_LikelihoodFull, epipolar_noisy, "epipolar", false)->Apply(WithMin);

// One stage-local evaluation (StageEvaluator::Evaluate): the left arm (4
// markers), and the left arm with the root refined (every marker moves).
void BM_LikelihoodStage(benchmark::State& state, const char* type, const char* stage, bool clean) {
  const BenchTake& bt = GetTake(clean);
  const auto lik = Make(type);
  const std::vector<int> params = StageParams(*bt.model, stage);
  const std::vector<Eigen::VectorXd> poses = StagePoses(bt, params);
  StageEvaluator eval(*bt.model, *lik, bt.obs);
  eval.SetStage(params);
  eval.SetBase(bt.truth);
  int i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(eval.Evaluate(poses[i++ & (kNumPoses - 1)]));
}
BENCHMARK_CAPTURE(BM_LikelihoodStage, robust_left_arm, "robust", "left_arm", true)->Apply(WithMin);
BENCHMARK_CAPTURE(BM_LikelihoodStage, epipolar_left_arm, "epipolar", "left_arm", true)->Apply(WithMin);
BENCHMARK_CAPTURE(BM_LikelihoodStage, robust_root_left_arm, "robust", "root+left_arm", true)->Apply(WithMin);
BENCHMARK_CAPTURE(BM_LikelihoodStage, epipolar_root_left_arm, "epipolar", "root+left_arm", true)->Apply(WithMin);
BENCHMARK_CAPTURE(BM_LikelihoodStage, robust_left_arm_noisy, "robust", "left_arm", false)->Apply(WithMin);
BENCHMARK_CAPTURE(BM_LikelihoodStage, epipolar_left_arm_noisy, "epipolar", "left_arm", false)->Apply(WithMin);

}  // namespace
}  // namespace swarmcap
