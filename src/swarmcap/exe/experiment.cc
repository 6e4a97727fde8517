// swarmcap experiment paper: every experiment of the paper's section IV
// (experiment/experiment.h) on takes synthesised from a folder of clips.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <fmt/core.h>

#include "swarmcap/exe/commands.h"
#include "swarmcap/exe/pipeline.h"
#include "swarmcap/experiment/experiment.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap::exe {
namespace {

std::vector<std::string> SplitList(const std::string& text, const char* what) {
  std::vector<std::string> out;
  if (Trim(text).empty()) return out;
  for (std::string_view p : SplitDelimited(text, ',')) {
    const std::string s(Trim(p));
    if (s.empty()) throw UsageError(fmt::format("{}: empty entry in '{}'", what, text));
    out.push_back(s);
  }
  return out;
}

// The command line of this process (for the report's header); main() does
// not hand argv to the verbs, Linux has it in /proc/self/cmdline.
std::string CommandLine() {
  std::FILE* f = std::fopen("/proc/self/cmdline", "rb");
  if (!f) return "swarmcap experiment paper ...";
  std::string raw;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) raw.append(buf, n);
  std::fclose(f);
  std::string s;
  size_t start = 0;
  for (int i = 0; start < raw.size(); ++i) {
    size_t end = raw.find('\0', start);
    if (end == std::string::npos) end = raw.size();
    std::string arg = raw.substr(start, end - start);
    if (i == 0) arg = "swarmcap";  // the binary's path is machine-specific
    if (arg.empty() || arg.find_first_of(" \t'\"$*?") != std::string::npos) arg = "'" + arg + "'";
    s += (i ? " " : "") + arg;
    start = end + 1;
  }
  return s;
}

}  // namespace

void AddExperimentCommand(CLI::App& app) {
  struct Args {
    ExperimentOptions options;
    std::string out, likelihoods = "robust,epipolar", trackers = "paper,swarmcap", algorithms, actions;
    bool no_plots = false, quiet = false, plan_only = false;
  };
  auto a = std::make_shared<Args>();
  ExperimentOptions& o = a->options;
  CLI::App* cmd = app.add_subcommand("experiment", "Re-run the paper's experiments; see `experiment paper --help`");
  cmd->require_subcommand(1);
  CLI::App* paper = cmd->add_subcommand(
      "paper",
      "Every experiment of the paper's section IV (Tables II-VII, Figs 3-5) on takes synthesised from one clip per "
      "action of --mocap, in parallel; writes report.md (beside the paper's numbers), CSVs and PNG plots to --out");
  auto* mocap = paper->add_option("--mocap", o.mocap_dir,
                                  "folder of clips named <source>_<subject>_<action>_<take>.bvh|amc (an AMC beside "
                                  "its <source>_<subject>.asf)");
  auto* builtin = paper->add_flag("--builtin", o.builtin, "use the built-in procedural motions instead of clips");
  mocap->excludes(builtin);
  paper->add_option("--out", a->out, "output folder (replaced when it is an earlier experiment's)")->required();
  paper->add_option("--runs", o.runs, "seeds per cell for Tables II, IV, VII (Table V: min(3, runs))")
      ->capture_default_str();
  paper->add_option("--figure-runs", o.figure_runs, "seeds per cell of Figs 3-5 (at most --runs)")
      ->capture_default_str();
  paper->add_option("--peer-runs", o.peer_runs, "seeds of the pagmo peers in Table VII (at most --runs)")
      ->capture_default_str();
  paper->add_flag("--quick", o.quick, "1 run, 10 frames per take (CI; a few minutes)");
  paper->add_option("--frames", o.frames, "frames at 25 fps tracked per take (without --quick)")
      ->capture_default_str();
  paper->add_option("--jobs", o.jobs, "jobs at once (0: every core)")->capture_default_str();
  paper->add_option("--likelihoods", a->likelihoods, "comma-separated: robust, epipolar")->capture_default_str();
  paper->add_option("--trackers", a->trackers, "comma-separated: paper (TrackerOptions::Paper()), swarmcap (defaults)")
      ->capture_default_str();
  paper->add_option("--algorithms", a->algorithms,
                    "Table VII: comma-separated algorithms compared with apso (default pa,apf,pf,pso,classic-pso,"
                    "pagmo-pso,pagmo-cmaes,pagmo-pso-unstaged,pagmo-cmaes-unstaged, the pagmo ones skipped in a "
                    "build without pagmo2; "
                    "given explicitly, an unknown one is an error)");
  paper->add_option("--actions", a->actions, "comma-separated subset of stretch,wave,walk,jog,jump,skip");
  AddSeedOption(paper, "--synth-seed", &o.synth_seed, "seed of every synthesised take");
  AddForceFlag(paper, &o.force);
  paper->add_flag("--no-plots", a->no_plots, "do not run the plot script");
  paper->add_option("--python", o.python, "python interpreter with matplotlib (default: /usr/bin/python3, else python3)");
  paper->add_option("--plot-script", o.plot_script, "plot script (default: scripts/plot_experiments.py)");
  paper->add_flag("--quiet", a->quiet, "no progress lines");
  paper->add_flag("--plan-only", a->plan_only, "print the clips, takes and jobs that would run, and stop");
  paper->callback([a] {
    ExperimentOptions& opt = a->options;
    if (!opt.builtin && opt.mocap_dir.empty()) throw UsageError("experiment paper: --mocap DIR (or --builtin) is required");
    opt.likelihoods = SplitList(a->likelihoods, "--likelihoods");
    opt.trackers = SplitList(a->trackers, "--trackers");
    if (!a->algorithms.empty()) {
      opt.algorithms = SplitList(a->algorithms, "--algorithms");
      opt.algorithms_strict = true;
    }
    opt.actions = SplitList(a->actions, "--actions");
    opt.plots = !a->no_plots;
    if (opt.command_line.empty()) opt.command_line = CommandLine();
    std::string error;
    if (!opt.IsValid(&error)) throw UsageError("experiment paper: " + error);
    if (a->plan_only) {
      const ExperimentPlan plan = MakePaperPlan(opt);
      // Time per tracked frame measured in the full run on the 2-core
      // development machine, two jobs at once (Table VII's ms/frame,
      // 2026-12-15): apso ~16 ms, the others ~22 ms, pagmo-cmaes-unstaged
      // ~127 ms (pagmo's O(n^3) sampling at n = 45).
      long frames = 0;
      double seconds = 0.0;
      for (const PlanJob& j : plan.jobs) {
        const int n = plan.takes[j.take].synth.frame_end;
        frames += n;
        const std::string& alg = j.variant.algorithm;
        seconds += n * (alg == "apso" ? 0.016 : alg == "pagmo-cmaes-unstaged" ? 0.127 : 0.022) * opt.budget_fraction;
      }
      const int workers = opt.jobs > 0 ? opt.jobs : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
      fmt::print("experiment paper (plan only): {} actions found of 6, {} takes, {} jobs, {} tracked frames; about "
                 "{:.0f} min on {} free cores (apso ~16 ms, pagmo-cmaes-unstaged ~127 ms, the others ~22 ms per frame)\n",
                 plan.clips.NumFound(), plan.takes.size(), plan.jobs.size(), frames, seconds / workers / 60.0,
                 workers);
      for (const ClipChoice& c : plan.clips.actions) {
        fmt::print("  {:8} {}\n", c.action, c.found ? c.file : "missing (" + c.note + ")");
      }
      for (const std::string& r : plan.clips.rejected) fmt::print("  not used: {}\n", r);
      for (const std::string& u : plan.unavailable) fmt::print("  not run: {}\n", u);
      return;
    }
    const auto t0 = std::chrono::steady_clock::now();
    auto last = t0;
    const bool quiet = a->quiet;
    ExperimentProgress progress = [&, quiet](int done, int total) {
      if (quiet) return;
      const auto now = std::chrono::steady_clock::now();
      const double since = std::chrono::duration<double>(now - last).count();
      if (done != total && since < 10.0) return;
      last = now;
      const double elapsed = std::chrono::duration<double>(now - t0).count();
      const double left = done > 0 ? elapsed * (total - done) / done : 0.0;
      std::fprintf(stderr, "experiment: %d/%d takes+jobs, %.0f s elapsed, ~%.0f s left\n", done, total, elapsed,
                   left);
      std::fflush(stderr);
    };
    const ExperimentRun run = RunPaperExperiment(opt, a->out, progress);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    fmt::print("experiment paper: {} actions found of 6, {} takes, {} jobs ({} failed) on {} workers in {:.1f} s\n",
               run.plan.clips.NumFound(), run.plan.takes.size(), run.plan.jobs.size(), run.results.FailedJobs(),
               run.results.workers, wall);
    for (const ClipChoice& c : run.plan.clips.actions) {
      fmt::print("  {:8} {}\n", c.action, c.found ? c.file : "missing (" + c.note + ")");
    }
    fmt::print("  plots: {}\n  report: {}/report.md\n", run.report.plots_status, a->out);
    if (run.results.FailedJobs() > 0 || run.results.FailedTakes() > 0) {
      throw std::runtime_error(fmt::format("{} take(s) and {} job(s) failed; see {}/report.md",
                                           run.results.FailedTakes(), run.results.FailedJobs(), a->out));
    }
  });
}

}  // namespace swarmcap::exe
