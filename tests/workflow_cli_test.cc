// The command line of whole workflows, run as a user runs it: track
// --frames, the pose parameters' names, info's format names, batch.
#include <filesystem>
#include <fstream>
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

}  // namespace
