#include "swarmcap/experiment/experiment.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <filesystem>
#include <mutex>
#include <thread>

#include <fmt/core.h>

#include "swarmcap/eval/metrics.h"
#include "swarmcap/io/take.h"
#include "swarmcap/track/oracle_fit.h"
#include "swarmcap/track/presets.h"
#include "swarmcap/util/error.h"

namespace swarmcap {
namespace fs = std::filesystem;
namespace {

double SecondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

template <typename T>
bool Contains(const std::vector<T>& v, const T& x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

}  // namespace

bool ExperimentOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!builtin && mocap_dir.empty()) return fail("--mocap DIR is required (or --builtin)");
  // Ranges: docs/FORMATS.md, "Numeric arguments".
  if (runs < 1 || runs > 100) return fail("--runs must be in [1, 100], got " + std::to_string(runs));
  if (table5_runs < 1 || table5_runs > 100) return fail("table5_runs must be in [1, 100]");
  if (figure_runs < 1 || figure_runs > 100) return fail("--figure-runs must be in [1, 100], got " + std::to_string(figure_runs));
  if (peer_runs < 1 || peer_runs > 100) return fail("--peer-runs must be in [1, 100], got " + std::to_string(peer_runs));
  if (frames < 2 || frames > 100000) return fail("--frames must be in [2, 100000], got " + std::to_string(frames));
  if (quick_frames < 2 || quick_frames > 100000) return fail("quick_frames must be in [2, 100000]");
  if (jobs < 0 || jobs > 256) return fail("--jobs must be in [1, 256] (or 0 for every core), got " + std::to_string(jobs));
  if (likelihoods.empty()) return fail("--likelihoods needs at least one of robust, epipolar");
  for (const std::string& l : likelihoods) {
    if (l != "robust" && l != "epipolar") return fail("--likelihoods: unknown likelihood '" + l + "' (robust, epipolar)");
    if (std::count(likelihoods.begin(), likelihoods.end(), l) > 1) return fail("--likelihoods: '" + l + "' given twice");
  }
  if (trackers.empty()) return fail("--trackers needs at least one of paper, swarmcap");
  for (const std::string& t : trackers) {
    if (t != "paper" && t != "swarmcap") return fail("--trackers: unknown tracker '" + t + "' (paper, swarmcap)");
    if (std::count(trackers.begin(), trackers.end(), t) > 1) return fail("--trackers: '" + t + "' given twice");
  }
  for (const std::string& a : algorithms) {
    if (a.empty()) return fail("--algorithms: empty name");
    if (std::count(algorithms.begin(), algorithms.end(), a) > 1) return fail("--algorithms: '" + a + "' given twice");
  }
  if (!(budget_fraction > 0.0 && budget_fraction <= 1.0)) return fail("budget_fraction must be in (0, 1]");
  return true;
}

std::string TakeSetting::Key() const {
  return fmt::format("fps{:g}_dr{:g}_fp{:g}_n{:g}", fps, detection_rate, false_positives_pct, noise_mm);
}

std::string TrackVariant::Key() const { return tracker + "/" + algorithm + "/" + likelihood + "/" + config; }

int ExperimentPlan::RunsOf(const std::string& algorithm) const {
  const TrackerAlgorithm* a = FindTrackerAlgorithm(algorithm);
  return a != nullptr && a->needs_pagmo ? peer_runs : runs;
}

int ExperimentPlan::FindTake(const std::string& action, const TakeSetting& setting) const {
  auto it = take_index_.find(action + "|" + setting.Key());
  return it == take_index_.end() ? -1 : it->second;
}

int ExperimentPlan::FindJob(int take, const TrackVariant& variant, uint64_t seed) const {
  auto it = job_index_.find(fmt::format("{}|{}|{}", take, variant.Key(), seed));
  return it == job_index_.end() ? -1 : it->second;
}

int ExperimentResults::FailedJobs() const {
  return static_cast<int>(std::count_if(jobs.begin(), jobs.end(), [](const JobOutcome& j) { return !j.ok; }));
}

int ExperimentResults::FailedTakes() const {
  return static_cast<int>(std::count_if(takes.begin(), takes.end(), [](const TakeOutcome& t) { return !t.ok; }));
}

ExperimentPlan MakePaperPlan(const ExperimentOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw UsageError(error);
  ClipDiscovery clips = options.builtin ? BuiltinClips() : DiscoverClips(options.mocap_dir);
  return MakePaperPlan(options, std::move(clips));
}

ExperimentPlan MakePaperPlan(const ExperimentOptions& options, ClipDiscovery clips) {
  std::string error;
  if (!options.IsValid(&error)) throw UsageError(error);
  SelectActions(options.actions, &clips);
  ExperimentPlan plan;
  plan.options = options;
  plan.clips = std::move(clips);
  plan.runs = options.EffectiveRuns();
  plan.table5_runs = std::min(options.table5_runs, plan.runs);
  plan.figure_runs = std::min(options.figure_runs, plan.runs);
  plan.peer_runs = std::min(options.peer_runs, plan.runs);
  plan.frames = options.EffectiveFrames();
  plan.frames_12fps = std::max(2, static_cast<int>(std::lround(plan.frames * 12.0 / 25.0)));
  plan.trackers = options.trackers;
  plan.table2 = TakeSetting{25.0, 1.0, 0.0, 0.0};
  plan.table5 = TakeSetting{12.0, 1.0, 0.0, 0.0};
  plan.configs = {"base", "config1", "config2", "config3"};

  // Table VII's algorithms: apso first, then those the tracker accepts.
  plan.algorithms = {"apso"};
  for (const std::string& a : options.algorithms) {
    if (a == "apso") continue;
    TrackerOptions probe;
    probe.algorithm = a;
    if (!probe.IsValid(&error)) {
      if (options.algorithms_strict) throw UsageError("--algorithms: " + error);
      plan.unavailable.push_back(a + ": " + error);
      continue;
    }
    plan.algorithms.push_back(a);
  }

  FigureSpec f3{"fig3", "dr", "Fig. 3: detection rate DR (FP 0, no noise)", {1.0, 0.9, 0.8, 0.7, 0.6}, {}};
  for (double v : f3.values) f3.settings.push_back({25.0, v, 0.0, 0.0});
  FigureSpec f4{"fig4", "fp", "Fig. 4: false positives FP % (DR 0.9, noise 20 mm)", {0.0, 20.0, 40.0}, {}};
  for (double v : f4.values) f4.settings.push_back({25.0, 0.9, v, 20.0});
  FigureSpec f5{"fig5", "noise_mm", "Fig. 5: noise sigma mm (DR 0.9, FP 20 %)", {0.0, 20.0, 40.0}, {}};
  for (double v : f5.values) f5.settings.push_back({25.0, 0.9, 20.0, v});
  plan.figures = {f3, f4, f5};

  auto add_take = [&](const ClipChoice& clip, const TakeSetting& s) {
    const std::string key = clip.action + "|" + s.Key();
    auto it = plan.take_index_.find(key);
    if (it != plan.take_index_.end()) return it->second;
    PlanTake t;
    t.action = clip.action;
    t.setting = s;
    t.synth.motion = clip.motion;
    t.synth.skeleton_path = clip.skeleton_path;
    t.synth.fps = s.fps;
    t.synth.detection_rate = s.detection_rate;
    t.synth.false_positives_pct = s.false_positives_pct;
    t.synth.noise_mm = s.noise_mm;
    t.synth.seed = options.synth_seed;
    t.synth.frame_begin = 0;
    t.synth.frame_end = s.fps == 25.0 ? plan.frames : plan.frames_12fps;
    // A built-in motion only needs to be as long as the frames tracked.
    t.synth.builtin_duration_s = std::max(1.0, plan.frames / 25.0 + 0.5);
    t.floor = options.floor && s == plan.table2;
    if (!t.synth.IsValid(&error)) throw UsageError("synthesis settings of " + key + ": " + error);
    const int index = static_cast<int>(plan.takes.size());
    plan.takes.push_back(std::move(t));
    plan.take_index_[key] = index;
    return index;
  };
  auto add_job = [&](int take, const TrackVariant& v, uint64_t seed) {
    const std::string key = fmt::format("{}|{}|{}", take, v.Key(), seed);
    if (plan.job_index_.count(key)) return;
    PlanJob j;
    j.take = take;
    j.variant = v;
    j.seed = seed;
    TrackerOptions& o = j.tracker;
    // "paper": the paper's tracker; else swarmcap's (the defaults) with the
    // recovery sweeps off, so that every cell spends the same evaluations
    // per frame (Tables III/IV and VII compare at equal budget).
    if (v.tracker == "paper") {
      o = TrackerOptions::Paper();
    } else {
      o.recovery_sweeps = 0;
    }
    o.algorithm = v.algorithm;
    o.likelihood.type = v.likelihood;
    o.config = v.config;
    o.seed = seed;
    o.threads = 1;
    o.init = "truth";
    if (options.budget_fraction < 1.0) {
      const ConfigPreset* preset = FindConfigPreset(v.config);
      SWARMCAP_CHECK(preset != nullptr);
      for (int s = 0; s < kNumPartitions; ++s) {
        o.particles[s] = std::max(2, static_cast<int>(std::lround(preset->stages[s].particles * options.budget_fraction)));
        o.iterations[s] = preset->stages[s].iterations;
      }
    }
    if (!o.IsValid(&error)) throw UsageError("tracker settings " + v.Key() + ": " + error);
    plan.job_index_[key] = static_cast<int>(plan.jobs.size());
    plan.jobs.push_back(std::move(j));
  };

  const std::string table4_tracker =
      Contains(plan.trackers, std::string("paper")) ? std::string("paper") : plan.trackers.front();
  for (const ClipChoice& clip : plan.clips.actions) {
    if (!clip.found) continue;
    const int t2 = add_take(clip, plan.table2);
    for (const std::string& lik : options.likelihoods) {
      for (const std::string& tr : plan.trackers) {
        for (const std::string& alg : plan.algorithms) {  // Tables II (apso), VI, VII
          for (int r = 1; r <= plan.RunsOf(alg); ++r) add_job(t2, {tr, alg, lik, "base"}, r);
        }
      }
      for (const std::string& cfg : plan.configs) {  // Table IV
        for (int r = 1; r <= plan.runs; ++r) add_job(t2, {table4_tracker, "apso", lik, cfg}, r);
      }
    }
    const int t5 = add_take(clip, plan.table5);
    for (const std::string& lik : options.likelihoods) {
      for (const std::string& tr : plan.trackers) {
        for (int r = 1; r <= plan.table5_runs; ++r) add_job(t5, {tr, "apso", lik, "base"}, r);
      }
    }
    for (const FigureSpec& fig : plan.figures) {
      for (const TakeSetting& s : fig.settings) {
        const int t = add_take(clip, s);
        for (const std::string& lik : options.likelihoods) {
          for (const std::string& tr : plan.trackers) {
            for (int r = 1; r <= plan.figure_runs; ++r) add_job(t, {tr, "apso", lik, "base"}, r);
          }
        }
      }
    }
  }
  return plan;
}

namespace {

// Runs fn(i) for i in [0, n) on `workers` threads; fn never throws.
void ParallelFor(int n, int workers, const std::function<void(int)>& fn) {
  std::atomic<int> next{0};
  auto work = [&] {
    for (int i = next++; i < n; i = next++) fn(i);
  };
  std::vector<std::thread> pool;
  for (int w = 1; w < std::min(workers, n); ++w) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
}

struct PreparedTake {
  Take take;
  std::unique_ptr<BodyModel> model;
};

}  // namespace

ExperimentResults RunPlan(const ExperimentPlan& plan, const ExperimentProgress& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  ExperimentResults results;
  results.workers = plan.options.jobs > 0 ? plan.options.jobs
                                          : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  results.takes.resize(plan.takes.size());
  results.jobs.resize(plan.jobs.size());
  const int total = static_cast<int>(plan.takes.size() + plan.jobs.size());
  std::mutex progress_mutex;
  int done = 0;
  auto report = [&] {
    std::lock_guard<std::mutex> lock(progress_mutex);
    ++done;
    if (progress) progress(done, total);
  };

  std::vector<PreparedTake> prepared(plan.takes.size());
  ParallelFor(static_cast<int>(plan.takes.size()), results.workers, [&](int i) {
    const auto ti = std::chrono::steady_clock::now();
    const PlanTake& pt = plan.takes[i];
    TakeOutcome& out = results.takes[i];
    try {
      prepared[i].take = Synthesize(pt.synth, &out.synth);
      prepared[i].model = std::make_unique<BodyModel>(BuildTakeBodyModel(prepared[i].take));
      out.frames = prepared[i].take.info.num_frames;
      if (pt.floor) {
        const OracleFitResult fit = FitTakeToTruth(prepared[i].take, *prepared[i].model);
        out.floor_mean_mm = Evaluate(*prepared[i].take.truth, fit.markers).mean_mm;
      }
      out.ok = true;
    } catch (const std::exception& e) {
      out.error = e.what();
      prepared[i].model.reset();
    }
    out.seconds = SecondsSince(ti);
    report();
  });

  ParallelFor(static_cast<int>(plan.jobs.size()), results.workers, [&](int i) {
    const auto ti = std::chrono::steady_clock::now();
    const PlanJob& job = plan.jobs[i];
    JobOutcome& out = results.jobs[i];
    const PreparedTake& pt = prepared[job.take];
    if (!results.takes[job.take].ok) {
      out.error = "take not synthesised: " + results.takes[job.take].error;
    } else {
      try {
        const TrackResult r = TrackTake(pt.take, *pt.model, job.tracker);
        const EvalResult e = Evaluate(*pt.take.truth, r.markers);
        out.frames = static_cast<int>(r.frames.size());
        out.mean_mm = e.mean_mm;
        out.std_mm = e.std_mm;
        out.mmta_pct = e.mmta_pct;
        out.mmtp_mm = e.mmtp_mm;
        out.frames_without_match = e.frames_without_match;
        out.pooled = e.pooled;
        out.frame_mean_mm.reserve(e.per_frame.size());
        for (const FrameEval& f : e.per_frame) out.frame_mean_mm.push_back(f.mean_mm);
        double ms = 0, refine = 0, evals = 0;
        for (const FrameEstimate& f : r.frames) {
          ms += f.ms;
          refine += f.refine_ms;
          evals += static_cast<double>(f.evaluations);
          for (int s = 0; s < kNumPartitions; ++s) out.stage_ms[s] += f.stage_ms[s];
        }
        const double n = std::max<size_t>(1, r.frames.size());
        out.ms_per_frame = ms / n;
        out.refine_ms = refine / n;
        out.evaluations_per_frame = evals / n;
        for (double& s : out.stage_ms) s /= n;
        out.ok = true;
      } catch (const std::exception& e) {
        out.error = e.what();
      }
    }
    out.seconds = SecondsSince(ti);
    report();
  });
  results.seconds = SecondsSince(t0);
  return results;
}

ExperimentRun RunPaperExperiment(const ExperimentOptions& options, const std::string& out_dir,
                                 const ExperimentProgress& progress) {
  if (out_dir.empty()) throw UsageError("--out DIR is required");
  ExperimentRun run;
  // Refuse a folder that is not ours before spending any time on it.
  OutputRule rule{"experiment", options.force, {}};
  if (!options.builtin) rule.inputs.push_back(options.mocap_dir);
  if (!options.plot_script.empty()) rule.inputs.push_back(options.plot_script);
  OutputFolder out(out_dir, rule);
  run.plan = MakePaperPlan(options);
  run.results = RunPlan(run.plan, progress);
  run.report = WriteReport(run.plan, run.results, out.staging());
  out.Commit();
  return run;
}

}  // namespace swarmcap
