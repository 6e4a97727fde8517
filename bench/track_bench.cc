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
//
// The yardstick (issue 13): each BM_TrackFrame run also times the naive
// scalar fitness of bench/naive_fitness.h on as many poses as the frame
// evaluated (drawn around the previous pose with the motion model's
// spread), and reports naive_ms (that time, per frame) and x_naive
// (naive_ms / the tracker's time per frame; the goal is >= 10). Both are
// the thread's CPU time, which a shared machine disturbs less than wall
// time. BM_NaiveFitness times one naive evaluation.
//
// BM_TrackFrame/ours_robust_53: the same frame tracked with 53 skin markers
// (the squat53 set), swarmcap's defaults.
#include <benchmark/benchmark.h>

#include <time.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "bench/naive_fitness.h"
#include "swarmcap/body/kinematics.h"
#include "swarmcap/body/marker_set.h"
#include "swarmcap/likelihood/likelihood_test_util.h"
#include "swarmcap/subject/subject.h"
#include "swarmcap/track/init.h"
#include "swarmcap/track/tracker.h"
#include "swarmcap/util/random.h"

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

double ThreadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// The naive fitness of the tracker's frame kFrame (its point prior's
// points when it has one), checked against Tracker::Cost.
bench::NaiveFitness MakeNaive(Tracker& tracker, const testing::LikelihoodFixture& fx) {
  const TrackerOptions& o = tracker.options();
  bench::NaiveFitness naive;
  naive.model = &tracker.model();
  naive.obs = &tracker.observations();
  naive.gate_px = o.likelihood.gate_px;
  naive.kernel_scale_px = o.likelihood.kernel_scale_px;
  if (o.point_prior_weight > 0.0) {
    const std::vector<TriangulatedPoint> pts =
        TriangulateDetections(fx.take.rig, fx.take.detections, kFrame, o.auto_init.triangulation);
    naive.prior_points.resize(3, static_cast<Eigen::Index>(pts.size()));
    for (size_t i = 0; i < pts.size(); ++i) naive.prior_points.col(static_cast<Eigen::Index>(i)) = pts[i].position;
    naive.prior_scale_m = o.point_prior_scale_m;
    naive.prior_weight = o.point_prior_weight;
    naive.prior_full_points = o.point_prior_full_points;
  }
  return naive;
}

// `count` poses around q with the motion model's spread.
std::vector<Eigen::VectorXd> PosesAround(const Eigen::VectorXd& q, int count) {
  Rng rng(7);
  std::vector<Eigen::VectorXd> poses;
  for (int i = 0; i < count; ++i) {
    Eigen::VectorXd p = q;
    for (int k = 0; k < kNumBodyParams; ++k) p[k] += (k < 3 ? 0.05 : 0.1) * rng.Normal();
    poses.push_back(p);
  }
  return poses;
}

// paper: TrackerOptions::Paper(); ours: the defaults.
void BM_TrackFrame(benchmark::State& state, bool paper, const char* likelihood) {
  const testing::LikelihoodFixture& fx = CleanWalk();
  TrackerOptions o = paper ? TrackerOptions::Paper() : TrackerOptions();
  o.likelihood.type = likelihood;
  Tracker tracker(*fx.model, fx.take.rig, fx.take.info.fps, o);
  const Eigen::VectorXd& previous = fx.TruthPose(kFrame - 1);
  long evaluations = 0;
  long frames = 0;
  double cpu = 0.0;
  for (auto _ : state) {
    const double t0 = ThreadCpuSeconds();
    const FrameEstimate est = tracker.TrackFrame(fx.take.detections, kFrame, previous);
    cpu += ThreadCpuSeconds() - t0;
    evaluations += est.evaluations;
    ++frames;
    benchmark::DoNotOptimize(est.fitness);
  }
  state.counters["evaluations"] =
      benchmark::Counter(static_cast<double>(evaluations), benchmark::Counter::kAvgIterations);
  if (std::string(likelihood) != "robust" || frames == 0) return;
  // The yardstick: the naive fitness on as many poses as a frame evaluated.
  const bench::NaiveFitness naive = MakeNaive(tracker, fx);
  const std::vector<Eigen::VectorXd> poses = PosesAround(previous, 256);
  for (const Eigen::VectorXd& p : {poses[0], poses[1], previous}) {
    const double a = naive(p), b = tracker.Cost(p);
    if (!(std::abs(a - b) <= 1e-9 * std::max(1.0, std::abs(b)))) {
      state.SkipWithError("the naive fitness differs from Tracker::Cost");
      return;
    }
  }
  const long per_frame = evaluations / frames;
  double sink = 0.0;
  const double t0 = ThreadCpuSeconds();
  for (long i = 0; i < per_frame; ++i) sink += naive(poses[i & 255]);
  const double naive_s = ThreadCpuSeconds() - t0;
  benchmark::DoNotOptimize(sink);
  state.counters["naive_ms"] = 1e3 * naive_s;
  state.counters["track_cpu_ms"] = 1e3 * cpu / static_cast<double>(frames);
  state.counters["x_naive"] = naive_s / (cpu / static_cast<double>(frames));
}
BENCHMARK_CAPTURE(BM_TrackFrame, paper_robust, true, "robust")->Apply(WithMinimum);
BENCHMARK_CAPTURE(BM_TrackFrame, paper_epipolar, true, "epipolar")->Apply(WithMinimum);
BENCHMARK_CAPTURE(BM_TrackFrame, ours_robust, false, "robust")->Apply(WithMinimum);
BENCHMARK_CAPTURE(BM_TrackFrame, ours_epipolar, false, "epipolar")->Apply(WithMinimum);

// The same frame with 53 skin markers (issue 11's per-frame cost): the
// built-in squat53 marker set at its template offsets on the built-in
// skeleton (SubjectFromMarkerSet, as `track --subject` tracks a subject),
// posed by the walk's truth and projected into the same 4 views (DR 1,
// FP 0, no noise: every marker detected where it is). Swarmcap's defaults
// (point prior, refinement), one thread, started from the previous truth.
struct SkinMarkerTake {
  BodyModel model;
  Detections detections;
};
const SkinMarkerTake& SkinMarkerWalk() {
  static const std::unique_ptr<SkinMarkerTake> take = [] {
    const testing::LikelihoodFixture& fx = CleanWalk();
    const Subject subject = SubjectFromMarkerSet(BuiltinMarkerSet("squat53"), "squat53");
    auto t = std::make_unique<SkinMarkerTake>(SkinMarkerTake{SubjectMarkerModel(subject), Detections()});
    const int views = fx.take.rig.num_cameras();
    t->detections = Detections(kFrame + 1, views);
    BodyData data(t->model);
    for (int f = 0; f <= kFrame; ++f) {
      ForwardKinematics(t->model, fx.TruthPose(f), &data);
      for (int v = 0; v < views; ++v) {
        std::vector<Eigen::Vector2d> seen;
        for (int m = 0; m < t->model.num_markers(); ++m) {
          Eigen::Vector2d px;
          if (fx.take.rig.cameras[v].Project(data.markers.col(m), &px)) seen.push_back(px);
        }
        Eigen::Matrix2Xd& d = t->detections.Mutable(f, v);
        d.resize(2, static_cast<Eigen::Index>(seen.size()));
        for (size_t k = 0; k < seen.size(); ++k) d.col(static_cast<Eigen::Index>(k)) = seen[k];
      }
    }
    return t;
  }();
  return *take;
}

void BM_TrackFrame53(benchmark::State& state) {
  const testing::LikelihoodFixture& fx = CleanWalk();
  const SkinMarkerTake& take = SkinMarkerWalk();
  Tracker tracker(take.model, fx.take.rig, fx.take.info.fps, TrackerOptions());
  const Eigen::VectorXd& previous = fx.TruthPose(kFrame - 1);
  long evaluations = 0;
  long frames = 0;
  for (auto _ : state) {
    const FrameEstimate est = tracker.TrackFrame(take.detections, kFrame, previous);
    evaluations += est.evaluations;
    ++frames;
    benchmark::DoNotOptimize(est.fitness);
  }
  state.counters["evaluations"] =
      benchmark::Counter(static_cast<double>(evaluations), benchmark::Counter::kAvgIterations);
  state.counters["markers"] = take.model.num_markers();
  state.SetLabel(std::to_string(take.model.num_markers()) + " markers");
}
BENCHMARK(BM_TrackFrame53)->Name("BM_TrackFrame/ours_robust_53")->Apply(WithMinimum);

// One naive evaluation (bench/naive_fitness.h) of poses around the truth:
// paper: the robust likelihood alone; ours: with the point prior.
void BM_NaiveFitness(benchmark::State& state, bool paper) {
  const testing::LikelihoodFixture& fx = CleanWalk();
  TrackerOptions o = paper ? TrackerOptions::Paper() : TrackerOptions();
  Tracker tracker(*fx.model, fx.take.rig, fx.take.info.fps, o);
  tracker.SetFrame(fx.take.detections, kFrame);
  const bench::NaiveFitness naive = MakeNaive(tracker, fx);
  const std::vector<Eigen::VectorXd> poses = PosesAround(fx.TruthPose(kFrame - 1), 256);
  int i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(naive(poses[i++ & 255]));
  state.SetLabel(paper ? "likelihood" : "likelihood + point prior");
}
BENCHMARK_CAPTURE(BM_NaiveFitness, paper, true)->Apply(WithMinimum)->Unit(benchmark::kNanosecond);
BENCHMARK_CAPTURE(BM_NaiveFitness, ours, false)->Apply(WithMinimum)->Unit(benchmark::kNanosecond);

}  // namespace
}  // namespace swarmcap
