// WriteReport: the CSVs behind every table and figure, report.md beside the
// paper's numbers, experiment.json, and the plots.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "swarmcap/experiment/experiment.h"
#include "swarmcap/experiment/paper_numbers.h"
#include "swarmcap/track/presets.h"
#include "swarmcap/util/text.h"

#ifndef SWARMCAP_SOURCE_DIR
#define SWARMCAP_SOURCE_DIR "."
#endif

namespace swarmcap {
namespace fs = std::filesystem;
namespace {

// A table cell: the mean over runs of one job family.
struct Cell {
  int expected = 0, n = 0, failed = 0;
  double mmta = kEvalNaN, mmtp = kEvalNaN, mu = kEvalNaN, sigma = kEvalNaN;
  double mu_min = kEvalNaN, mu_max = kEvalNaN;
  double ms = kEvalNaN, evals = kEvalNaN, refine_ms = kEvalNaN;
  std::array<double, kNumPartitions> stage_ms{};
  int no_match_frames = 0;  // summed over runs
  std::vector<double> frame_mean_mm;  // mean over runs, per frame
  std::string status;       // ok | missing | failed | partial
  bool ok() const { return status == "ok"; }
};

double MeanFinite(const std::vector<double>& v) {
  double s = 0;
  int n = 0;
  for (double x : v) {
    if (std::isfinite(x)) {
      s += x;
      ++n;
    }
  }
  return n ? s / n : kEvalNaN;
}

class Aggregator {
 public:
  Aggregator(const ExperimentPlan& plan, const ExperimentResults& results) : plan_(plan), results_(results) {}

  Cell Get(const std::string& action, const TakeSetting& setting, const TrackVariant& v, int runs) const {
    Cell c;
    c.expected = runs;
    const ClipChoice* clip = plan_.clips.Find(action);
    const int take = plan_.FindTake(action, setting);
    if (!clip || !clip->found || take < 0) {
      c.status = "missing";
      return c;
    }
    std::vector<double> mmta, mmtp, mu, sigma, ms, evals, refine;
    std::array<std::vector<double>, kNumPartitions> stage;
    std::vector<const JobOutcome*> ok;
    for (int r = 1; r <= runs; ++r) {
      const int j = plan_.FindJob(take, v, r);
      if (j < 0 || !results_.jobs[j].ok) {
        ++c.failed;
        continue;
      }
      const JobOutcome& o = results_.jobs[j];
      ok.push_back(&o);
      mmta.push_back(o.mmta_pct);
      mmtp.push_back(o.mmtp_mm);
      mu.push_back(o.mean_mm);
      sigma.push_back(o.std_mm);
      ms.push_back(o.ms_per_frame);
      evals.push_back(o.evaluations_per_frame);
      refine.push_back(o.refine_ms);
      for (int s = 0; s < kNumPartitions; ++s) stage[s].push_back(o.stage_ms[s]);
      c.no_match_frames += o.frames_without_match;
    }
    c.n = static_cast<int>(ok.size());
    c.status = c.n == runs ? "ok" : (c.n == 0 ? "failed" : "partial");
    if (c.n == 0) return c;
    c.mmta = MeanFinite(mmta);
    c.mmtp = MeanFinite(mmtp);
    c.mu = MeanFinite(mu);
    c.sigma = MeanFinite(sigma);
    c.ms = MeanFinite(ms);
    c.evals = MeanFinite(evals);
    c.refine_ms = MeanFinite(refine);
    for (int s = 0; s < kNumPartitions; ++s) c.stage_ms[s] = MeanFinite(stage[s]);
    c.mu_min = *std::min_element(mu.begin(), mu.end());
    c.mu_max = *std::max_element(mu.begin(), mu.end());
    size_t frames = 0;
    for (const JobOutcome* o : ok) frames = std::max(frames, o->frame_mean_mm.size());
    for (size_t f = 0; f < frames; ++f) {
      std::vector<double> v2;
      for (const JobOutcome* o : ok) {
        if (f < o->frame_mean_mm.size()) v2.push_back(o->frame_mean_mm[f]);
      }
      c.frame_mean_mm.push_back(MeanFinite(v2));
    }
    return c;
  }

  // The mean of the per-action cells (the paper's MEAN row): only when
  // every found action's cell is complete.
  static Cell Mean(const std::vector<Cell>& cells) {
    Cell m;
    std::vector<double> mmta, mmtp, mu, sigma, ms, evals;
    int found = 0;
    for (const Cell& c : cells) {
      if (c.status == "missing") continue;
      ++found;
      if (!c.ok()) {
        m.status = "failed";
        continue;
      }
      mmta.push_back(c.mmta);
      mmtp.push_back(c.mmtp);
      mu.push_back(c.mu);
      sigma.push_back(c.sigma);
      ms.push_back(c.ms);
      evals.push_back(c.evals);
      m.no_match_frames += c.no_match_frames;
    }
    if (found == 0) {
      m.status = "missing";
      return m;
    }
    if (m.status.empty()) m.status = "ok";
    m.n = static_cast<int>(mu.size());
    m.mmta = MeanFinite(mmta);
    m.mmtp = MeanFinite(mmtp);
    m.mu = MeanFinite(mu);
    m.sigma = MeanFinite(sigma);
    m.ms = MeanFinite(ms);
    m.evals = MeanFinite(evals);
    return m;
  }

 private:
  const ExperimentPlan& plan_;
  const ExperimentResults& results_;
};

std::string Num(double v, int digits = 2) {
  if (std::isnan(v)) return "nan";
  return fmt::format("{:.{}f}", v, digits);
}

// A Markdown cell: the value, or the cell's status when it has none.
std::string Md(const Cell& c, double v, int digits = 2) {
  if (c.status == "missing") return "missing";
  if (c.n == 0) return "failed";
  if (std::isnan(v)) return "NaN";
  return fmt::format("{:.{}f}", v, digits) + (c.status == "partial" ? " (partial)" : "");
}

std::string Paper(double v, int digits = 2) {
  if (std::isnan(v)) return "NaN";
  return fmt::format("{:.{}f}", v, digits);
}

std::string Csv(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char ch : s) {
    if (ch == '"') out += '"';
    out += ch;
  }
  return out + "\"";
}

class Writer {
 public:
  explicit Writer(const std::string& dir) : dir_(dir) {}
  void File(const std::string& name, const std::string& text) {
    const fs::path p = fs::path(dir_) / name;
    fs::create_directories(p.parent_path());
    WriteFileAtomically(p.string(), text);
    files_.push_back(name);
  }
  const std::vector<std::string>& files() const { return files_; }

 private:
  std::string dir_;
  std::vector<std::string> files_;
};

std::string TrackerLabel(const std::string& t) {
  return t == "paper" ? "paper's tracker" : "swarmcap's tracker";
}

std::string ShellQuote(const std::string& s) {
  std::string out = "'";
  for (char ch : s) {
    if (ch == '\'') {
      out += "'\\''";
    } else {
      out += ch;
    }
  }
  return out + "'";
}

// The interpreter that runs the plots: `wanted`, or (empty) Debian's
// /usr/bin/python3 and then python3 on the PATH; the first that imports
// matplotlib. "" when none does.
std::string FindPython(const std::string& wanted) {
  const std::vector<std::string> candidates =
      wanted.empty() ? std::vector<std::string>{"/usr/bin/python3", "python3"} : std::vector<std::string>{wanted};
  for (const std::string& p : candidates) {
    if (std::system((ShellQuote(p) + " -c 'import matplotlib' >/dev/null 2>&1").c_str()) == 0) return p;
  }
  return "";
}

std::string CellCsvMetrics(const Cell& c) {
  return fmt::format("{},{},{},{},{},{},{},{},{},{}", c.status, c.n, Num(c.mmta), Num(c.mmtp), Num(c.mu),
                     Num(c.sigma), Num(c.mu_min), Num(c.mu_max), c.no_match_frames, Num(c.ms, 3));
}
constexpr const char* kCellCsvHeader =
    "status,runs,mmta_pct,mmtp_mm,mean_mm,std_mm,mean_mm_min,mean_mm_max,frames_without_match,ms_per_frame";

std::string FormatSeconds(double s) {
  if (s < 120) return fmt::format("{:.1f} s", s);
  return fmt::format("{:.0f} min {:.0f} s", std::floor(s / 60), std::fmod(s, 60.0));
}

}  // namespace

ReportSummary WriteReport(const ExperimentPlan& plan, const ExperimentResults& results, const std::string& dir) {
  const ExperimentOptions& opt = plan.options;
  Aggregator agg(plan, results);
  Writer w(dir);
  ReportSummary summary;
  std::ostringstream md;
  const std::vector<std::string>& liks = opt.likelihoods;
  std::vector<std::string> actions;
  for (const char* a : kExperimentActions) actions.push_back(a);

  // ---- takes.csv and runs.csv: the raw data.
  {
    std::string csv =
        "action,clip,setting,fps,dr,fp_pct,noise_mm,frames,true_detections,false_detections,missed,floor_mean_mm,"
        "seconds,status,error\n";
    for (size_t i = 0; i < plan.takes.size(); ++i) {
      const PlanTake& t = plan.takes[i];
      const TakeOutcome& o = results.takes[i];
      csv += fmt::format("{},{},{},{:g},{:g},{:g},{:g},{},{},{},{},{},{:.2f},{},{}\n", t.action,
                         Csv(plan.clips.Find(t.action)->file), t.setting.Key(), t.setting.fps, t.setting.detection_rate,
                         t.setting.false_positives_pct, t.setting.noise_mm, o.frames, o.synth.true_detections,
                         o.synth.false_detections, o.synth.missed, Num(o.floor_mean_mm), o.seconds,
                         o.ok ? "ok" : "failed", Csv(o.error));
    }
    w.File("takes.csv", csv);
    csv = "action,setting,tracker,algorithm,likelihood,config,seed,frames,mmta_pct,mmtp_mm,mean_mm,std_mm,"
          "pooled_mmta_pct,pooled_mmtp_mm,pooled_mean_mm,pooled_std_mm,frames_without_match,ms_per_frame,"
          "evaluations_per_frame,seconds,status,error\n";
    for (size_t i = 0; i < plan.jobs.size(); ++i) {
      const PlanJob& j = plan.jobs[i];
      const JobOutcome& o = results.jobs[i];
      const PlanTake& t = plan.takes[j.take];
      csv += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{:.2f},{},{}\n", t.action,
                         t.setting.Key(), j.variant.tracker, j.variant.algorithm, j.variant.likelihood,
                         j.variant.config, j.seed, o.frames, Num(o.mmta_pct), Num(o.mmtp_mm), Num(o.mean_mm),
                         Num(o.std_mm), Num(o.pooled.mmta_pct), Num(o.pooled.mmtp_mm), Num(o.pooled.mean_mm),
                         Num(o.pooled.std_mm), o.frames_without_match, Num(o.ms_per_frame, 3),
                         Num(o.evaluations_per_frame, 1), o.seconds, o.ok ? "ok" : "failed", Csv(o.error));
    }
    w.File("runs.csv", csv);
  }

  // ---- Header.
  md << "# The paper's experiments (section IV) re-run with swarmcap\n\n";
  md << "Command: `" << (opt.command_line.empty() ? std::string("(library call)") : opt.command_line) << "`\n\n";
  md << fmt::format(
      "- Clips: {} (one per action: the first usable clip in sorted file-name order; below).\n"
      "- Takes: synthesised as `swarmcap synth` does (its defaults otherwise): views 0,4,8,12 of the pear16 "
      "ring, truth = the source markers, first {} frames at 25 fps ({} at 12 fps, the same time span), synthesis seed {}; DR / FP / noise per table below "
      "(Tables II-IV, VI, VII: DR 1, FP 0, no noise).\n"
      "- Tracking: init at the truth (oracle fit of frame 0), one thread per job, {} jobs on {} workers; tracker "
      "seeds 1..{} (Tables II, IV, VII), 1..{} (Table VII's pagmo peers), 1..{} (Table V), 1..{} (Figs 3-5); cells "
      "are means over those seeds.\n"
      "- Trackers: **paper** = `TrackerOptions::Paper()` (zero-velocity motion model, every particle sampled, no "
      "point prior, no refinement, no recovery: the paper's tracker); **swarmcap** = `TrackerOptions{{}}` "
      "(constant-velocity prediction at half the last velocity, particle 0 at the centre, triangulated-point "
      "prior, gradient refinement) with its recovery sweeps off, so that every cell spends the same "
      "evaluations per frame. Table IV runs the {} tracker only.\n"
      "- Likelihoods: {}. Budgets: the presets of Tables I/III{}.\n"
      "- Wall time: {} for {} takes and {} jobs ({} failed).\n",
      plan.clips.source, plan.frames, plan.frames_12fps, opt.synth_seed, plan.jobs.size(), results.workers,
      plan.runs, plan.peer_runs, plan.table5_runs, plan.figure_runs,
      std::find(plan.trackers.begin(), plan.trackers.end(), "paper") != plan.trackers.end() ? "paper's"
                                                                                             : plan.trackers.front(),
      fmt::format("{}", [&] {
        std::string s;
        for (const std::string& l : liks) s += (s.empty() ? "" : ", ") + l;
        return s;
      }()),
      opt.budget_fraction < 1.0 ? fmt::format(" with every particle count scaled by {:g} (a smoke run, not the "
                                              "paper's budget)",
                                              opt.budget_fraction)
                                : "",
      FormatSeconds(results.seconds), plan.takes.size(), plan.jobs.size(), results.FailedJobs());
  if (!plan.unavailable.empty()) {
    md << "- Not run (the tracker does not know them):";
    for (const std::string& u : plan.unavailable) md << " `" << u << "`;";
    md << "\n";
  }
  md << "- Plots: @PLOTS@\n\n";
  md << "Errors in mm, MMTA in %. MMTP is the mean over the frames with at least one match; a `*` marks cells "
        "where some frame had no marker within 100 mm (the paper prints NaN there). mu (min-max) is the range "
        "of mu over the seeds.\n\n";

  // ---- Clips.
  md << "## Clips\n\n| action | clip | frames at 25 fps | oracle floor mu | note |\n|---|---|---|---|---|\n";
  for (const ClipChoice& c : plan.clips.actions) {
    if (!c.found) {
      md << fmt::format("| {} | missing | | | {} |\n", c.action, c.note);
      continue;
    }
    const int t = plan.FindTake(c.action, plan.table2);
    const TakeOutcome& o = results.takes[t];
    std::string note = c.skeleton_path.empty() ? "" : "skeleton " + fs::path(c.skeleton_path).filename().string();
    if (c.candidates.size() > 1) {
      note += (note.empty() ? "" : "; ") + fmt::format("{} other candidate(s)", c.candidates.size() - 1);
    }
    if (!o.ok) note += (note.empty() ? "" : "; ") + std::string("FAILED: ") + o.error;
    md << fmt::format("| {} | {} | {} | {} | {} |\n", c.action, c.file, o.frames,
                      std::isnan(o.floor_mean_mm) ? "-" : Num(o.floor_mean_mm), note);
  }
  if (!plan.clips.rejected.empty()) {
    md << "\nFiles not used:\n";
    for (const std::string& r : plan.clips.rejected) md << "- " << r << "\n";
  }
  md << "\n";

  // ---- Tables I/III.
  {
    std::string csv = "config,stage,particles,iterations,evaluations\n";
    md << "## Tables I and III: budgets (particles x iterations per stage)\n\n| config | stages 1-5 | stage 6 "
          "(head) | evaluations per frame |\n|---|---|---|---|\n";
    for (const std::string& cfg : plan.configs) {
      TrackerOptions o;
      for (const PlanJob& j : plan.jobs) {
        if (j.variant.config == cfg) {
          o = j.tracker;
          break;
        }
      }
      o.config = cfg;
      const StageBudgets b = o.Budgets();
      long total = 0;
      for (int s = 0; s < kNumPartitions; ++s) {
        total += b[s].evaluations();
        csv += fmt::format("{},{},{},{},{}\n", cfg, kStageNames[s], b[s].particles, b[s].iterations,
                           b[s].evaluations());
      }
      md << fmt::format("| {} | {} x {} | {} x {} | {} |\n", cfg, b[0].particles, b[0].iterations, b[5].particles,
                        b[5].iterations, total);
    }
    w.File("table3_budgets.csv", csv);
    md << "\n";
  }

  // ---- Tables II and V.
  auto metrics_table = [&](const std::string& id, const std::string& title, const TakeSetting& setting, int runs,
                           const std::vector<PaperMetrics>& paper) {
    std::string csv = std::string("action,clip,tracker,likelihood,") + kCellCsvHeader +
                      ",floor_mean_mm,paper_mmta_pct,paper_mmtp_mm,paper_mean_mm,paper_std_mm\n";
    md << "## " << title << "\n\n";
    for (const std::string& tr : plan.trackers) {
      for (const std::string& lik : liks) {
        md << fmt::format("**{}, {} likelihood** ({} seed(s))\n\n", TrackerLabel(tr), lik, runs);
        md << "| motion | MMTA | MMTP | mu | mu (min-max) | sigma | ms/frame | paper MMTA | paper MMTP | paper mu | "
              "paper sigma |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
        std::vector<Cell> cells;
        for (const std::string& a : actions) {
          const Cell c = agg.Get(a, setting, {tr, "apso", lik, "base"}, runs);
          cells.push_back(c);
          const PaperMetrics* p = FindPaperRow(paper, a);
          const int t = plan.FindTake(a, setting);
          const double floor = t >= 0 ? results.takes[t].floor_mean_mm : kEvalNaN;
          csv += fmt::format("{},{},{},{},{},{},{},{},{},{}\n", a, Csv(plan.clips.Find(a)->file), tr, lik,
                             CellCsvMetrics(c), Num(floor), p ? Num(p->mmta_pct) : "", p ? Num(p->mmtp_mm) : "",
                             p ? Num(p->mean_mm) : "", p ? Num(p->std_mm) : "");
          md << fmt::format("| {} | {} | {}{} | {} | {} | {} | {} | {} | {} | {} | {} |\n", a, Md(c, c.mmta),
                            Md(c, c.mmtp), c.no_match_frames > 0 ? "*" : "", Md(c, c.mu),
                            c.n > 0 ? Num(c.mu_min, 1) + "-" + Num(c.mu_max, 1) : "-", Md(c, c.sigma),
                            Md(c, c.ms, 1), p ? Paper(p->mmta_pct) : "-", p ? Paper(p->mmtp_mm) : "-",
                            p ? Paper(p->mean_mm) : "-", p ? Paper(p->std_mm) : "-");
        }
        const Cell m = Aggregator::Mean(cells);
        const PaperMetrics* p = FindPaperRow(paper, "mean");
        csv += fmt::format("mean,,{},{},{},,{},{},{},{}\n", tr, lik, CellCsvMetrics(m), Num(p->mmta_pct),
                           Num(p->mmtp_mm), Num(p->mean_mm), Num(p->std_mm));
        md << fmt::format("| **mean** | {} | {}{} | {} | | {} | {} | {} | {} | {} | {} |\n\n", Md(m, m.mmta),
                          Md(m, m.mmtp), m.no_match_frames > 0 ? "*" : "", Md(m, m.mu), Md(m, m.sigma),
                          Md(m, m.ms, 1), Paper(p->mmta_pct), Paper(p->mmtp_mm), Paper(p->mean_mm),
                          Paper(p->std_mm));
      }
    }
    w.File(id + ".csv", csv);
  };
  metrics_table("table2", "Table II: base configuration, 25 fps", plan.table2, plan.runs, PaperTable2());
  md << "The paper's mean row averages its five motions (it has no jog); ours averages the actions found, jog "
        "included. The oracle floor (the 45-DOF model fitted to the truth) is in the clips table.\n\n";

  // ---- Table IV.
  {
    const std::string tr =
        std::find(plan.trackers.begin(), plan.trackers.end(), "paper") != plan.trackers.end() ? "paper"
                                                                                               : plan.trackers.front();
    std::string csv = std::string("config,row,tracker,likelihood,") + kCellCsvHeader +
                      ",paper_mmta_pct,paper_mmtp_mm,paper_mean_mm,paper_std_mm\n";
    md << "## Table IV: configurations at the same evaluation count (" << TrackerLabel(tr)
       << "; mean over actions)\n\n";
    for (const std::string& lik : liks) {
      md << fmt::format("**{} likelihood** ({} seed(s))\n\n", lik, plan.runs);
      md << "| config | MMTA | MMTP | mu | sigma | paper MMTA | paper MMTP | paper mu | paper sigma |\n"
            "|---|---|---|---|---|---|---|---|---|\n";
      for (const std::string& cfg : plan.configs) {
        std::vector<Cell> cells;
        for (const std::string& a : actions) {
          const Cell c = agg.Get(a, plan.table2, {tr, "apso", lik, cfg}, plan.runs);
          cells.push_back(c);
          csv += fmt::format("{},{},{},{},{},,,,\n", cfg, a, tr, lik, CellCsvMetrics(c));
        }
        const Cell m = Aggregator::Mean(cells);
        const PaperMetrics* p = FindPaperRow(PaperTable4(), cfg);
        csv += fmt::format("{},mean,{},{},{},{},{},{},{}\n", cfg, tr, lik, CellCsvMetrics(m), Num(p->mmta_pct),
                           Num(p->mmtp_mm), Num(p->mean_mm), Num(p->std_mm));
        md << fmt::format("| {} | {} | {}{} | {} | {} | {} | {} | {} | {} |\n", cfg, Md(m, m.mmta), Md(m, m.mmtp),
                          m.no_match_frames > 0 ? "*" : "", Md(m, m.mu), Md(m, m.sigma), Paper(p->mmta_pct),
                          Paper(p->mmtp_mm), Paper(p->mean_mm), Paper(p->std_mm));
      }
      md << "\n";
    }
    w.File("table4.csv", csv);
  }

  // ---- Table V.
  metrics_table("table5", "Table V: base configuration, 12 fps (P0 doubled)", plan.table5, plan.table5_runs,
                PaperTable5());

  // ---- Table VI.
  {
    std::string csv = "tracker,likelihood,stage,ms_per_frame,paper_s_per_frame\n";
    md << "## Table VI: time per stage per frame (Table II jobs, mean over actions and seeds)\n\n";
    md << "Ours: ms on one core of this machine (C++); the paper: seconds in MATLAB on a 2.67 GHz Core2.\n\n";
    md << "| stage | paper (s) |";
    std::string sep = "|---|---|";
    for (const std::string& tr : plan.trackers) {
      for (const std::string& lik : liks) {
        md << " " << tr << "'s tracker, " << lik << " (ms) |";
        sep += "---|";
      }
    }
    md << "\n" << sep << "\n";
    struct Row {
      std::string name;
      std::vector<int> stages;
      double paper;
    };
    const std::vector<Row> rows = {{"torso", {0}, 0.4},
                                   {"arms", {1, 2}, 0.7},
                                   {"legs", {3, 4}, 0.55},
                                   {"head", {5}, 0.32},
                                   {"refinement", {}, kEvalNaN},
                                   {"whole frame", {}, 0.4 + 0.7 + 0.55 + 0.32}};
    std::map<std::string, std::vector<std::string>> md_cells;
    for (const std::string& tr : plan.trackers) {
      for (const std::string& lik : liks) {
        std::vector<Cell> cells;
        for (const std::string& a : actions) cells.push_back(agg.Get(a, plan.table2, {tr, "apso", lik, "base"}, plan.runs));
        for (const Row& row : rows) {
          std::vector<double> v;
          bool any = false, all = true;
          for (const Cell& c : cells) {
            if (c.status == "missing") continue;
            if (!c.ok()) {
              all = false;
              continue;
            }
            any = true;
            double x = 0;
            if (row.name == "refinement") {
              x = c.refine_ms;
            } else if (row.name == "whole frame") {
              x = c.ms;
            } else {
              for (int s : row.stages) x += c.stage_ms[s];
            }
            v.push_back(x);
          }
          const double value = MeanFinite(v);
          csv += fmt::format("{},{},{},{},{}\n", tr, lik, row.name, any && all ? Num(value, 3) : "nan",
                             Num(row.paper, 2));
          md_cells[row.name].push_back(any && all ? Num(value, 2) : (any ? "failed" : "missing"));
        }
      }
    }
    for (const Row& row : rows) {
      md << "| " << row.name << " | " << (std::isnan(row.paper) ? "-" : Paper(row.paper)) << " |";
      for (const std::string& c : md_cells[row.name]) md << " " << c << " |";
      md << "\n";
    }
    md << "\n";
    w.File("table6.csv", csv);
  }

  // ---- Table VII.
  {
    std::string csv = "action,tracker,likelihood,algorithm," + std::string(kCellCsvHeader) +
                      ",evaluations_per_frame,paper_mean_mm\n";
    md << "## Table VII: apso against the other optimizers (base budget, 25 fps), mean error mu\n\n";
    md << "Every algorithm gets the base configuration's evaluations per frame (last rows). apso, classic-pso, "
          "pagmo-pso and pagmo-cmaes run the six stages; pso, pf, apf, pa and the *-unstaged ones search all 45 "
          "parameters at once (see `swarmcap track --algorithm`). The pagmo peers run " +
              std::to_string(plan.peer_runs) + " seed(s) (`--peer-runs`), the others " + std::to_string(plan.runs) +
              ".\n\n";
    std::map<std::string, std::map<std::string, double>> mean_mu;  // tr/lik -> alg -> mu
    for (const std::string& tr : plan.trackers) {
      for (const std::string& lik : liks) {
        md << fmt::format("**{}, {} likelihood**\n\n", TrackerLabel(tr), lik);
        md << "| motion |";
        std::string sep = "|---|";
        for (const std::string& alg : plan.algorithms) {
          md << " " << alg << " |";
          sep += "---|";
        }
        md << " paper apso | paper PA | paper APF |\n" << sep << "---|---|---|\n";
        std::map<std::string, std::vector<Cell>> by_alg;
        for (const std::string& a : actions) {
          md << "| " << a << " |";
          for (const std::string& alg : plan.algorithms) {
            const Cell c = agg.Get(a, plan.table2, {tr, alg, lik, "base"}, plan.RunsOf(alg));
            by_alg[alg].push_back(c);
            const PaperComparison* p = FindPaperRow(PaperTable7(), a);
            double paper = kEvalNaN;
            if (p && alg == "apso") paper = p->apso_mm;
            if (p && alg == "pa") paper = p->pa_mm;
            if (p && alg == "apf") paper = p->apf_mm;
            csv += fmt::format("{},{},{},{},{},{},{}\n", a, tr, lik, alg, CellCsvMetrics(c), Num(c.evals, 1),
                               std::isnan(paper) ? "" : Num(paper));
            md << " " << Md(c, c.mu) << " |";
          }
          const PaperComparison* p = FindPaperRow(PaperTable7(), a);
          md << (p ? fmt::format(" {} | {} | {} |", Paper(p->apso_mm), Paper(p->pa_mm), Paper(p->apf_mm))
                   : std::string(" - | - | - |"))
             << "\n";
        }
        const PaperComparison* pm = FindPaperRow(PaperTable7(), "mean");
        std::string mean_row = "| **mean** |", ms_row = "| ms/frame |", ev_row = "| evaluations/frame |";
        for (const std::string& alg : plan.algorithms) {
          const Cell m = Aggregator::Mean(by_alg[alg]);
          mean_mu[tr + "/" + lik][alg] = m.ok() ? m.mu : kEvalNaN;
          csv += fmt::format("mean,{},{},{},{},{},{}\n", tr, lik, alg, CellCsvMetrics(m), Num(m.evals, 1),
                             alg == "apso" ? Num(pm->apso_mm) : alg == "pa" ? Num(pm->pa_mm)
                                                              : alg == "apf" ? Num(pm->apf_mm) : "");
          mean_row += " **" + Md(m, m.mu) + "** |";
          ms_row += " " + Md(m, m.ms, 1) + " |";
          ev_row += " " + Md(m, m.evals, 0) + " |";
        }
        md << mean_row << fmt::format(" {} | {} | {} |\n", Paper(pm->apso_mm), Paper(pm->pa_mm), Paper(pm->apf_mm));
        md << ms_row << " | | |\n" << ev_row << " | | |\n\n";
      }
    }
    w.File("table7.csv", csv);
    // The paper's claim: apso < pa < apf (and pf).
    md << "Ordering claimed by the paper: apso < pa < apf, pf (mean error). On our takes:\n\n";
    for (const auto& [key, mus] : mean_mu) {
      std::vector<std::pair<double, std::string>> order;
      for (const auto& [alg, mu] : mus) order.push_back({std::isnan(mu) ? 1e300 : mu, alg});
      std::sort(order.begin(), order.end());
      std::string text;
      for (const auto& [mu, alg] : order) {
        text += (text.empty() ? "" : " < ") + alg + (mu >= 1e300 ? " (no value)" : " " + Num(mu, 1));
      }
      auto get = [&](const std::string& a) {
        auto it = mus.find(a);
        return it == mus.end() ? kEvalNaN : it->second;
      };
      const double apso = get("apso"), pa = get("pa"), apf = get("apf"), pf = get("pf");
      std::string verdict;
      if (std::isnan(apso) || std::isnan(pa) || std::isnan(apf) || std::isnan(pf)) {
        verdict = "not decidable (apso, pa, apf and pf are not all available)";
      } else {
        const bool holds = apso < pa && pa < apf && pa < pf;
        verdict = holds ? "**confirmed**" : "**refuted**";
        if (!holds) {
          std::vector<std::string> why;
          if (!(apso < pa)) why.push_back("apso is not below pa");
          if (!(pa < apf)) why.push_back("pa is not below apf");
          if (!(pa < pf)) why.push_back("pa is not below pf");
          verdict += " (";
          for (size_t i = 0; i < why.size(); ++i) verdict += (i ? "; " : "") + why[i];
          verdict += ")";
        }
      }
      md << "- " << key << ": " << text << " mm: " << verdict << "\n";
    }
    md << "\n";
    // Per-action error curves (Table VII setting, mean over seeds).
    for (const std::string& a : actions) {
      const ClipChoice* clip = plan.clips.Find(a);
      if (!clip || !clip->found) continue;
      std::string fcsv = "tracker,likelihood,algorithm,frame,mean_mm\n";
      for (const std::string& tr : plan.trackers) {
        for (const std::string& lik : liks) {
          for (const std::string& alg : plan.algorithms) {
            const Cell c = agg.Get(a, plan.table2, {tr, alg, lik, "base"}, plan.RunsOf(alg));
            for (size_t f = 0; f < c.frame_mean_mm.size(); ++f) {
              fcsv += fmt::format("{},{},{},{},{}\n", tr, lik, alg, f, Num(c.frame_mean_mm[f], 3));
            }
          }
        }
      }
      w.File("frames_" + a + ".csv", fcsv);
    }
  }

  // ---- Figs 3-5.
  for (const FigureSpec& fig : plan.figures) {
    std::string csv = std::string("value,action,tracker,likelihood,") + kCellCsvHeader + "\n";
    std::string fcsv = "value,action,tracker,likelihood,frame,mean_mm\n";
    md << "## " << fig.title << ": mu per action\n\n";
    for (const std::string& tr : plan.trackers) {
      for (const std::string& lik : liks) {
        md << fmt::format("**{}, {} likelihood** ({} seed(s))\n\n", TrackerLabel(tr), lik, plan.figure_runs);
        md << "| " << fig.variable << " |";
        std::string sep = "|---|";
        for (const std::string& a : actions) {
          md << " " << a << " |";
          sep += "---|";
        }
        md << " mean | MMTA (mean) |\n" << sep << "---|---|\n";
        for (size_t k = 0; k < fig.values.size(); ++k) {
          md << fmt::format("| {:g} |", fig.values[k]);
          std::vector<Cell> cells;
          for (const std::string& a : actions) {
            const Cell c = agg.Get(a, fig.settings[k], {tr, "apso", lik, "base"}, plan.figure_runs);
            cells.push_back(c);
            csv += fmt::format("{:g},{},{},{},{}\n", fig.values[k], a, tr, lik, CellCsvMetrics(c));
            for (size_t f = 0; f < c.frame_mean_mm.size(); ++f) {
              fcsv += fmt::format("{:g},{},{},{},{},{}\n", fig.values[k], a, tr, lik, f, Num(c.frame_mean_mm[f], 3));
            }
            md << " " << Md(c, c.mu) << " |";
          }
          const Cell m = Aggregator::Mean(cells);
          md << " **" << Md(m, m.mu) << "** | " << Md(m, m.mmta) << " |\n";
        }
        md << "\n";
      }
    }
    md << "The paper shows these as per-frame curves only (no numbers to compare); it reads them as \"almost "
          "close together\", i.e. robust to detection quality.\n\n";
    md << "@FIG:" << fig.id << "@\n\n";
    w.File(fig.id + ".csv", csv);
    w.File(fig.id + "_frames.csv", fcsv);
  }
  md << "## Error per frame, per action (Table VII setting)\n\n@FIG:frames@\n\n";

  // ---- Failures.
  if (results.FailedJobs() > 0 || results.FailedTakes() > 0) {
    md << "## Failures\n\n";
    for (size_t i = 0; i < plan.takes.size(); ++i) {
      if (!results.takes[i].ok) {
        md << fmt::format("- take {} {}: {}\n", plan.takes[i].action, plan.takes[i].setting.Key(),
                          results.takes[i].error);
      }
    }
    int shown = 0;
    for (size_t i = 0; i < plan.jobs.size() && shown < 50; ++i) {
      if (results.jobs[i].ok || !results.takes[plan.jobs[i].take].ok) continue;
      const PlanJob& j = plan.jobs[i];
      md << fmt::format("- job {} {} {} seed {}: {}\n", plan.takes[j.take].action, plan.takes[j.take].setting.Key(),
                        j.variant.Key(), j.seed, results.jobs[i].error);
      ++shown;
    }
    md << "\n";
  }
  md << "Files: report.md, experiment.json, takes.csv (every take), runs.csv (every job), table2.csv, "
        "table3_budgets.csv, table4.csv, table5.csv, table6.csv, table7.csv, fig3/4/5.csv (summary) and "
        "fig3/4/5_frames.csv (per frame), frames_<action>.csv, plots/*.png.\n";

  // ---- experiment.json (the folder's marker).
  {
    nlohmann::json j;
    j["format"] = "swarmcap-experiment";
    j["version"] = 1;
    j["experiment"] = "paper";
    j["command"] = opt.command_line;
    j["clips_source"] = plan.clips.source;
    j["frames"] = plan.frames;
    j["frames_12fps"] = plan.frames_12fps;
    j["runs"] = plan.runs;
    j["table5_runs"] = plan.table5_runs;
    j["figure_runs"] = plan.figure_runs;
    j["peer_runs"] = plan.peer_runs;
    j["likelihoods"] = liks;
    j["trackers"] = plan.trackers;
    j["algorithms"] = plan.algorithms;
    j["unavailable"] = plan.unavailable;
    j["budget_fraction"] = opt.budget_fraction;
    j["synth_seed"] = opt.synth_seed;
    j["takes"] = plan.takes.size();
    j["jobs"] = plan.jobs.size();
    j["failed_jobs"] = results.FailedJobs();
    j["failed_takes"] = results.FailedTakes();
    j["workers"] = results.workers;
    j["seconds"] = results.seconds;
    nlohmann::json clips = nlohmann::json::object();
    for (const ClipChoice& c : plan.clips.actions) clips[c.action] = c.found ? nlohmann::json(c.file) : nlohmann::json();
    j["clips"] = clips;
    w.File("experiment.json", j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
  }

  // ---- Plots.
  std::string plots_status, python;
  if (!opt.plots) {
    plots_status = "skipped (plots turned off)";
  } else {
    const std::string script =
        opt.plot_script.empty() ? std::string(SWARMCAP_SOURCE_DIR) + "/scripts/plot_experiments.py" : opt.plot_script;
    std::error_code ec;
    if (!fs::exists(script, ec)) {
      plots_status = "skipped: plot script " + script + " not found (pass --plot-script)";
    } else if ((python = FindPython(opt.python)).empty()) {
      plots_status = "skipped: " +
                     (opt.python.empty() ? std::string("neither /usr/bin/python3 nor python3 on the PATH")
                                         : "`" + opt.python + "`") +
                     " can import matplotlib (install python3-matplotlib, scripts/setup.sh); the CSVs are "
                     "complete and `/usr/bin/python3 scripts/plot_experiments.py DIR` draws them later";
    } else {
      const std::string cmd = ShellQuote(python) + " " + ShellQuote(script) + " " + ShellQuote(dir) + " >" +
                              ShellQuote(dir + "/plots.log") + " 2>&1";
      const int rc = std::system(cmd.c_str());
      std::vector<std::string> pngs;
      if (fs::is_directory(fs::path(dir) / "plots", ec)) {
        for (const auto& e : fs::directory_iterator(fs::path(dir) / "plots", ec)) {
          if (e.path().extension() == ".png") pngs.push_back("plots/" + e.path().filename().string());
        }
      }
      std::sort(pngs.begin(), pngs.end());
      summary.plots = static_cast<int>(pngs.size());
      for (const std::string& p : pngs) summary.files.push_back(p);
      plots_status = rc == 0 ? fmt::format("{} PNG(s) drawn by {} {} (matplotlib)", pngs.size(), python, script)
                             : fmt::format("the plot script failed (exit status {}; see plots.log); {} PNG(s) drawn",
                                           rc, pngs.size());
      if (rc == 0) fs::remove(fs::path(dir) / "plots.log", ec);
    }
  }
  summary.plots_status = plots_status;

  // Fill in the placeholders and write report.md.
  std::string text = md.str();
  auto replace = [&](const std::string& key, const std::string& value) {
    for (size_t pos = text.find(key); pos != std::string::npos; pos = text.find(key, pos + value.size())) {
      text.replace(pos, key.size(), value);
    }
  };
  replace("@PLOTS@", plots_status);
  auto images = [&](const std::string& prefix) {
    std::string s;
    for (const std::string& f : summary.files) {
      if (StartsWith(fs::path(f).filename().string(), prefix)) s += "![" + f + "](" + f + ")\n";
    }
    return s.empty() ? std::string("(no plot: ") + plots_status + ")" : s;
  };
  for (const FigureSpec& fig : plan.figures) replace("@FIG:" + fig.id + "@", images(fig.id + "_"));
  replace("@FIG:frames@", images("frames_"));
  w.File("report.md", text);
  for (const std::string& f : w.files()) summary.files.push_back(f);
  return summary;
}

}  // namespace swarmcap
