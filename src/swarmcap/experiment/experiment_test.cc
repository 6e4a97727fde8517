#include "swarmcap/experiment/experiment.h"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "swarmcap/experiment/clips.h"
#include "swarmcap/experiment/paper_numbers.h"
#include "swarmcap/optim/optimizer.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap {
namespace {
namespace fs = std::filesystem;

// A fresh empty folder under the system temp folder, removed at the end.
class TempDir {
 public:
  TempDir() {
    static int counter = 0;
    path_ = (fs::temp_directory_path() /
             ("swarmcap_experiment_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++)))
                .string();
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }
  void Touch(const std::string& name) const { std::ofstream(path_ + "/" + name) << "x\n"; }

 private:
  std::string path_;
};

TEST(PaperActionName, MapsAliasesAndRejectsOthers) {
  EXPECT_EQ(PaperActionName("run"), "jog");
  EXPECT_EQ(PaperActionName("runjump"), "jump");
  EXPECT_EQ(PaperActionName("stretch-rom"), "stretch");
  EXPECT_EQ(PaperActionName("walk"), "walk");
  EXPECT_EQ(PaperActionName("Jog"), "jog");
  EXPECT_EQ(PaperActionName("dance"), "");
  EXPECT_EQ(PaperActionName(""), "");
}

TEST(ParseClipName, NeedsFourFieldsAndAClipExtension) {
  ClipName n;
  ASSERT_TRUE(ParseClipName("cmu_s127_stretch-rom_t02.amc", &n));
  EXPECT_EQ(n.source, "cmu");
  EXPECT_EQ(n.subject, "s127");
  EXPECT_EQ(n.action, "stretch-rom");
  EXPECT_EQ(n.take, "t02");
  EXPECT_EQ(n.ext, "amc");
  ASSERT_TRUE(ParseClipName("accad_female1_walk_B03.BVH", &n));
  EXPECT_EQ(n.ext, "bvh");
  EXPECT_FALSE(ParseClipName("cmu_s02.asf", &n));
  EXPECT_FALSE(ParseClipName("cmu_s02_walk.bvh", &n));
  EXPECT_FALSE(ParseClipName("cmu_s02_walk_t01_x.bvh", &n));
  EXPECT_FALSE(ParseClipName("cmu__walk_t01.bvh", &n));
  EXPECT_FALSE(ParseClipName("cmu_s02_walk_t01.c3d", &n));
}

TEST(DiscoverClips, OnePerActionFirstInSortedOrderAliasesAndMissing) {
  TempDir d;
  d.Touch("zz_s1_walk_t01.bvh");
  d.Touch("aa_s1_walk_t02.bvh");
  d.Touch("cmu_s09_run_t01.amc");
  d.Touch("cmu_s09.asf");
  d.Touch("cmu_s127_runjump_t22.amc");
  d.Touch("cmu_s127.asf");
  d.Touch("cmu_s127_stretch-rom_t02.amc");
  d.Touch("cmu_s5_dance_t01.bvh");
  d.Touch("notaclip.bvh");
  d.Touch("SOURCES.md");
  const ClipDiscovery c = DiscoverClips(d.path());
  ASSERT_EQ(c.actions.size(), 6u);
  EXPECT_EQ(c.NumFound(), 4);
  const ClipChoice* walk = c.Find("walk");
  ASSERT_TRUE(walk && walk->found);
  EXPECT_EQ(walk->file, "aa_s1_walk_t02.bvh");
  EXPECT_EQ(walk->candidates.size(), 2u);
  EXPECT_TRUE(walk->skeleton_path.empty());
  const ClipChoice* jog = c.Find("jog");
  ASSERT_TRUE(jog && jog->found);
  EXPECT_EQ(jog->file, "cmu_s09_run_t01.amc");
  EXPECT_EQ(fs::path(jog->skeleton_path).filename(), "cmu_s09.asf");
  EXPECT_EQ(fs::path(jog->motion).filename(), "cmu_s09_run_t01.amc");
  EXPECT_EQ(c.Find("jump")->file, "cmu_s127_runjump_t22.amc");
  EXPECT_EQ(c.Find("stretch")->file, "cmu_s127_stretch-rom_t02.amc");
  for (const char* missing : {"wave", "skip"}) {
    const ClipChoice* m = c.Find(missing);
    ASSERT_TRUE(m);
    EXPECT_FALSE(m->found) << missing;
    EXPECT_FALSE(m->note.empty());
  }
  // The dance and the badly named file are listed, the notes are not.
  ASSERT_EQ(c.rejected.size(), 2u);
  EXPECT_NE(c.rejected[0].find("cmu_s5_dance_t01.bvh"), std::string::npos);
  EXPECT_NE(c.rejected[1].find("notaclip.bvh"), std::string::npos);
}

TEST(DiscoverClips, AmcWithoutItsAsfIsRejectedAndTheNextCandidateUsed) {
  TempDir d;
  d.Touch("aaa_s1_jump_t01.amc");  // no aaa_s1.asf
  d.Touch("bbb_s2_jump_t01.bvh");
  d.Touch("ccc_s3_wave_t01.amc");  // no ccc_s3.asf, no other wave
  d.Touch("ccc_s4.asf");
  const ClipDiscovery c = DiscoverClips(d.path());
  EXPECT_EQ(c.Find("jump")->file, "bbb_s2_jump_t01.bvh");
  EXPECT_FALSE(c.Find("wave")->found);
  ASSERT_EQ(c.rejected.size(), 2u);
  EXPECT_NE(c.rejected[0].find("aaa_s1.asf"), std::string::npos);
  EXPECT_NE(c.rejected[1].find("ccc_s3.asf"), std::string::npos);
}

TEST(DiscoverClips, MissingFolderIsAnInputErrorNamingIt) {
  const std::string dir = "/nonexistent/swarmcap_mocap_dir";
  try {
    DiscoverClips(dir);
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(dir), std::string::npos);
  }
  ExperimentOptions o;
  o.mocap_dir = dir;
  EXPECT_THROW(MakePaperPlan(o), InputError);
}

TEST(ExperimentOptions, BadValuesAreUsageErrors) {
  auto bad = [](auto change) {
    ExperimentOptions o;
    o.builtin = true;
    change(o);
    return o;
  };
  EXPECT_THROW(MakePaperPlan(bad([](ExperimentOptions& o) { o.runs = 0; })), UsageError);
  EXPECT_THROW(MakePaperPlan(bad([](ExperimentOptions& o) { o.likelihoods = {"gaussian"}; })), UsageError);
  EXPECT_THROW(MakePaperPlan(bad([](ExperimentOptions& o) { o.likelihoods = {}; })), UsageError);
  EXPECT_THROW(MakePaperPlan(bad([](ExperimentOptions& o) { o.trackers = {"mine"}; })), UsageError);
  EXPECT_THROW(MakePaperPlan(bad([](ExperimentOptions& o) { o.frames = 1; })), UsageError);
  EXPECT_THROW(MakePaperPlan(bad([](ExperimentOptions& o) { o.jobs = -1; })), UsageError);
  EXPECT_THROW(MakePaperPlan(bad([](ExperimentOptions& o) { o.actions = {"dance"}; })), UsageError);
  EXPECT_THROW(MakePaperPlan(bad([](ExperimentOptions& o) {
                 o.algorithms = {"simulated-annealing"};
                 o.algorithms_strict = true;
               })),
               UsageError);
  ExperimentOptions no_source;
  EXPECT_THROW(MakePaperPlan(no_source), UsageError);
  // Not strict: an unknown algorithm is reported, not run.
  const ExperimentPlan p = MakePaperPlan(bad([](ExperimentOptions& o) { o.algorithms = {"simulated-annealing"}; }));
  ASSERT_EQ(p.unavailable.size(), 1u);
  EXPECT_EQ(p.algorithms, std::vector<std::string>{"apso"});
}

TEST(MakePaperPlan, SharesJobsBetweenTablesAndCoversEverySetting) {
  ExperimentOptions o;
  o.builtin = true;
  o.runs = 3;
  o.figure_runs = 2;
  o.actions = {"walk"};
  o.algorithms = {"pf"};
  const ExperimentPlan p = MakePaperPlan(o);
  EXPECT_EQ(p.clips.NumFound(), 1);
  // Takes: Table II (= Fig 3's DR 1), 12 fps, DR .9/.8/.7/.6, FP 0/20/40 at
  // noise 20, noise 0/40 at FP 20 (FP 20 with noise 20 is Fig 4's).
  EXPECT_EQ(p.takes.size(), 1u + 1u + 4u + 3u + 2u);
  const int t2 = p.FindTake("walk", p.table2);
  ASSERT_GE(t2, 0);
  EXPECT_TRUE(p.takes[t2].floor);
  EXPECT_EQ(p.takes[t2].synth.frame_end, 100);
  EXPECT_EQ(p.takes[p.FindTake("walk", p.table5)].synth.frame_end, 48);
  // Jobs: per likelihood (2): II/VII 2 trackers x 2 algorithms x 3 runs = 12;
  // IV 3 more configs x 3 runs = 9; V 2 x 3 = 6; figs 9 other settings x 2
  // trackers x 2 runs = 36 (DR 1 shares Table II's first two seeds).
  EXPECT_EQ(p.jobs.size(), 2u * (12 + 9 + 6 + 36));
  // The paper's tracker is the paper's, swarmcap's is the default.
  const PlanJob& paper = p.jobs[p.FindJob(t2, {"paper", "apso", "epipolar", "base"}, 2)];
  EXPECT_EQ(paper.tracker.prediction, "zero-velocity");
  EXPECT_FALSE(paper.tracker.refine);
  EXPECT_EQ(paper.tracker.seed, 2u);
  EXPECT_EQ(paper.tracker.likelihood.type, "epipolar");
  const PlanJob& ours = p.jobs[p.FindJob(t2, {"swarmcap", "pf", "robust", "base"}, 1)];
  EXPECT_TRUE(ours.tracker.refine);
  EXPECT_EQ(ours.tracker.algorithm, "pf");
  EXPECT_EQ(ours.tracker.threads, 1);
  EXPECT_LT(p.FindJob(t2, {"swarmcap", "apso", "robust", "config1"}, 1), 0);  // Table IV: paper's only
  // The pagmo peers run peer_runs seeds (in a build with pagmo2; without,
  // they are reported as unavailable and not run).
  o.algorithms = {"pf", "pagmo-pso"};
  o.peer_runs = 2;
  const ExperimentPlan with_peer = MakePaperPlan(o);
  EXPECT_EQ(with_peer.RunsOf("pagmo-pso"), 2);
  EXPECT_EQ(with_peer.RunsOf("pf"), 3);
  if (HavePagmo()) {
    EXPECT_GE(with_peer.FindJob(t2, {"paper", "pagmo-pso", "robust", "base"}, 2), 0);
    EXPECT_LT(with_peer.FindJob(t2, {"paper", "pagmo-pso", "robust", "base"}, 3), 0);
    EXPECT_EQ(with_peer.jobs.size(), p.jobs.size() + 2u * 2u * 2u);  // likelihoods x trackers x 2 seeds
  } else {
    ASSERT_EQ(with_peer.unavailable.size(), 1u);
    EXPECT_NE(with_peer.unavailable[0].find("SWARMCAP_WITH_PAGMO"), std::string::npos);
    EXPECT_EQ(with_peer.jobs.size(), p.jobs.size());
  }
  o.algorithms = {"pf"};
  // Quick: one run, ten frames.
  o.quick = true;
  const ExperimentPlan q = MakePaperPlan(o);
  EXPECT_EQ(q.runs, 1);
  EXPECT_EQ(q.takes[q.FindTake("walk", q.table2)].synth.frame_end, 10);
}

// Reads a CSV into rows of column -> value.
std::vector<std::map<std::string, std::string>> ReadCsv(const std::string& path) {
  const std::vector<std::string> lines = SplitLines(ReadFileToString(path));
  std::vector<std::map<std::string, std::string>> rows;
  EXPECT_FALSE(lines.empty()) << path;
  if (lines.empty()) return rows;
  std::vector<std::string> header;
  for (std::string_view h : SplitDelimited(lines[0], ',')) header.emplace_back(h);
  for (size_t i = 1; i < lines.size(); ++i) {
    if (lines[i].empty()) continue;
    const std::vector<std::string_view> f = SplitDelimited(lines[i], ',');
    EXPECT_EQ(f.size(), header.size()) << path << " line " << i + 1 << ": " << lines[i];
    std::map<std::string, std::string> row;
    for (size_t k = 0; k < header.size() && k < f.size(); ++k) row[header[k]] = std::string(f[k]);
    rows.push_back(std::move(row));
  }
  return rows;
}

bool IsNumber(const std::string& s) {
  if (s.empty() || s == "nan") return false;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  return end && *end == '\0' && std::isfinite(v);
}

TEST(RunPaperExperiment, TinyBuiltinRunFillsEveryCell) {
  TempDir d;
  ExperimentOptions o;
  o.builtin = true;
  o.actions = {"walk", "wave"};
  o.runs = 2;
  o.figure_runs = 1;
  o.frames = 3;
  o.jobs = 2;
  o.algorithms = {"pso"};
  o.algorithms_strict = true;
  o.budget_fraction = 0.05;
  o.plots = false;
  o.command_line = "test";
  const std::string out = d.path() + "/exp";
  const ExperimentRun run = RunPaperExperiment(o, out);
  EXPECT_EQ(run.results.FailedTakes(), 0);
  EXPECT_EQ(run.results.FailedJobs(), 0);
  for (size_t i = 0; i < run.results.jobs.size(); ++i) {
    EXPECT_TRUE(run.results.jobs[i].ok) << run.results.jobs[i].error;
  }
  // Nothing staged is left beside the output.
  for (const auto& e : fs::directory_iterator(d.path())) EXPECT_EQ(e.path().filename(), "exp");

  const std::set<std::string> found = {"walk", "wave"};
  auto check_metrics = [&](const std::string& file, const std::vector<std::string>& columns, size_t expected_rows,
                           const std::string& row_key) {
    SCOPED_TRACE(file);
    const auto rows = ReadCsv(out + "/" + file);
    EXPECT_EQ(rows.size(), expected_rows);
    for (const auto& r : rows) {
      const std::string key = r.at(row_key);
      if (key == "mean" || found.count(key)) {
        EXPECT_EQ(r.at("status"), "ok") << key;
        for (const std::string& c : columns) EXPECT_TRUE(IsNumber(r.at(c))) << key << " " << c << "=" << r.at(c);
      } else {
        EXPECT_EQ(r.at("status"), "missing") << key;
      }
    }
  };
  const std::vector<std::string> metrics = {"mmta_pct", "mmtp_mm", "mean_mm", "std_mm", "ms_per_frame"};
  // 2 trackers x 2 likelihoods x (6 actions + mean).
  check_metrics("table2.csv", metrics, 2 * 2 * 7, "action");
  check_metrics("table5.csv", metrics, 2 * 2 * 7, "action");
  // 4 configs x 2 likelihoods x (6 actions + mean), the paper's tracker.
  check_metrics("table4.csv", metrics, 4 * 2 * 7, "row");
  // 2 algorithms x 2 trackers x 2 likelihoods x (6 + mean).
  check_metrics("table7.csv", {"mean_mm", "mmta_pct", "ms_per_frame", "evaluations_per_frame"}, 2 * 2 * 2 * 7,
                "action");
  // Figures: values x 6 actions x 2 trackers x 2 likelihoods.
  check_metrics("fig3.csv", {"mean_mm", "mmta_pct"}, 5 * 6 * 4, "action");
  check_metrics("fig4.csv", {"mean_mm", "mmta_pct"}, 3 * 6 * 4, "action");
  check_metrics("fig5.csv", {"mean_mm", "mmta_pct"}, 3 * 6 * 4, "action");
  {
    const auto rows = ReadCsv(out + "/table6.csv");
    EXPECT_EQ(rows.size(), 2u * 2u * 6u);
    for (const auto& r : rows) {
      if (r.at("tracker") == "paper" && r.at("stage") == "refinement") continue;  // no refinement: 0
      EXPECT_TRUE(IsNumber(r.at("ms_per_frame"))) << r.at("tracker") << " " << r.at("stage");
      if (r.at("stage") != "refinement") {
        EXPECT_GT(std::stod(r.at("ms_per_frame")), 0.0);
      }
    }
  }
  // Paper numbers sit beside ours.
  {
    const auto rows = ReadCsv(out + "/table2.csv");
    for (const auto& r : rows) {
      if (r.at("action") == "walk") {
        EXPECT_EQ(r.at("paper_mean_mm"), "3.38");
      }
      if (r.at("action") == "mean") {
        EXPECT_EQ(r.at("paper_mmta_pct"), "97.39");
      }
    }
  }
  // Per-frame curves: every frame of every cell of the found actions.
  for (const std::string fig : {"fig3", "fig4", "fig5"}) {
    const auto rows = ReadCsv(out + "/" + fig + "_frames.csv");
    const size_t values = fig == "fig3" ? 5 : 3;
    EXPECT_EQ(rows.size(), values * 2 * 4 * 3) << fig;
    for (const auto& r : rows) EXPECT_TRUE(IsNumber(r.at("mean_mm"))) << fig;
  }
  for (const std::string a : {"walk", "wave"}) {
    const auto rows = ReadCsv(out + "/frames_" + a + ".csv");
    EXPECT_EQ(rows.size(), 2u * 2u * 2u * 3u) << a;
  }
  EXPECT_FALSE(fs::exists(out + "/frames_jog.csv"));
  const std::string report = ReadFileToString(out + "/report.md");
  EXPECT_NE(report.find("Command: `test`"), std::string::npos);
  EXPECT_NE(report.find("| jog | missing |"), std::string::npos);
  EXPECT_NE(report.find("Table VII"), std::string::npos);
  EXPECT_NE(report.find("plots turned off"), std::string::npos);
  EXPECT_EQ(report.find("@"), std::string::npos);  // every placeholder filled
  EXPECT_TRUE(fs::exists(out + "/experiment.json"));

  // Running again (a smaller plan) replaces our own folder; a foreign
  // folder is refused before any work.
  o.actions = {"walk"};
  o.likelihoods = {"robust"};
  o.trackers = {"paper"};
  o.algorithms = {};
  o.runs = 1;
  RunPaperExperiment(o, out);
  EXPECT_EQ(ReadCsv(out + "/table2.csv").size(), 7u);
  const std::string foreign = d.path() + "/foreign";
  fs::create_directories(foreign);
  std::ofstream(foreign + "/keep.txt") << "mine\n";
  EXPECT_THROW(RunPaperExperiment(o, foreign), UsageError);
  EXPECT_TRUE(fs::exists(foreign + "/keep.txt"));
}

TEST(RunPlan, ResultsDependOnTheSeedsNotOnTheWorkers) {
  ExperimentOptions o;
  o.builtin = true;
  o.actions = {"jump"};
  o.runs = 1;
  o.frames = 3;
  o.algorithms = {};
  o.trackers = {"paper"};
  o.likelihoods = {"robust"};
  o.budget_fraction = 0.05;
  o.jobs = 1;
  const ExperimentPlan p1 = MakePaperPlan(o);
  o.jobs = 3;
  const ExperimentPlan p3 = MakePaperPlan(o);
  const ExperimentResults r1 = RunPlan(p1), r3 = RunPlan(p3);
  ASSERT_EQ(r1.jobs.size(), r3.jobs.size());
  for (size_t i = 0; i < r1.jobs.size(); ++i) {
    ASSERT_TRUE(r1.jobs[i].ok) << r1.jobs[i].error;
    EXPECT_EQ(r1.jobs[i].frame_mean_mm, r3.jobs[i].frame_mean_mm) << i;
  }
}

TEST(PaperNumbers, TablesAsPrinted) {
  EXPECT_EQ(PaperTable2().size(), 6u);
  EXPECT_DOUBLE_EQ(FindPaperRow(PaperTable2(), "jump")->mean_mm, 19.90);
  EXPECT_TRUE(std::isnan(FindPaperRow(PaperTable4(), "config1")->mmtp_mm));
  EXPECT_DOUBLE_EQ(FindPaperRow(PaperTable5(), "mean")->mmta_pct, 88.85);
  EXPECT_DOUBLE_EQ(FindPaperRow(PaperTable7(), "mean")->apf_mm, 131.95);
  EXPECT_EQ(FindPaperRow(PaperTable7(), "jog"), nullptr);
  EXPECT_EQ(PaperTable6().size(), 4u);
}

}  // namespace
}  // namespace swarmcap
