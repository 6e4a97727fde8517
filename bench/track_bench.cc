// Benchmarks of one tracked frame (Tracker::TrackFrame: SetFrame, the six
// stages of the base configuration, and for swarmcap's tracker the
// per-frame triangulation of the point prior and the refinement) on a
// built-in walk take (4 views, 19 markers, 25 fps, DR 1, FP 0), one thread,
// started from the truth of the previous frame. The target is
// <= 5 ms per frame on one core.
//
//   bin/swarmcap_bench --benchmark_filter=TrackFrame
//       --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//
// Read the "_min" aggregate on a shared machine. For instruction counts:
//   valgrind --tool=callgrind bin/swarmcap_bench
//       --benchmark_filter='TrackFrame/paper_robust' --benchmark_min_time=0.01s
// (docs/RESULTS.md divides the total by the frames run).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <memory>
#include <vector>

#include "swarmcap/likelihood/likelihood_test_util.h"
#include "swarmcap/track/tracker.h"

namespace swarmcap {
namespace {

constexpr int kFrame = 10;

void WithMinimum(benchmark::internal::Benchmark* b) {
  b->ComputeStatistics("min", [](const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); });
  b->Unit(benchmark::kMillisecond);
}

const testing::LikelihoodFixture& CleanWalk() {
  static const std::unique_ptr<testing::LikelihoodFixture> fx =
      testing::MakeLikelihoodFixture("builtin:walk", 1.0, 0.0, 1.0);
  return *fx;
}

// paper: TrackerOptions::Paper(); ours: the defaults.
void BM_TrackFrame(benchmark::State& state, bool paper, const char* likelihood) {
  const testing::LikelihoodFixture& fx = CleanWalk();
  TrackerOptions o = paper ? TrackerOptions::Paper() : TrackerOptions();
  o.likelihood.type = likelihood;
  Tracker tracker(*fx.model, fx.take.rig, fx.take.info.fps, o);
  const Eigen::VectorXd& previous = fx.TruthPose(kFrame - 1);
  long evaluations = 0;
  for (auto _ : state) {
    const FrameEstimate est = tracker.TrackFrame(fx.take.detections, kFrame, previous);
    evaluations += est.evaluations;
    benchmark::DoNotOptimize(est.fitness);
  }
  state.counters["evaluations"] =
      benchmark::Counter(static_cast<double>(evaluations), benchmark::Counter::kAvgIterations);
}
BENCHMARK_CAPTURE(BM_TrackFrame, paper_robust, true, "robust")->Apply(WithMinimum);
BENCHMARK_CAPTURE(BM_TrackFrame, paper_epipolar, true, "epipolar")->Apply(WithMinimum);
BENCHMARK_CAPTURE(BM_TrackFrame, ours_robust, false, "robust")->Apply(WithMinimum);
BENCHMARK_CAPTURE(BM_TrackFrame, ours_epipolar, false, "epipolar")->Apply(WithMinimum);

}  // namespace
}  // namespace swarmcap
