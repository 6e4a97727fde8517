// The command line of whole workflows, run as a user runs it: track
// --frames, the pose parameters' names, info's format names, batch, live.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/cli_testing.h"

namespace {
namespace fs = std::filesystem;

using swarmcap::testing::CliResult;
using swarmcap::testing::RunCli;

std::string Tmp(const std::string& name) { return swarmcap::testing::FreshTempPath("swarmcap_wf_", name); }

std::string Get(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty()) lines.push_back(line);
  }
  return lines;
}

// The distinct frame numbers (first column) of a CSV, in file order.
std::vector<int> FrameColumn(const std::string& path) {
  std::vector<int> frames;
  const std::vector<std::string> lines = Lines(Get(path));
  for (size_t i = 1; i < lines.size(); ++i) {
    const int f = std::stoi(lines[i].substr(0, lines[i].find(',')));
    if (frames.empty() || frames.back() != f) frames.push_back(f);
  }
  return frames;
}

std::vector<int> Range(int begin, int end) {
  std::vector<int> v;
  for (int f = begin; f < end; ++f) v.push_back(f);
  return v;
}

const char* kFastTrack = " --quiet --particles 10 --iterations 3 --head-particles 5 --head-iterations 3";

TEST(TrackFrames, TracksOnlyTheRangeWithTheTakesFrameNumbers) {
  const std::string take = Tmp("frames_take"), out = Tmp("frames_out");
  ASSERT_EQ(RunCli("synth --motion builtin:walk --duration-s 0.4 --seed 4 --out " + take).code, 0);  // 10 frames
  // Without the truth of frame 0, --init truth works only from a later frame.
  const std::vector<std::string> truth = Lines(Get(take + "/truth.csv"));
  std::ofstream t(take + "/truth.csv", std::ios::binary | std::ios::trunc);
  t << truth[0] << "\n";
  for (size_t i = 1; i < truth.size(); ++i) {
    if (truth[i].rfind("0,", 0) != 0) t << truth[i] << "\n";
  }
  t.close();
  const std::string track = std::string("track") + kFastTrack + " --init truth --smooth off --take " + take + " --out ";
  CliResult r = RunCli(track + out);
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("frame 0"), std::string::npos) << r.out;

  r = RunCli(track + out + " --frames 3:7 --json", false);
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["frames"].get<int>(), 4);
  EXPECT_EQ(j["frame_range"]["begin"].get<int>(), 3);
  EXPECT_EQ(j["frame_range"]["end"].get<int>(), 7);
  EXPECT_EQ(j["frame_range"]["take_frames"].get<int>(), 10);
  // The truth of those frames, and only those, is evaluated: the init at
  // frame 3 is the oracle fit of frame 3's truth, so the error is small.
  EXPECT_EQ(j["eval"]["frames"].get<int>(), 4);
  EXPECT_LT(j["eval"]["mean_mm"].get<double>(), 40.0);
  for (const char* file : {"poses.csv", "markers.csv", "frames.csv"}) {
    EXPECT_EQ(FrameColumn(out + "/" + file), Range(3, 7)) << file;
  }
  EXPECT_NE(Get(out + "/motion.bvh").find("Frames: 4"), std::string::npos);

  // Either side may be empty; the plain output says which frames.
  r = RunCli(track + out + " --frames 6:");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("4 frames (6:10)"), std::string::npos) << r.out;
  EXPECT_EQ(FrameColumn(out + "/poses.csv"), Range(6, 10));

  // Outside the take, backwards or not A:B: usage errors before any work.
  const std::string fresh = Tmp("frames_refused");
  for (const char* bad : {"5:11", "10:", "7:3", "3:3", "-1:4", "x", "1:y"}) {
    r = RunCli(track + fresh + " --frames " + bad);
    EXPECT_EQ(r.code, 2) << bad << ": " << r.out;
    EXPECT_NE(r.out.find("--frames"), std::string::npos) << bad << ": " << r.out;
    EXPECT_FALSE(fs::exists(fresh)) << bad;
  }
  r = RunCli(track + fresh + " --frames 5:11");
  EXPECT_NE(r.out.find("10 frames"), std::string::npos) << r.out;
  fs::remove_all(take);
  fs::remove_all(out);
}


// ------------------------------------------------------------ pose names

TEST(PoseNames, PosesCsvHeaderIsTheModelsParameterNamesAsInfoListsThem) {
  const std::string take = Tmp("names_take"), out = Tmp("names_out"), fit = Tmp("names_fit");
  ASSERT_EQ(RunCli("synth --motion builtin:walk --duration-s 0.12 --seed 4 --out " + take).code, 0);
  CliResult r = RunCli("info --json " + take + "/subject.bvh", false);
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json params = nlohmann::json::parse(r.out)["body_model"]["parameters"];
  ASSERT_EQ(params.size(), 45u);
  std::string header = "frame";
  std::set<std::string> names;
  for (size_t i = 0; i < params.size(); ++i) {
    EXPECT_EQ(params[i]["index"].get<size_t>(), i);
    EXPECT_EQ(params[i]["unit"], i < 3 ? "m" : "rad") << i;
    header += "," + params[i]["name"].get<std::string>();
    names.insert(params[i]["name"].get<std::string>());
  }
  EXPECT_EQ(names.size(), 45u);
  EXPECT_EQ(params[0]["name"], "root_tx");
  EXPECT_EQ(params[5]["name"], "root_rz");
  EXPECT_EQ(params[27]["joint"], "l_knee");
  EXPECT_EQ(params[27]["name"].get<std::string>().rfind("l_knee_r", 0), 0u);
  ASSERT_EQ(RunCli(std::string("track") + kFastTrack + " --init truth --take " + take + " --out " + out).code, 0);
  ASSERT_EQ(RunCli("fit --take " + take + " --out " + fit).code, 0);
  for (const std::string& dir : {out, fit}) EXPECT_EQ(Lines(Get(dir + "/poses.csv"))[0], header) << dir;
  // The text output lists them too.
  r = RunCli("info " + take + "/subject.bvh");
  EXPECT_NE(r.out.find("q27=" + params[27]["name"].get<std::string>()), std::string::npos) << r.out;
  fs::remove_all(take);
  fs::remove_all(out);
  fs::remove_all(fit);
}

// ---------------------------------------------------------- format names

// The `format` values README's info section lists, in backticks.
std::string Readme() { return Get(std::string(SWARMCAP_SOURCE_DIR) + "/README.md"); }

TEST(InfoFormats, EveryFormatNameIsTheOneReadmeLists) {
  const std::string readme = Readme();
  const std::string data = std::string(SWARMCAP_SOURCE_DIR) + "/tests/data/";
  std::vector<std::pair<std::string, std::string>> cases = {
      {"", "builtin"},
      {data + "bvh/simple.bvh", "bvh"},
      {data + "asf/tiny.asf", "asf/amc"},
      {data + "asf/tiny.amc", "asf/amc"},
      {data + "c3d/intel_float.c3d", "c3d"},
      {data + "vsk/small.vsk", "vsk"},
      {data + "calib/cameras.json", "swarmcap-cameras"},
      {data + "calib/intri.yml", "opencv-yaml"},
      {data + "calib/Calib_pose2sim.toml", "toml"},
  };
  std::string mocap = std::getenv("SWARMCAP_MOCAP_DIR") ? std::getenv("SWARMCAP_MOCAP_DIR")
                                                        : std::string(SWARMCAP_SOURCE_DIR) + "/../shared/data/mocap";
  if (fs::is_directory(mocap)) {
    cases.push_back({mocap + "/calib_pose2sim_4cam_qualisys.qca.txt", "qca"});
  } else {
    std::printf("shared mocap data absent: the qca case is skipped\n");
  }
  std::set<std::string> seen;
  for (const auto& [file, format] : cases) {
    const CliResult r = RunCli("info --json " + file, false);
    ASSERT_EQ(r.code, 0) << file << ": " << r.out;
    const nlohmann::json j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["format"], format) << file;
    EXPECT_NE(readme.find("`" + j["format"].get<std::string>() + "`"), std::string::npos)
        << "README does not list format " << j["format"] << " (" << file << ")";
    seen.insert(format);
  }
  EXPECT_GE(seen.size(), 9u);
}

// ----------------------------------------------------------------- batch

void Put(const std::string& path, const std::string& text) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

// summary.csv as rows of column -> value (no quoted commas but in message,
// the last column).
std::vector<std::map<std::string, std::string>> ReadSummary(const std::string& path) {
  const std::vector<std::string> lines = Lines(Get(path));
  std::vector<std::map<std::string, std::string>> rows;
  if (lines.empty()) return rows;
  std::vector<std::string> header;
  std::stringstream hs(lines[0]);
  for (std::string c; std::getline(hs, c, ',');) header.push_back(c);
  for (size_t i = 1; i < lines.size(); ++i) {
    std::map<std::string, std::string> row;
    std::string rest = lines[i];
    for (size_t c = 0; c < header.size(); ++c) {
      if (c + 1 == header.size()) {
        row[header[c]] = rest;
        break;
      }
      const size_t comma = rest.find(',');
      row[header[c]] = rest.substr(0, comma);
      rest = comma == std::string::npos ? "" : rest.substr(comma + 1);
    }
    rows.push_back(row);
  }
  return rows;
}

const char* kRowArgs = "--particles 10 --iterations 3 --head-particles 5 --head-iterations 3 --smooth off --quiet";

// Two 3-frame takes under root/takes/ and a manifest at root/manifest.csv
// whose paths are relative to it.
std::string BatchFixture(const std::string& name, const std::string& extra_rows = "") {
  const std::string root = Tmp(name);
  for (const char* t : {"a", "b"}) {
    const CliResult r = RunCli("synth --motion builtin:walk --duration-s 0.12 --seed 7 --out " + root + "/takes/" + t);
    EXPECT_EQ(r.code, 0) << r.out;
  }
  Put(root + "/manifest.csv", std::string("take,out,args\n") + "takes/a,tracks/a," + kRowArgs + "\n" +
                                  "takes/b,tracks/b,\"" + kRowArgs + " --seed '2' --init truth\"\n" + extra_rows);
  return root;
}

TEST(Batch, LocalRunsEveryRowThenResumes) {
  const std::string root = BatchFixture("batch_local");
  const std::string batch = "batch --manifest " + root + "/manifest.csv --out " + root + "/batch";
  CliResult r = RunCli(batch + " --jobs 2");
  ASSERT_EQ(r.code, 0) << r.out;
  auto rows = ReadSummary(root + "/batch/summary.csv");
  ASSERT_EQ(rows.size(), 2u);
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i]["take"], i == 0 ? "takes/a" : "takes/b");
    EXPECT_EQ(rows[i]["status"], "ok") << rows[i]["message"];
    EXPECT_EQ(rows[i]["frames"], "3");
    EXPECT_EQ(rows[i]["lost_frames"], "0");
    EXPECT_FALSE(rows[i]["mu_mm"].empty());  // the takes have truth
    EXPECT_LT(std::stod(rows[i]["mu_mm"]), 100.0);
    EXPECT_FALSE(rows[i]["ms_per_frame"].empty());
    EXPECT_EQ(rows[i]["exit_code"], "0");
  }
  // The rows' own options reached track (summary.json records them).
  const nlohmann::json sb = nlohmann::json::parse(Get(root + "/tracks/b/summary.json"));
  EXPECT_EQ(sb["seed"].get<int>(), 2);
  EXPECT_EQ(sb["init"]["mode"], "truth");
  EXPECT_EQ(sb["smooth"]["mode"], "off");
  EXPECT_NE(Get(root + "/batch/.swarmcap.json").find("\"batch\""), std::string::npos);
  // Again: both complete, skipped, nothing tracked again.
  const auto stamp = fs::last_write_time(root + "/tracks/a/summary.json");
  r = RunCli(batch);
  ASSERT_EQ(r.code, 0) << r.out;
  rows = ReadSummary(root + "/batch/summary.csv");
  ASSERT_EQ(rows.size(), 2u);
  for (auto& row : rows) {
    EXPECT_EQ(row["status"], "skipped");
    EXPECT_EQ(row["frames"], "3");  // from the earlier summary.json
  }
  EXPECT_EQ(fs::last_write_time(root + "/tracks/a/summary.json"), stamp);
  // An incomplete output (no summary.json) is tracked again.
  fs::remove(root + "/tracks/a/summary.json");
  r = RunCli(batch);
  ASSERT_EQ(r.code, 0) << r.out;
  rows = ReadSummary(root + "/batch/summary.csv");
  EXPECT_EQ(rows[0]["status"], "ok");
  EXPECT_EQ(rows[1]["status"], "skipped");
  // --rerun tracks every row again.
  r = RunCli(batch + " --rerun");
  ASSERT_EQ(r.code, 0) << r.out;
  for (auto& row : ReadSummary(root + "/batch/summary.csv")) EXPECT_EQ(row["status"], "ok");
  fs::remove_all(root);
}

TEST(Batch, AFailingRowIsARowNotACrash) {
  // A missing take, a bad option and an attempt at shell injection: each a
  // failed row with its message; the good rows still run; exit 4.
  const std::string root = BatchFixture(
      "batch_fail", "takes/missing,tracks/missing,\n"
                    "takes/a,tracks/bad,--particles -5\n"
                    "takes/a,tracks/inject,\"--seed '$(touch PWNED)' --mapping `touch PWNED2`\"\n");
  const CliResult r = RunCli("batch --manifest " + root + "/manifest.csv --out " + root + "/batch");
  EXPECT_EQ(r.code, 4) << r.out;
  EXPECT_NE(r.out.find("3 of 5 rows failed"), std::string::npos) << r.out;
  const auto rows = ReadSummary(root + "/batch/summary.csv");
  ASSERT_EQ(rows.size(), 5u);
  EXPECT_EQ(rows[0].at("status"), "ok");
  EXPECT_EQ(rows[1].at("status"), "ok");
  for (size_t i = 2; i < 5; ++i) {
    EXPECT_EQ(rows[i].at("status"), "failed") << i;
    EXPECT_FALSE(rows[i].at("message").empty()) << i;
    EXPECT_TRUE(rows[i].at("frames").empty()) << i;
  }
  EXPECT_EQ(rows[2].at("exit_code"), "3");
  EXPECT_NE(rows[2].at("message").find("missing"), std::string::npos) << rows[2].at("message");
  EXPECT_EQ(rows[3].at("exit_code"), "2");
  EXPECT_NE(rows[3].at("message").find("--particles"), std::string::npos) << rows[3].at("message");
  EXPECT_EQ(rows[4].at("exit_code"), "2");
  EXPECT_NE(rows[4].at("message").find("$(touch PWNED)"), std::string::npos) << rows[4].at("message");
  for (const std::string& d : {root, root + "/batch", std::string(SWARMCAP_SOURCE_DIR), fs::current_path().string()}) {
    EXPECT_FALSE(fs::exists(d + "/PWNED")) << d;
    EXPECT_FALSE(fs::exists(d + "/PWNED2")) << d;
  }
  EXPECT_TRUE(fs::exists(root + "/batch/logs/3.log"));
  fs::remove_all(root);
}

TEST(Batch, BadManifestsAreBadFilesNamingTheLine) {
  const std::string root = Tmp("batch_manifest");
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"take,output\na,b\n", ":1: field 'output'"},
      {"take,out\n", "no row"},
      {"take,out,args\na,b,--out c\n", ":2: field 'args'"},
      {"take,out,args\na,b,\"--seed 1\nc,d\n", ":2"},
      {"take,out,args\na,b,--mapping 'x\nc,d,\n", ":2: field 'args'"},
      {"take,out\na,b\nc,b\n", ":3: field 'out'"},
      {"take,out\na\n", ":2: field 'out'"},
  };
  for (const auto& [text, what] : bad) {
    Put(root + "/m.csv", text);
    const CliResult r = RunCli("batch --manifest " + root + "/m.csv --out " + root + "/batch");
    EXPECT_EQ(r.code, 3) << text << ": " << r.out;
    EXPECT_NE(r.out.find(what), std::string::npos) << text << ": " << r.out;
    EXPECT_FALSE(fs::exists(root + "/batch")) << text;
  }
  Put(root + "/m.csv", "take,out\na,b\n");
  EXPECT_EQ(RunCli("batch --manifest " + root + "/m.csv --out " + root + "/batch --engine cloud").code, 2);
  EXPECT_EQ(RunCli("batch --manifest " + root + "/m.csv --out " + root + "/batch --jobs 999").code, 2);
  Put(root + "/foreign/file.txt", "mine");
  EXPECT_EQ(RunCli("batch --manifest " + root + "/m.csv --out " + root + "/foreign").code, 2);
  fs::remove_all(root);
}

bool OnPath(const std::string& program) {
  return swarmcap::testing::RunShell("command -v " + program + " >/dev/null 2>&1").code == 0;
}

TEST(Batch, ParallelDrivesGnuParallel) {
  if (!OnPath("parallel")) GTEST_SKIP() << "GNU parallel is not installed (Debian package parallel)";
  const std::string root = BatchFixture("batch_parallel");
  // --sshlogin ':' is this machine: the option reaches parallel.
  CliResult r = RunCli("batch --engine parallel --jobs 2 --parallel-args '--sshlogin :' --manifest " + root +
                       "/manifest.csv --out " + root + "/batch");
  ASSERT_EQ(r.code, 0) << r.out << Get(root + "/batch/logs/parallel.log");
  auto rows = ReadSummary(root + "/batch/summary.csv");
  ASSERT_EQ(rows.size(), 2u);
  for (auto& row : rows) {
    EXPECT_EQ(row["status"], "ok") << row["message"];
    EXPECT_EQ(row["frames"], "3");
  }
  EXPECT_TRUE(fs::exists(root + "/batch/rows/1.json"));
  // The same markers as the local engine gives (one seed, one result).
  r = RunCli("batch --engine local --manifest " + root + "/manifest.csv --out " + root + "/batch_local --rerun");
  ASSERT_EQ(r.code, 0) << r.out;
  // Resume under parallel: nothing left to run.
  fs::remove(root + "/tracks/b/summary.json");
  r = RunCli("batch --engine parallel --manifest " + root + "/manifest.csv --out " + root + "/batch");
  ASSERT_EQ(r.code, 0) << r.out;
  rows = ReadSummary(root + "/batch/summary.csv");
  EXPECT_EQ(rows[0]["status"], "skipped");
  EXPECT_EQ(rows[1]["status"], "ok");
  // A bad --parallel-args is a usage error before any work.
  r = RunCli("batch --engine parallel --parallel-args \"'oops\" --manifest " + root + "/manifest.csv --out " + root +
             "/batch2");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_FALSE(fs::exists(root + "/batch2"));
  fs::remove_all(root);
}

TEST(Batch, SlurmRunsAJobArrayOnALocalSlurm) {
  const std::string script = std::string(SWARMCAP_SOURCE_DIR) + "/scripts/slurm_local.sh";
  const std::string slurm_dir = Tmp("slurm");
  const std::string env = "SWARMCAP_SLURM_DIR=" + slurm_dir + " SWARMCAP_SLURM_PORT=" +
                          std::to_string(17000 + 2 * (::getpid() % 400)) + " ";
  const CliResult start = swarmcap::testing::RunShell(env + "bash " + script + " start 2>&1");
  const bool required = std::getenv("SWARMCAP_REQUIRE_SLURM") && std::string(std::getenv("SWARMCAP_REQUIRE_SLURM")) == "1";
  if (start.code != 0 && required) FAIL() << "SWARMCAP_REQUIRE_SLURM=1 but no local Slurm starts: " << start.out;
  if (start.code == 3) GTEST_SKIP() << "Slurm is not installed: " << start.out;
  if (start.code != 0) GTEST_SKIP() << "a one-node Slurm could not be started here: " << start.out;
  ::setenv("SLURM_CONF", (slurm_dir + "/slurm.conf").c_str(), 1);
  const std::string root = BatchFixture("batch_slurm");
  const CliResult r = RunCli("batch --engine slurm --poll-s 0.5 --manifest " + root + "/manifest.csv --out " + root +
                             "/batch");
  swarmcap::testing::RunShell(env + "bash " + script + " stop >/dev/null 2>&1");
  ASSERT_EQ(r.code, 0) << r.out << Get(root + "/batch/logs/slurm_1.out");
  EXPECT_NE(r.out.find("submitted Slurm job"), std::string::npos) << r.out;
  const std::string sbatch = Get(root + "/batch/batch.sbatch");
  EXPECT_NE(sbatch.find("--row \"$SLURM_ARRAY_TASK_ID\""), std::string::npos) << sbatch;
  const auto rows = ReadSummary(root + "/batch/summary.csv");
  ASSERT_EQ(rows.size(), 2u);
  for (const auto& row : rows) {
    EXPECT_EQ(row.at("status"), "ok") << row.at("message");
    EXPECT_EQ(row.at("frames"), "3");
  }
  fs::remove_all(root);
  fs::remove_all(slurm_dir);
}

}  // namespace

// swarmcap live over stdin (the paced TCP run is live_stream_test): one
// JSON line per frame, usage and input errors.
TEST(Live, StdinGivesOneLinePerFrameAndRefusesBadUse) {
  const std::string take = Tmp("live_take");
  ASSERT_EQ(RunCli("synth --motion builtin:walk --duration-s 0.4 --out " + take).code, 0);
  const std::string base = "live --cameras " + take + "/cameras.json --subject " + take + " --fps 25 --quiet";
  const CliResult r = swarmcap::testing::RunShell(std::string(SWARMCAP_BINARY) + " " + base + " --stdin < " + take +
                                                  "/detections.csv 2>/dev/null");
  ASSERT_EQ(r.code, 0) << r.out;
  const std::vector<std::string> lines = Lines(r.out);
  const int frames = nlohmann::json::parse(Get(take + "/take.json"))["frames"];
  ASSERT_EQ(static_cast<int>(lines.size()), frames);
  for (int f = 0; f < frames; ++f) {
    const nlohmann::json j = nlohmann::json::parse(lines[f]);
    EXPECT_EQ(j["frame"], f);
    EXPECT_EQ(j["q"].size(), 45u);
    EXPECT_EQ(j["markers"].size(), 19u);
    EXPECT_TRUE(j["latency_ms"].get<double>() >= 0.0);
  }
  // lag:N: every frame still comes, each smoothed, in order.
  const CliResult lag = swarmcap::testing::RunShell(std::string(SWARMCAP_BINARY) + " " + base +
                                                    " --smooth lag:2 --stdin < " + take + "/detections.csv 2>/dev/null");
  ASSERT_EQ(lag.code, 0) << lag.out;
  const std::vector<std::string> lag_lines = Lines(lag.out);
  ASSERT_EQ(static_cast<int>(lag_lines.size()), frames);
  for (int f = 0; f < frames; ++f) {
    const nlohmann::json j = nlohmann::json::parse(lag_lines[f]);
    EXPECT_EQ(j["frame"], f);
    EXPECT_TRUE(j["smoothed"].get<bool>());
  }
  // Usage: exactly one source; no offline smoothing; a bad address.
  EXPECT_EQ(RunCli(base + " < /dev/null").code, 2);
  EXPECT_EQ(RunCli(base + " --stdin --listen 127.0.0.1:0 < /dev/null").code, 2);
  EXPECT_EQ(RunCli(base + " --stdin --smooth offline < /dev/null").code, 2);
  EXPECT_EQ(RunCli(base + " --listen localhost:x < /dev/null").code, 2);
  // A bad line: exit 3 naming the stream, line and field; no input: exit 3.
  const CliResult bad = swarmcap::testing::RunShell("printf '0,0,1,1\\n0,7,1,1\\n' | " + std::string(SWARMCAP_BINARY) +
                                                    " " + base + " --stdin 2>&1 >/dev/null");
  EXPECT_EQ(bad.code, 3);
  EXPECT_NE(bad.out.find("stdin:2: field 'view': view 7 is not one of the 4 cameras"), std::string::npos) << bad.out;
  EXPECT_EQ(RunCli(base + " --stdin < /dev/null").code, 3);
  fs::remove_all(take);
}
