// The swarmcap command line, run as a user runs it: exit codes, messages,
// JSON output, and that a failed command leaves no output behind.
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/cli_testing.h"
#include "tests/testing.h"

namespace {
namespace fs = std::filesystem;

using Result = swarmcap::testing::CliResult;
using swarmcap::testing::RunCli;

std::string Tmp(const std::string& name) { return swarmcap::testing::FreshTempPath("swarmcap_cli_", name); }

Result RunCliStderr(const std::string& args) {  // stdout dropped, stderr kept
  return swarmcap::testing::RunShell(std::string(SWARMCAP_BINARY) + " " + args + " 2>&1 >/dev/null");
}

void Put(const std::string& path, const std::string& text) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

std::string Get(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

bool Has(const Result& r, const std::string& what) { return r.out.find(what) != std::string::npos; }

// No byte a terminal would act on (control characters but newline, or
// bytes outside ASCII: every message swarmcap prints here is ASCII).
bool PrintableAscii(const std::string& s) {
  for (unsigned char c : s) {
    if ((c < 0x20 && c != '\n') || c >= 0x7f) return false;
  }
  return true;
}

// A short take (5 frames) synthesised once for the tests below.
const std::string& ShortTake() {
  static const std::string take = [] {
    const std::string t = Tmp("short_take");
    const Result r = RunCli("synth --motion builtin:walk --duration-s 0.2 --seed 2 --out " + t);
    EXPECT_EQ(r.code, 0) << r.out;
    std::atexit([] { fs::remove_all(Tmp("short_take")); });  // each test runs in its own process
    return t;
  }();
  return take;
}

// A copy of ShortTake() to modify.
std::string CopyOfShortTake(const std::string& name) {
  const std::string t = Tmp(name);
  fs::copy(ShortTake(), t, fs::copy_options::recursive);
  return t;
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
  // An AMC finds its ASF beside it; alone in its folder it needs --skeleton.
  EXPECT_EQ(RunCli("info " + swarmcap::testing::TestData("asf/tiny.amc")).code, 0);
  const std::string alone = Tmp("amc_alone");
  fs::create_directories(alone);
  fs::copy_file(swarmcap::testing::TestData("asf/tiny.amc"), alone + "/tiny.amc");
  const Result amc = RunCli("info " + alone + "/tiny.amc");
  EXPECT_EQ(amc.code, 3) << amc.out;
  EXPECT_NE(amc.out.find("--skeleton"), std::string::npos) << amc.out;
  fs::remove_all(alone);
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

std::string ReadAll(const std::string& path) {
  FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return "";
  std::string s;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), f)) > 0) s.append(buf.data(), n);
  std::fclose(f);
  return s;
}

TEST(Cli, TrackSmoothParsesItsModes) {
  const std::string take = Tmp("smooth_take"), out = Tmp("smooth_out");
  ASSERT_EQ(RunCli("synth --motion builtin:walk --duration-s 0.4 --noise-mm 10 --seed 2 --out " + take).code, 0);
  const std::string track = "track --quiet --take " + take + " --particles 10 --iterations 3 --out ";
  // Bad values: usage errors, before any work, and no output folder.
  for (const char* bad : {"lag:0", "lag:", "lag:-1", "lag:x", "on", "lag"}) {
    const Result r = RunCli(track + out + " --smooth " + bad);
    EXPECT_EQ(r.code, 2) << bad << ": " << r.out;
    EXPECT_NE(r.out.find("--smooth"), std::string::npos) << bad << ": " << r.out;
    EXPECT_FALSE(fs::exists(out)) << bad;
  }
  // The default is offline; the summary records the mode and the solve.
  Result r = RunCli(track + out + " --json", false);
  ASSERT_EQ(r.code, 0) << r.out;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["smooth"]["mode"], "offline");
  EXPECT_EQ(j["smooth"]["solves"].get<int>(), 1);
  EXPECT_LE(j["smooth"]["cost_after"].get<double>(), j["smooth"]["cost_before"].get<double>());
  // Any thread count: the same poses.
  const std::string poses = ReadAll(out + "/poses.csv");
  EXPECT_FALSE(poses.empty());
  ASSERT_EQ(RunCli(track + out + " --threads 2").code, 0);
  EXPECT_EQ(ReadAll(out + "/poses.csv"), poses);
  r = RunCli(track + out + " --json --smooth lag:3", false);
  ASSERT_EQ(r.code, 0) << r.out;
  j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["smooth"]["mode"], "lag:3");
  EXPECT_EQ(j["smooth"]["lag_frames"].get<int>(), 3);
  EXPECT_EQ(j["smooth"]["solves"].get<int>(), 10);
  // off: the tracker's poses; --paper: off unless --smooth is given.
  for (const char* args : {" --smooth off", " --paper"}) {
    r = RunCli(track + out + " --json" + args, false);
    ASSERT_EQ(r.code, 0) << args << ": " << r.out;
    j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["smooth"]["mode"], "off") << args;
    EXPECT_EQ(j["smooth"]["solves"].get<int>(), 0) << args;
  }
  r = RunCli(track + out + " --json --paper --smooth offline", false);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(nlohmann::json::parse(r.out)["smooth"]["mode"], "offline");
  fs::remove_all(take);
  fs::remove_all(out);
}

TEST(Cli, FitFromDetectionsAndTrackStrictExitsFourOnLostFrames) {
  const std::string take = Tmp("take_lost"), fit = Tmp("fit_det"), out = Tmp("track_lost");
  ASSERT_EQ(RunCli("synth --motion builtin:walk --duration-s 0.6 --noise-mm 5 --out " + take).code, 0);
  ASSERT_TRUE(fs::exists(take + "/detection_labels.csv"));
  Result r = RunCli("fit --from-detections --take " + take + " --out " + fit);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("detection floor"), std::string::npos) << r.out;
  // Drop every detection of frames 5-7 (and their labels no longer match: fit refuses them).
  std::ifstream in(take + "/detections.csv");
  std::string line, kept;
  std::getline(in, line);
  kept = line + "\n";
  while (std::getline(in, line)) {
    const int frame = std::stoi(line.substr(0, line.find(',')));
    if (frame < 5 || frame > 7) kept += line + "\n";
  }
  in.close();
  std::ofstream(take + "/detections.csv") << kept;
  EXPECT_EQ(RunCli("fit --from-detections --take " + take + " --out " + fit).code, 3);
  const std::string args = "track --quiet --particles 10 --iterations 3 --head-particles 5 --head-iterations 3 --take " +
                           take + " --out " + out;
  r = RunCli(args);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("warning: "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("lost (frames 5-"), std::string::npos) << r.out;
  r = RunCli(args + " --strict");
  EXPECT_EQ(r.code, 4) << r.out;
  EXPECT_TRUE(fs::exists(out + "/summary.json"));
  fs::remove_all(take);
  fs::remove_all(fit);
  fs::remove_all(out);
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

// ---------------------------------------------------------------- outputs (issue 12)

TEST(CliOutputs, TrackRefusesAFolderWithUserFilesAndForceKeepsThem) {
  const std::string out = Tmp("user_out");
  Put(out + "/summary.json", "{\"old\": true}");
  Put(out + "/NOTES.txt", "my notes");
  Put(out + "/figures/fig1.png", "png");
  const std::string args = "track --take " + ShortTake() + " --out " + out + " --quiet";
  Result r = RunCli(args);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_TRUE(Has(r, out)) << r.out;
  EXPECT_TRUE(Has(r, "--force")) << r.out;
  EXPECT_EQ(Get(out + "/summary.json"), "{\"old\": true}");
  r = RunCli(args + " --force");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(Get(out + "/NOTES.txt"), "my notes");
  EXPECT_EQ(Get(out + "/figures/fig1.png"), "png");
  EXPECT_TRUE(Has(Result{0, Get(out + "/summary.json")}, "\"algorithm\""));
  EXPECT_TRUE(fs::exists(out + "/motion.bvh"));
  EXPECT_TRUE(fs::exists(out + "/.swarmcap.json"));
  // Now a track folder: the next track needs no --force, and keeps them too.
  r = RunCli(args);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(Get(out + "/NOTES.txt"), "my notes");
  fs::remove_all(out);
}

TEST(CliOutputs, SynthAgainIntoItsTakeKeepsTheUsersVideos) {
  const std::string take = Tmp("take_videos");
  ASSERT_EQ(RunCli("synth --motion builtin:wave --duration-s 0.2 --out " + take).code, 0);
  Put(take + "/videos/cam00.mp4", "video");
  const Result r = RunCli("synth --motion builtin:wave --duration-s 0.2 --seed 5 --out " + take);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(Get(take + "/videos/cam00.mp4"), "video");
  fs::remove_all(take);
}

TEST(CliOutputs, FitRefusesATrackFolderAndNeverDeletesItsMotion) {
  const std::string out = Tmp("track_then_fit");
  ASSERT_EQ(RunCli("track --quiet --take " + ShortTake() + " --out " + out).code, 0);
  Result r = RunCli("fit --take " + ShortTake() + " --out " + out);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_TRUE(Has(r, "written by swarmcap track")) << r.out;
  r = RunCli("fit --take " + ShortTake() + " --out " + out + " --force");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(fs::exists(out + "/motion.bvh"));  // not fit's file: kept
  fs::remove_all(out);
}

TEST(CliOutputs, AnOutputInsideOrEqualToAnInputIsRefused) {
  const std::string take = CopyOfShortTake("self_take");
  const std::string before = Get(take + "/detections.csv");
  Result r = RunCli("synth --motion " + take + "/subject.bvh --out " + take);
  EXPECT_EQ(r.code, 2) << r.out;
  r = RunCli("synth --motion " + take + "/subject.bvh --out " + take + " --force");
  EXPECT_EQ(r.code, 2) << r.out;
  r = RunCli("track --take " + take + " --out " + take + " --force");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_TRUE(Has(r, "input")) << r.out;
  r = RunCli("fit --take " + take + " --out " + take + "/./");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_EQ(Get(take + "/detections.csv"), before);
  fs::remove_all(take);
}

TEST(CliOutputs, EvalPerFrameNeverOverwritesAForeignFile) {
  const std::string take = ShortTake();
  const std::string f = Tmp("per_frame_user.csv");
  Put(f, "precious");
  const std::string args = "eval --truth " + take + "/truth.csv --estimate " + take + "/truth.csv --per-frame " + f;
  Result r = RunCli(args);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_TRUE(Has(r, "--force")) << r.out;
  EXPECT_EQ(Get(f), "precious");
  EXPECT_EQ(RunCli(args + " --force").code, 0);
  EXPECT_EQ(Get(f).rfind("frame,mean_mm", 0), 0u);
  EXPECT_EQ(RunCli(args).code, 0);  // eval's own file: replaced without --force
  r = RunCli("eval --truth " + take + "/truth.csv --estimate " + take + "/truth.csv --per-frame " + take +
             "/truth.csv --force");
  EXPECT_EQ(r.code, 2) << r.out;  // an input
  fs::remove(f);
}

TEST(CliOutputs, ChecksComeBeforeTheWork) {
  // An --out that cannot be written: refused at once, with the reason.
  const std::string file = Tmp("a_file");
  Put(file, "x");
  Result r = RunCli("track --quiet --take " + ShortTake() + " --out " + file + "/out");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_TRUE(Has(r, "not a folder")) << r.out;
  r = RunCli("synth --motion builtin:walk --out /proc/swarmcap_no_such_place");
  EXPECT_EQ(r.code, 2) << r.out;
  fs::remove(file);
  // take.json says more frames than the data has: no failure after the work
  // (issue 12) and no refusal either (issue 10: a truth.csv may hold some
  // frames): the frames without detections are flagged lost, a warning says
  // truth.csv covers 5 of the 50 frames, and the eval covers those 5.
  const std::string take = CopyOfShortTake("more_frames");
  std::string info = Get(take + "/take.json");
  const size_t at = info.find("\"frames\": 5,");
  ASSERT_NE(at, std::string::npos) << info;
  info.replace(at, 11, "\"frames\": 50");
  Put(take + "/take.json", info);
  const std::string out = Tmp("more_frames_out");
  r = RunCli("track --quiet --smooth off --take " + take + " --out " + out);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(Has(r, "holds 5 of the 50 frames of take.json")) << r.out;
  EXPECT_FALSE(Has(r, "--allow-missing")) << r.out;
  const auto summary = nlohmann::json::parse(Get(out + "/summary.json"));
  EXPECT_EQ(summary["eval"]["frames"].get<int>(), 5);
  EXPECT_EQ(summary["take_warnings"]["frames_without_truth"].get<int>(), 45);
  EXPECT_GE(summary["quality"]["counts"]["lost"].get<int>(), 45);
  fs::remove_all(out);
  fs::remove_all(take);
}

TEST(CliOutputs, DemoRefusesAForeignFolder) {
  const std::string out = Tmp("demo_foreign");
  Put(out + "/mine.txt", "x");
  const Result r = RunCli("demo --out " + out);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_FALSE(fs::exists(out + "/take"));
  fs::remove_all(out);
}

// ---------------------------------------------------------------- bounds (issue 12)

TEST(CliBounds, NumbersOutOfRangeAreUsageErrors) {
  const std::string out = Tmp("bounds_out");
  const std::string take = ShortTake();
  for (const std::string& args : {
           "track --take " + take + " --out " + out + " --threads 100000",
           "track --take " + take + " --out " + out + " --threads 10000",
           "track --take " + take + " --out " + out + " --threads 0",
           "track --take " + take + " --out " + out + " --particles 100000000",
           "track --take " + take + " --out " + out + " --iterations 100000",
           "track --take " + take + " --out " + out + " --particles 5000 --iterations 5000",
           "track --take " + take + " --out " + out + " --recovery-sweeps 1000000000",
           "track --take " + take + " --out " + out + " --init-hypotheses 1000000000",
           "track --take " + take + " --out " + out + " --seed -1",
           "synth --motion builtin:walk --out " + out + " --false-positives 1e9",
           "synth --motion builtin:walk --out " + out + " --false-positives nan",
           "synth --motion builtin:walk --out " + out + " --duration-s 1e7",
           "synth --motion builtin:walk --out " + out + " --fps 1e9",
           "synth --motion " + take + "/subject.bvh --out " + out + " --fps 1e9",
           "synth --motion builtin:walk --out " + out + " --seed -1",
           "synth --motion builtin:walk --out " + out + " --frames 0:99999999999",
           "synth --motion builtin:walk --out " + out + " --views 0,16",
           "synth --motion builtin:walk --out " + out + " --noise-mm 1e300",
           "demo --out " + out + " --threads 100000",
           "demo --out " + out + " --seed -1",
           "eval --truth " + take + "/truth.csv --estimate " + take + "/truth.csv --threshold-mm 1e300",
       }) {
    const Result r = RunCli(args);
    EXPECT_EQ(r.code, 2) << args << "\n" << r.out;
    EXPECT_FALSE(Has(r, "-2147483647")) << args << r.out;
    EXPECT_FALSE(Has(r, "<input>")) << args << r.out;
    EXPECT_FALSE(fs::exists(out)) << args;
  }
  const Result views = RunCli("synth --motion builtin:walk --out " + out + " --views 0,16");
  EXPECT_TRUE(Has(views, "view 16 is not a view")) << views.out;
}

TEST(CliBounds, ThreadsAboveTheCoresWarn) {
  const unsigned cores = std::thread::hardware_concurrency();
  if (cores == 0 || cores >= 256) GTEST_SKIP() << "core count unknown or too large";
  const std::string out = Tmp("threads_warn");
  const Result r = RunCliStderr("track --quiet --take " + ShortTake() + " --out " + out + " --threads " +
                                std::to_string(cores + 1));
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(Has(r, "warning: --threads")) << r.out;
  fs::remove_all(out);
}

TEST(CliBounds, HugeFrameCountInTakeJsonIsABadFileNotBadAlloc) {
  const std::string take = CopyOfShortTake("huge_frames");
  std::string info = Get(take + "/take.json");
  const size_t at = info.find("\"frames\": 5,");
  ASSERT_NE(at, std::string::npos) << info;
  info.replace(at, 11, "\"frames\": 2000000000");
  Put(take + "/take.json", info);
  const Result r = RunCli("track --quiet --take " + take + " --out " + Tmp("huge_out"));
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_TRUE(Has(r, "field 'frames'")) << r.out;
  EXPECT_FALSE(Has(r, "bad_alloc")) << r.out;
  fs::remove_all(take);
}

TEST(CliBounds, DevicesFifosAndFoldersAreRefusedWithoutHanging) {
  Result r = RunCli("info /dev/zero");
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_TRUE(Has(r, "not a regular file")) << r.out;
  const std::string fifo = Tmp("fifo.bvh");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  r = RunCli("info " + fifo);
  EXPECT_EQ(r.code, 3) << r.out;
  fs::remove(fifo);
  const std::string fifo_json = Tmp("fifo_cameras.json");
  ASSERT_EQ(::mkfifo(fifo_json.c_str(), 0600), 0);
  EXPECT_EQ(RunCli("info " + fifo_json).code, 3);
  fs::remove(fifo_json);
  // A folder where a file is expected says so.
  const std::string dir = Tmp("folder.bvh");
  fs::create_directories(dir);
  r = RunCli("info " + dir);
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_TRUE(Has(r, "is a folder, not a file")) << r.out;
  r = RunCli("eval --truth " + dir + " --estimate " + dir);
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_TRUE(Has(r, "is a folder, not a file")) << r.out;
  fs::remove_all(dir);
}

// ---------------------------------------------------------------- messages (issue 12)

TEST(CliMessages, EchoedInputIsCutAndEscaped) {
  const std::string take = CopyOfShortTake("binary");
  // A 100 kB token (under the line limit) and raw bytes in a marker name.
  std::string truth = Get(take + "/truth.csv");
  truth += "99,pelvis," + std::string(100000, '7') + "x,0,0\n";
  Put(take + "/truth.csv", truth);
  Result r = RunCli("eval --truth " + take + "/truth.csv --estimate " + take + "/truth.csv");
  EXPECT_EQ(r.code, 3) << r.out.substr(0, 300);
  EXPECT_LT(r.out.size(), 600u) << r.out.substr(0, 300);
  EXPECT_TRUE(Has(r, "... (100001 bytes)")) << r.out.substr(0, 300);
  Put(take + "/truth.csv", "frame,marker,x,y,z\n0,\x1b[2J\x01\xff\xfe,0,0,0\n");
  r = RunCli("eval --truth " + take + "/truth.csv --estimate " + take + "/truth.csv");
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_TRUE(PrintableAscii(r.out)) << r.out;
  EXPECT_TRUE(Has(r, "\\x1b")) << r.out;
  // An argument with an escape sequence: CLI11's message is escaped too.
  r = RunCli("synth --motion builtin:walk --out " + Tmp("esc") + " --fps \"$(printf 'x\\033[2J')\"");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_TRUE(PrintableAscii(r.out)) << r.out;
  // A 10 MB line: refused by the line limit, echoed in a few hundred bytes.
  Put(take + "/detections.csv", "frame,view,u,v\n" + std::string(10 << 20, '1') + "\n");
  r = RunCli("fit --take " + take + " --out " + Tmp("binary_fit"));
  EXPECT_EQ(r.code, 3);
  EXPECT_LT(r.out.size(), 600u);
  EXPECT_TRUE(Has(r, "detections.csv:2")) << r.out.substr(0, 300);
  fs::remove_all(take);
}

TEST(CliMessages, ByteOrderMarksAreHandledOrNamed) {
  const std::string take = CopyOfShortTake("bom");
  Put(take + "/truth.csv", "\xEF\xBB\xBF" + Get(take + "/truth.csv"));
  Result r = RunCli("eval --truth " + take + "/truth.csv --estimate " + ShortTake() + "/truth.csv");
  EXPECT_EQ(r.code, 0) << r.out;  // a UTF-8 BOM is dropped
  Put(take + "/truth.csv", std::string("\xFF\xFE" "f\0r\0", 6));
  r = RunCli("eval --truth " + take + "/truth.csv --estimate " + ShortTake() + "/truth.csv");
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_TRUE(Has(r, "UTF-16")) << r.out;
  fs::remove_all(take);
}

TEST(CliMessages, NoRawExceptionText) {
  // A joint name that is not UTF-8 (Latin-1): info --json still prints JSON.
  std::string bvh = Get(swarmcap::testing::TestData("bvh/simple.bvh"));
  const size_t at = bvh.find("JOINT Spine");
  ASSERT_NE(at, std::string::npos);
  bvh.replace(at, 11, "JOINT Sp\xefne");
  const std::string latin1 = Tmp("latin1.bvh");
  Put(latin1, bvh);
  Result r = RunCli("info --json " + latin1, false);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_FALSE(Has(r, "json.exception")) << r.out;
  EXPECT_NO_THROW(nlohmann::json::parse(r.out));
  fs::remove(latin1);
  // A file name too long for the file system.
  r = RunCli("info /tmp/" + std::string(300, 'a') + ".bvh");
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_FALSE(Has(r, "filesystem error")) << r.out;
  r = RunCli("track --take /tmp/" + std::string(300, 'a') + " --out " + Tmp("long_out"));
  EXPECT_NE(r.code, 0);
  EXPECT_FALSE(Has(r, "filesystem error")) << r.out;
  // Invalid JSON: no library prefix.
  const std::string take = CopyOfShortTake("badjson");
  Put(take + "/take.json", "{ \"format\": ");
  r = RunCli("fit --take " + take + " --out " + Tmp("badjson_out"));
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_FALSE(Has(r, "json.exception")) << r.out;
  fs::remove_all(take);
}

TEST(CliMessages, SuspiciousDetectionsWarnAndAreCounted) {
  const std::string take = CopyOfShortTake("suspicious");
  std::string det = Get(take + "/detections.csv");
  // Repeat the first data row at the end: a duplicate, and out of frame order.
  const size_t l1 = det.find('\n') + 1, l2 = det.find('\n', l1) + 1;
  det += det.substr(l1, l2 - l1);
  // View 3 loses every detection (an empty view).
  std::string kept;
  std::istringstream in(det);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("frame", 0) != 0 && line.find(",3,") != std::string::npos) continue;
    kept += line + "\n";
  }
  Put(take + "/detections.csv", kept);
  const std::string out = Tmp("suspicious_out");
  const Result r = RunCliStderr("track --quiet --take " + take + " --out " + out);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(Has(r, "warning:")) << r.out;
  EXPECT_TRUE(Has(r, "repeat an earlier")) << r.out;
  EXPECT_TRUE(Has(r, "out of frame order")) << r.out;
  EXPECT_TRUE(Has(r, "view(s) 3 have no detection")) << r.out;
  const auto s = nlohmann::json::parse(Get(out + "/summary.json"));
  EXPECT_EQ(s["take_warnings"]["duplicate_detections"].get<int>(), 1);
  EXPECT_EQ(s["take_warnings"]["out_of_order_detections"].get<int>(), 1);
  EXPECT_EQ(s["take_warnings"]["empty_views"], nlohmann::json::array({3}));
  // Only a header: a warning from fit, counted in its summary.
  Put(take + "/detections.csv", "frame,view,u,v\n");
  const std::string fit = Tmp("suspicious_fit");
  const Result f = RunCliStderr("fit --take " + take + " --out " + fit);
  ASSERT_EQ(f.code, 0) << f.out;
  EXPECT_TRUE(Has(f, "holds only its header")) << f.out;
  EXPECT_TRUE(nlohmann::json::parse(Get(fit + "/summary.json"))["take_warnings"]["no_detections"].get<bool>());
  fs::remove_all(take);
  fs::remove_all(out);
  fs::remove_all(fit);
}

// Issue 12's two-camera case: with views that triangulate no point, --init auto
// cannot label a start and tracks far from the body; the user is told, twice.
TEST(CliMessages, InitAutoWithoutTriangulatedPointsWarns) {
  const std::string take = Tmp("two_views"), out = Tmp("two_views_out");
  ASSERT_EQ(RunCli("synth --motion builtin:walk --duration-s 0.4 --views 0,8 --out " + take).code, 0);
  const Result r = RunCliStderr("track --quiet --take " + take + " --init auto --out " + out +
                                " --particles 10 --iterations 3 --head-particles 5 --head-iterations 3");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(Has(r, "--init auto: the first frame gave 0 triangulated points, too few to label")) << r.out;
  EXPECT_TRUE(Has(r, "frames not tracked with confidence")) << r.out;
  const auto s = nlohmann::json::parse(Get(out + "/summary.json"));
  EXPECT_EQ(s["init"]["triangulated_points"].get<int>(), 0) << s["init"].dump();
  // The four-view take labels its start: no such warning.
  const std::string out4 = Tmp("four_views_out");
  const Result r4 = RunCliStderr("track --quiet --take " + ShortTake() + " --init auto --out " + out4 +
                                 " --particles 10 --iterations 3 --head-particles 5 --head-iterations 3");
  ASSERT_EQ(r4.code, 0) << r4.out;
  EXPECT_FALSE(Has(r4, "too few to label")) << r4.out;
  fs::remove_all(take);
  fs::remove_all(out);
  fs::remove_all(out4);
}

TEST(Cli, InfoOnCalibrationsChecksUnitsAndFolders) {
  // A millimetre TOML is recognised by its scale; --calibration-units m keeps metres with a warning.
  const std::string dir = Tmp("calib_mm");
  fs::create_directories(dir);
  std::string toml;
  {
    std::FILE* f = std::fopen(swarmcap::testing::TestData("calib/Calib_pose2sim.toml").c_str(), "rb");
    ASSERT_TRUE(f);
    char buf[4096];
    size_t n;
    while ((n = std::fread(buf, 1, sizeof(buf), f)) > 0) toml.append(buf, n);
    std::fclose(f);
  }
  // Every translation x1000 (their numbers have no exponent).
  std::string mm;
  size_t at = 0;
  for (size_t p; (p = toml.find("translation = [", at)) != std::string::npos;) {
    const size_t end = toml.find(']', p);
    mm += toml.substr(at, p - at) + "translation = [";
    std::string nums = toml.substr(p + 15, end - p - 15);
    for (size_t q = 0, k = 0; k < 3; ++k) {
      const size_t comma = nums.find(',', q);
      const double v = std::stod(nums.substr(q, comma - q)) * 1000.0;
      mm += std::to_string(v) + (k < 2 ? ", " : "");
      q = comma + 1;
    }
    mm += "]";
    at = end + 1;
  }
  mm += toml.substr(at);
  std::FILE* f = std::fopen((dir + "/calib.toml").c_str(), "wb");
  std::fwrite(mm.data(), 1, mm.size(), f);
  std::fclose(f);
  Result r = RunCli("info --json " + dir + "/calib.toml", false);
  ASSERT_EQ(r.code, 0) << r.out;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_DOUBLE_EQ(j["units"]["metres_per_unit"].get<double>(), 0.001);
  EXPECT_LT(j["scale_m"].get<double>(), 10.0);
  r = RunCli("info " + dir + "/calib.toml --calibration-units m");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("warning"), std::string::npos) << r.out;
  EXPECT_EQ(RunCli("info " + dir + "/calib.toml --calibration-units feet").code, 2);
  // Several calibrations in a folder: exit 3, every one named.
  r = RunCli("info " + swarmcap::testing::TestData("calib"));
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("Calib_pose2sim.toml"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("cameras.json"), std::string::npos) << r.out;
  // EasyMocap by explicit names.
  r = RunCli("info --intri " + swarmcap::testing::TestData("calib/intri.yml") + " --extri " +
             swarmcap::testing::TestData("calib/extri.yml"));
  EXPECT_EQ(r.code, 0) << r.out;
  fs::remove_all(dir);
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
  r = RunCli("view --take " + take + " --out " + take);  // the input itself: refused, --force or not
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_FALSE(fs::exists(take + "/index.html"));
  r = RunCli("view --take " + take + " --out " + take + " --force");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_EQ(RunCli("view --out " + out).code, 2);  // --take is required
}

}  // namespace
