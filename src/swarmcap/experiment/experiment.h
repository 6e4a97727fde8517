// `swarmcap experiment paper`: every experiment of the paper's section IV
// re-run on takes synthesised from one clip per action (clips.h), in
// parallel over jobs, with a report beside the paper's published numbers.
//
// What runs (one "job" = TrackTake of one take with one tracker variant and
// one seed; jobs shared by several tables run once):
//  - Table II: base config, 25 fps, DR 1, FP 0, no noise; seeds 1..runs;
//    the paper's tracker (TrackerOptions::Paper()) and swarmcap's
//    (TrackerOptions{}).
//  - Tables III/IV: config1, config2, config3 vs base, same setting, same
//    seeds; the paper's tracker only.
//  - Table V: 12 fps (P0 doubled by the tracker), seeds 1..min(3, runs).
//  - Table VI: the per-stage wall time of the Table II jobs.
//  - Table VII: apso vs every other algorithm (pa, apf, pf, pso,
//    classic-pso by default), Table II's setting and seeds, both trackers.
//  - Figs 3-5: DR in {1, .9, .8, .7, .6} (FP 0, no noise); FP in {0, 20,
//    40} % at DR .9 with noise 20 mm; noise in {0, 20, 40} mm at DR .9 with
//    FP 20; seeds 1..min(figure_runs, runs); per-frame error curves.
// Every cell for every likelihood of `likelihoods`. Takes: views 0,4,8,12
// of the pear16 ring, synthesis seed `synth_seed`, the first `frames`
// frames at 25 fps (the same time span, rounded, at 12 fps). Tracking
// starts at the truth (init "truth") on one thread per job.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "swarmcap/body/body_model.h"
#include "swarmcap/eval/metrics.h"
#include "swarmcap/experiment/clips.h"
#include "swarmcap/synth/synthesize.h"
#include "swarmcap/track/tracker.h"

namespace swarmcap {

struct ExperimentOptions {
  std::string mocap_dir;         // folder of clips; ignored when builtin
  bool builtin = false;          // the built-in procedural motions instead of clips
  std::vector<std::string> actions;  // only these actions (empty: all six)
  int runs = 5;                  // seeds 1..runs for Tables II, IV and VII; >= 1
  int table5_runs = 3;           // Table V uses min(this, runs) seeds (the paper's 3)
  int figure_runs = 1;           // Figs 3-5 use min(this, runs) seeds
  // The pagmo peers (pagmo-*) of Table VII use min(this, runs) seeds. By
  // default as many as the others; fewer saves time, since they cost more
  // per frame than apso (pagmo-cmaes-unstaged about 8x, pagmo's O(n^3)
  // sampling at n = 45). >= 1.
  int peer_runs = 5;
  bool quick = false;            // 1 run, `quick_frames` frames (CI)
  int frames = 100;              // frames at 25 fps per take; >= 2
  int quick_frames = 10;         // frames with quick; >= 2
  int jobs = 0;                  // worker threads; 0: the hardware's cores
  std::vector<std::string> likelihoods = {"robust", "epipolar"};
  std::vector<std::string> trackers = {"paper", "swarmcap"};  // Tables II, V, VI, VII, Figs
  // Table VII: compared with apso (an entry the tracker does not know, or
  // this build cannot run (the pagmo peers without pagmo2), is skipped and
  // reported as unavailable, unless algorithms_strict).
  std::vector<std::string> algorithms = {"pa",        "apf",         "pf",
                                         "pso",       "classic-pso", "pagmo-pso",
                                         "pagmo-cmaes", "pagmo-pso-unstaged", "pagmo-cmaes-unstaged"};
  bool algorithms_strict = false;
  // Every stage's particle count is multiplied by this (rounded, at least
  // 2; iterations unchanged): < 1 only for tests and smoke runs. (0, 1].
  double budget_fraction = 1.0;
  uint64_t synth_seed = 1;
  bool floor = true;             // fit the truth (the oracle floor) of every Table II take
  // Plots: `python` (default "": /usr/bin/python3, else python3 on the
  // PATH) runs `plot_script` (default: scripts/plot_experiments.py of the
  // source tree) when it can import matplotlib.
  bool plots = true;
  std::string python;
  std::string plot_script;
  std::string command_line;      // written at the top of the report
  bool force = false;            // --force: write into a folder that is not an experiment's (io/output_folder.h)

  // The effective values (quick applied).
  int EffectiveRuns() const { return quick ? 1 : runs; }
  int EffectiveFrames() const { return quick ? quick_frames : frames; }
  bool IsValid(std::string* error) const;
};

// The synthesis settings of one take (besides the clip).
struct TakeSetting {
  double fps = 25.0;
  double detection_rate = 1.0;
  double false_positives_pct = 0.0;
  double noise_mm = 0.0;
  std::string Key() const;  // e.g. "fps25_dr1_fp0_n0"
  bool operator==(const TakeSetting& o) const = default;
};

// A tracker configuration of a job (without the seed).
struct TrackVariant {
  std::string tracker;     // "paper" | "swarmcap"
  std::string algorithm;   // TrackerOptions::algorithm
  std::string likelihood;  // "robust" | "epipolar"
  std::string config;      // a preset of presets.h
  std::string Key() const;
  bool operator==(const TrackVariant& o) const = default;
};

struct PlanTake {
  std::string action;
  TakeSetting setting;
  SynthOptions synth;
  bool floor = false;  // fit the truth too
};

struct PlanJob {
  int take = 0;  // index into ExperimentPlan::takes
  TrackVariant variant;
  uint64_t seed = 1;
  TrackerOptions tracker;  // the options TrackTake gets
};

// One figure of Figs 3-5: a variable and the settings it runs through.
struct FigureSpec {
  std::string id;        // "fig3"
  std::string variable;  // "dr", "fp", "noise_mm"
  std::string title;
  std::vector<double> values;
  std::vector<TakeSetting> settings;  // one per value
};

struct ExperimentPlan {
  ExperimentOptions options;
  ClipDiscovery clips;
  int runs = 1, table5_runs = 1, figure_runs = 1, peer_runs = 1, frames = 0, frames_12fps = 0;
  std::vector<std::string> trackers;          // in use
  std::vector<std::string> algorithms;        // Table VII, apso first
  std::vector<std::string> unavailable;       // "NAME: why" (not run)
  TakeSetting table2, table5;
  std::vector<std::string> configs;           // Table IV, base first
  std::vector<FigureSpec> figures;
  std::vector<PlanTake> takes;
  std::vector<PlanJob> jobs;

  // -1 when absent.
  int FindTake(const std::string& action, const TakeSetting& setting) const;
  // The seeds Table VII runs `algorithm` with: peer_runs for a pagmo peer
  // (TrackerAlgorithm::needs_pagmo), else runs.
  int RunsOf(const std::string& algorithm) const;
  int FindJob(int take, const TrackVariant& variant, uint64_t seed) const;

  std::map<std::string, int> take_index_, job_index_;
};

// Discovers the clips (InputError for a missing --mocap folder) and lays
// out every take and job. UsageError for invalid options.
ExperimentPlan MakePaperPlan(const ExperimentOptions& options);
// The same with the clips given (tests).
ExperimentPlan MakePaperPlan(const ExperimentOptions& options, ClipDiscovery clips);

struct TakeOutcome {
  bool ok = false;
  std::string error;
  int frames = 0;
  SynthSummary synth;
  double floor_mean_mm = kEvalNaN;  // oracle fit vs truth (when fitted)
  double seconds = 0.0;
};

struct JobOutcome {
  bool ok = false;
  std::string error;
  int frames = 0;
  double mean_mm = kEvalNaN, std_mm = kEvalNaN, mmta_pct = kEvalNaN, mmtp_mm = kEvalNaN;
  int frames_without_match = 0;
  MetricSummary pooled;
  std::vector<double> frame_mean_mm;  // per tracked frame (NaN when undefined)
  double ms_per_frame = 0.0;          // mean wall time of a frame
  std::array<double, kNumPartitions> stage_ms{};  // mean per frame
  double refine_ms = 0.0;             // mean per frame
  double evaluations_per_frame = 0.0;
  double seconds = 0.0;               // the whole job
};

struct ExperimentResults {
  std::vector<TakeOutcome> takes;  // as plan.takes
  std::vector<JobOutcome> jobs;    // as plan.jobs
  double seconds = 0.0;
  int workers = 1;
  int FailedJobs() const;
  int FailedTakes() const;
};

// Called from worker threads (serialised by the runner) after each take
// and job: (done, total) over takes + jobs.
using ExperimentProgress = std::function<void(int, int)>;

// Synthesises every take, then runs every job, on `workers` threads
// (options.jobs; 0: the hardware's). A failing take or job is recorded in
// its outcome, never thrown. Results depend on the seeds only.
ExperimentResults RunPlan(const ExperimentPlan& plan, const ExperimentProgress& progress = {});

struct ReportSummary {
  std::vector<std::string> files;  // written, relative to the folder
  std::string plots_status;        // what happened to the plots
  int plots = 0;
};

// Writes report.md, experiment.json and every CSV into `dir` (an existing
// folder, normally a staging one), then runs the plot script on it when
// plan.options.plots. Never throws for a failed plot: it is reported.
ReportSummary WriteReport(const ExperimentPlan& plan, const ExperimentResults& results, const std::string& dir);

// The whole command: plan, run, write into a staging folder and replace
// options.out (an existing folder only when empty or holding
// experiment.json). Throws UsageError / InputError before any work.
struct ExperimentRun {
  ExperimentPlan plan;
  ExperimentResults results;
  ReportSummary report;
};
ExperimentRun RunPaperExperiment(const ExperimentOptions& options, const std::string& out_dir,
                                 const ExperimentProgress& progress = {});

}  // namespace swarmcap
