// The swarmcap command line, run as a user runs it: exit codes, messages,
// JSON output, and that a failed command leaves no output behind.
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/testing.h"

namespace {
namespace fs = std::filesystem;

struct Result {
  int code = -1;
  std::string out;  // stdout + stderr
};

Result RunCli(const std::string& args, bool merge_stderr = true) {
  std::string cmd = std::string(SWARMCAP_BINARY) + " " + args + (merge_stderr ? " 2>&1" : " 2>/dev/null");
  Result r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::string Tmp(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("swarmcap_cli_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  return p.string();
}

TEST(Cli, HelpOnEveryVerbExitsZero) {
  EXPECT_EQ(RunCli("--help").code, 0);
  for (const char* verb : {"info", "synth", "fit", "eval", "demo", "view"}) {
    const Result r = RunCli(std::string(verb) + " --help");
    EXPECT_EQ(r.code, 0) << verb;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << verb << ": " << r.out;
  }
}

TEST(Cli, UsageErrorsExitTwo) {
  EXPECT_EQ(RunCli("").code, 2);
  EXPECT_EQ(RunCli("nosuchverb").code, 2);
  EXPECT_EQ(RunCli("info --no-such-flag").code, 2);
  EXPECT_EQ(RunCli("synth --out /tmp/x").code, 2);  // --motion is required
  EXPECT_EQ(RunCli("info " + swarmcap::testing::TestData("bvh/simple.bvh") + " --units furlong").code, 2);
}

TEST(Cli, InfoOnTheBuiltinSkeletonMapsAndListsMarkers) {
  const Result r = RunCli("info --json", false);
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::ordered_json::parse(r.out);
  EXPECT_EQ(j["kind"], "motion");
  EXPECT_EQ(j["format"], "builtin");
  EXPECT_TRUE(j["body_model"]["maps"].get<bool>());
  EXPECT_EQ(j["body_model"]["markers_frame0"].size(), 19u);
  // Marker order is the canonical one.
  EXPECT_EQ(j["body_model"]["markers_frame0"].begin().key(), "pelvis");
  const Result text = RunCli("info");
  EXPECT_EQ(text.code, 0);
  EXPECT_NE(text.out.find("body model: maps"), std::string::npos);
}

TEST(Cli, BadInputExitsThreeNamingFileAndLine) {
  const std::string bad = swarmcap::testing::TestData("broken/bvh/non_numeric_value.bvh");
  const Result r = RunCli("info " + bad);
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("non_numeric_value.bvh:"), std::string::npos) << r.out;
  EXPECT_EQ(RunCli("info /nonexistent/file.bvh").code, 3);
  EXPECT_EQ(RunCli("info " + swarmcap::testing::TestData("asf/tiny.amc")).code, 3);  // needs --skeleton
}

TEST(Cli, InfoDescribesCalibrations) {
  for (const char* f : {"calib/cameras.json", "calib/intri.yml", "calib/Calib_pose2sim.toml"}) {
    const Result r = RunCli("info --json " + swarmcap::testing::TestData(f), false);
    ASSERT_EQ(r.code, 0) << f << r.out;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["kind"], "calibration") << f;
    EXPECT_GE(j["cameras"].size(), 1u) << f;
  }
}

// Frame counts and rates of the shared clips (SOURCES.md's table).
TEST(Cli, InfoReportsEverySharedClip) {
  SWARMCAP_REQUIRE_SHARED_MOCAP(mocap);
  const std::map<std::string, std::pair<int, double>> expected = {
      {"cmu_s02_walk_t01.amc", {343, 120}},      {"cmu_s02_walk_t01.bvh", {344, 120}},
      {"cmu_s02_jog_t03.amc", {173, 120}},       {"cmu_s02_jump_t04.amc", {483, 120}},
      {"cmu_s09_run_t01.amc", {148, 120}},       {"cmu_s127_run_t03.amc", {332, 120}},
      {"cmu_s127_runjump_t22.amc", {359, 120}},  {"cmu_s127_stretch-rom_t02.amc", {1760, 120}},
      {"cmu_s16_walk_t11.bvh", {534, 120}},      {"cmu_s141_wave_t16.bvh", {299, 120}},
      {"cmu_s01_jump_t01.bvh", {2752, 120}},     {"cmumrl_s16_jump_t01.bvh", {80, 30}},
      {"accad_female1_skip_A13.bvh", {136, 30}}, {"accad_female1_skip_B26.bvh", {166, 30}},
      {"accad_female1_walk_B03.bvh", {230, 30}}, {"accad_female1_run_C03.bvh", {36, 30}},
      {"accad_female1_run_C05.bvh", {156, 30}},  {"accad_female1_jump_C20.bvh", {121, 30}},
  };
  int seen = 0;
  for (const auto& e : fs::directory_iterator(mocap)) {
    const std::string name = e.path().filename().string();
    const std::string ext = e.path().extension().string();
    if (ext != ".bvh" && ext != ".amc") continue;
    ASSERT_TRUE(expected.count(name)) << "unexpected clip " << name;
    std::string args = "info --json " + e.path().string();
    if (ext == ".amc") args += " --skeleton " + mocap + "/" + name.substr(0, name.find('_', 4)) + ".asf";
    const Result r = RunCli(args, false);
    ASSERT_EQ(r.code, 0) << name << r.out;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["frames"].get<int>(), expected.at(name).first) << name;
    EXPECT_NEAR(j["fps"].get<double>(), expected.at(name).second, 1e-6) << name;
    EXPECT_TRUE(j["body_model"]["maps"].get<bool>()) << name << ": " << j["body_model"].dump();
    ++seen;
  }
  EXPECT_EQ(seen, 18);
  // The QCA calibration: 4 cameras.
  const Result q = RunCli("info --json " + mocap + "/calib_pose2sim_4cam_qualisys.qca.txt", false);
  ASSERT_EQ(q.code, 0) << q.out;
  EXPECT_EQ(nlohmann::json::parse(q.out)["cameras"].size(), 4u);
}

TEST(Cli, SynthFitEvalPipeline) {
  const std::string take = Tmp("take"), fit = Tmp("fit");
  Result r = RunCli("synth --motion builtin:walk --duration-s 1 --seed 3 --out " + take);
  ASSERT_EQ(r.code, 0) << r.out;
  for (const char* f : {"take.json", "cameras.json", "detections.csv", "truth.csv", "subject.bvh"}) {
    EXPECT_TRUE(fs::exists(take + "/" + f)) << f;
  }
  r = RunCli("fit --take " + take + " --out " + fit);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("oracle floor"), std::string::npos);
  r = RunCli("eval --json --truth " + take + "/truth.csv --estimate " + fit + "/markers.csv", false);
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* key : {"frames", "markers", "mean_mm", "std_mm", "mmta_pct", "mmtp_mm", "pooled",
                          "per_marker_mean_mm"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["frames"].get<int>(), 25);
  EXPECT_LT(j["mean_mm"].get<double>(), 5.0);
  // Per-frame CSV.
  const std::string per_frame = Tmp("per_frame.csv");
  EXPECT_EQ(RunCli("eval --truth " + take + "/truth.csv --estimate " + fit + "/markers.csv --per-frame " + per_frame).code, 0);
  EXPECT_TRUE(fs::exists(per_frame));
  fs::remove_all(take);
  fs::remove_all(fit);
  fs::remove(per_frame);
}

TEST(Cli, FailedSynthLeavesNoOutput) {
  const std::string take = Tmp("never");
  // A bad clip: exit 3, and neither the folder nor a staging folder exists.
  Result r = RunCli("synth --motion " + swarmcap::testing::TestData("broken/bvh/nan_value.bvh") + " --out " + take);
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_FALSE(fs::exists(take));
  r = RunCli("synth --motion builtin:walk --detection-rate 2 --out " + take);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_FALSE(fs::exists(take));
  for (const auto& e : fs::directory_iterator(fs::temp_directory_path())) {
    EXPECT_EQ(e.path().filename().string().find(fs::path(take).filename().string() + ".partial"), std::string::npos);
  }
}

TEST(Cli, EvalRejectsMissingFramesUnlessAllowed) {
  const std::string take = Tmp("take2"), take_short = Tmp("take_short");
  ASSERT_EQ(RunCli("synth --motion builtin:wave --duration-s 0.8 --out " + take).code, 0);
  ASSERT_EQ(RunCli("synth --motion builtin:wave --duration-s 0.8 --frames 0:10 --out " + take_short).code, 0);
  const std::string args = "eval --truth " + take + "/truth.csv --estimate " + take_short + "/truth.csv";
  const Result r = RunCli(args);
  EXPECT_EQ(r.code, 3) << r.out;
  const Result ok = RunCli(args + " --allow-missing --json", false);
  ASSERT_EQ(ok.code, 0) << ok.out;
  const auto j = nlohmann::json::parse(ok.out);
  EXPECT_EQ(j["frames"].get<int>(), 10);
  EXPECT_NEAR(j["mean_mm"].get<double>(), 0.0, 1e-6);
  fs::remove_all(take);
  fs::remove_all(take_short);
}

TEST(Cli, DemoRunsEndToEnd) {
  const std::string out = Tmp("demo");
  const Result r = RunCli("demo --out " + out);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("oracle floor"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(out + "/take/take.json"));
  EXPECT_TRUE(fs::exists(out + "/fit/summary.json"));
  fs::remove_all(out);
}

TEST(Cli, ViewWritesOnePageOrSaysHowToGetTheViewer) {
  const std::string take = Tmp("view_take"), out = Tmp("view_out");
  ASSERT_EQ(RunCli("synth --motion builtin:walk --frames 0:3 --out " + take).code, 0);
  Result r = RunCli("view --take " + take + " --out " + out);
  if (r.code == 2) {  // a build without the viewer
    EXPECT_NE(r.out.find("-DSWARMCAP_WITH_VIEWER=ON"), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(out));
    return;
  }
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream page(out + "/index.html");
  std::string text((std::istreambuf_iterator<char>(page)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("<meta name=\"generator\" content=\"swarmcap view\">"), std::string::npos);
  EXPECT_EQ(RunCli("view --take " + take + " --out " + out).code, 0);  // its own folder: replaced
  // A missing estimate is a bad input naming the file; a foreign folder is refused.
  r = RunCli("view --take " + take + " --estimate " + Tmp("no_estimate") + " --out " + out);
  EXPECT_EQ(r.code, 3);
  EXPECT_NE(r.out.find("markers.csv"), std::string::npos) << r.out;
  r = RunCli("view --take " + take + " --out " + take);
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_FALSE(fs::exists(take + "/index.html"));
  EXPECT_EQ(RunCli("view --out " + out).code, 2);  // --take is required
}

}  // namespace
