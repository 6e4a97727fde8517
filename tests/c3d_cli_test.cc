// `swarmcap info FILE.c3d` and `swarmcap export`, run as a user runs them;
// the files they write are read back with the library's readers.
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "swarmcap/io/bvh.h"
#include "swarmcap/io/c3d.h"
#include "swarmcap/io/marker_export.h"
#include "swarmcap/io/take_files.h"
#include "swarmcap/util/text.h"
#include "tests/cli_testing.h"
#include "tests/testing.h"

namespace swarmcap {
namespace {
namespace fs = std::filesystem;

using Result = swarmcap::testing::CliResult;
using swarmcap::testing::RunCli;

std::string Tmp(const std::string& name) { return swarmcap::testing::FreshTempPath("swarmcap_c3dcli_", name); }

TEST(InfoC3d, SmallFileJson) {
  const Result r = RunCli("info --json " + testing::TestData("c3d/dec_int16.c3d"), false);
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["kind"], "markers");
  EXPECT_EQ(j["format"], "c3d");
  EXPECT_EQ(j["processor"], "dec");
  EXPECT_EQ(j["sample"], "int16");
  EXPECT_EQ(j["frames"], 5);
  EXPECT_EQ(j["first_frame"], 11);
  EXPECT_EQ(j["rate_hz"], 120.0);
  EXPECT_EQ(j["points"], 3);
  EXPECT_EQ(j["markers"], 2);  // the third is "*102"
  EXPECT_EQ(j["labels"][0], "Nick01:LFHD");
  EXPECT_EQ(j["marker_names"][0], "LFHD");
  EXPECT_EQ(j["subjects"][0], "Nick01");
  EXPECT_EQ(j["units"], "mm");
  EXPECT_NEAR(j["missing_pct"].get<double>(), 100.0 / 15.0, 1e-9);
  EXPECT_EQ(j["analog_channels"], 0);
  ASSERT_EQ(j["events"].size(), 2u);
  EXPECT_EQ(j["events"][1]["label"], "Foot Off");
  EXPECT_EQ(j["events"][1]["frame"], 13);  // 0.1 s at 120 Hz, frame 1 at time 0
  // The text form too.
  const Result t = RunCli("info " + testing::TestData("c3d/mips_float.c3d"));
  ASSERT_EQ(t.code, 0) << t.out;
  EXPECT_NE(t.out.find("2 labelled markers"), std::string::npos) << t.out;
}

TEST(InfoC3d, BrokenFileExitsThree) {
  const Result r = RunCli("info " + testing::TestData("c3d/broken_frames.c3d"));
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("broken_frames.c3d: byte"), std::string::npos) << r.out;
  EXPECT_EQ(RunCli("info " + Tmp("absent.c3d")).code, 3);
}

TEST(InfoC3d, SharedRecordings) {
  SWARMCAP_REQUIRE_SHARED_MARKERS(dir);
  const Result r = RunCli("info --json " + dir + "/pycgm_walk_movement_trial.c3d", false);
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["frames"], 323);
  EXPECT_EQ(j["markers"], 39);
  EXPECT_EQ(j["points"], 239);
  EXPECT_EQ(j["unlabelled_points"], 42);
  EXPECT_EQ(j["analog_channels"], 69);
  EXPECT_NEAR(j["missing_pct"].get<double>(), 3.5, 0.05);
  EXPECT_EQ(j["markers_missing_pct"], 0.0);
  const Result s = RunCli("info --json " + dir + "/nimble_squat.c3d", false);
  ASSERT_EQ(s.code, 0) << s.out;
  const auto k = nlohmann::json::parse(s.out);
  EXPECT_EQ(k["markers"], 53);
  EXPECT_EQ(k["subjects"][0], "SehoonVSK35");
  EXPECT_NEAR(k["missing_pct"].get<double>(), 1.7, 0.05);
}

TEST(InfoC3d, MarkerSetMatchIsReportedNotFatal) {
  const Result r = RunCli("info --json " + testing::TestData("c3d/intel_float.c3d") + " --markerset cmu41", false);
  ASSERT_EQ(r.code, 0) << r.out;
  const auto m = nlohmann::json::parse(r.out)["markerset"];
  EXPECT_EQ(m["name"], "cmu41");
  EXPECT_EQ(m["in_set"], nlohmann::json::array({"LFHD", "RFHD"}));
  EXPECT_EQ(m["not_in_set"].size(), 0u);
  EXPECT_EQ(m["set_markers_absent"].size(), 39u);
  const Result v = RunCli("info --json " + testing::TestData("c3d/intel_float.c3d") + " --markerset virtual19", false);
  ASSERT_EQ(v.code, 0) << v.out;
  EXPECT_EQ(nlohmann::json::parse(v.out)["markerset"]["not_in_set"].size(), 2u);
  // A VSK as the set, an unknown set name (exit 2), the VSK itself, and a set printed as JSON.
  const std::string vsk = testing::TestData("vsk/small.vsk");
  const Result w = RunCli("info --json " + testing::TestData("c3d/intel_float.c3d") + " --markerset " + vsk, false);
  ASSERT_EQ(w.code, 0) << w.out;
  EXPECT_EQ(nlohmann::json::parse(w.out)["markerset"]["in_set"], nlohmann::json::array({"LFHD"}));
  EXPECT_EQ(RunCli("info " + testing::TestData("c3d/intel_float.c3d") + " --markerset nosuchset").code, 2);
  const Result k = RunCli("info --json " + vsk, false);
  ASSERT_EQ(k.code, 0) << k.out;
  const auto kj = nlohmann::json::parse(k.out);
  EXPECT_EQ(kj["kind"], "marker-set");
  EXPECT_EQ(kj["markers"].size(), 3u);
  EXPECT_EQ(kj["markers"][0]["segment"], "neck");
  EXPECT_EQ(RunCli("info " + testing::TestData("broken/vsk/unknown_param.vsk")).code, 3);
  const Result p = RunCli("info --markerset plug-in-gait --json", false);
  ASSERT_EQ(p.code, 0) << p.out;
  EXPECT_EQ(nlohmann::json::parse(p.out)["markers"].size(), 39u);
}

TEST(InfoC3d, BuiltinSetsCoverTheSharedRecordings) {
  SWARMCAP_REQUIRE_SHARED_MARKERS(dir);
  const std::pair<const char*, const char*> pairs[] = {{"pycgm_walk_movement_trial.c3d", "plug-in-gait"},
                                                       {"cmu_s02_punch_t05.c3d", "cmu41"},
                                                       {"nimble_squat.c3d", "squat53"},
                                                       {"nimble_squat.c3d", "nimble_SehoonVSK3.vsk"}};
  for (const auto& [file, set] : pairs) {
    SCOPED_TRACE(file);
    const std::string set_arg = std::string(set).find(".vsk") != std::string::npos ? dir + "/" + set : set;
    const Result r = RunCli("info --json " + dir + "/" + file + " --markerset " + set_arg, false);
    ASSERT_EQ(r.code, 0) << r.out;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["markerset"]["in_set"].size(), j["markers"].get<size_t>());
    EXPECT_EQ(j["markerset"]["not_in_set"].size(), 0u) << j["markerset"]["not_in_set"].dump();
    EXPECT_EQ(j["markerset"]["set_markers_absent"].size(), 0u) << j["markerset"]["set_markers_absent"].dump();
  }
}

// A take, its oracle fit, and a track-like folder (markers.csv + summary.json
// with fps + motion.bvh), made once for the export tests.
class Export : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    take_ = new std::string(Tmp("take"));
    fit_ = new std::string(Tmp("fit"));
    track_ = new std::string(Tmp("track"));
    ASSERT_EQ(RunCli("synth --motion builtin:walk --duration-s 1 --seed 3 --out " + *take_).code, 0);
    ASSERT_EQ(RunCli("fit --take " + *take_ + " --out " + *fit_).code, 0);
    fs::create_directories(*track_);
    fs::copy_file(*fit_ + "/markers.csv", *track_ + "/markers.csv");
    fs::copy_file(*take_ + "/subject.bvh", *track_ + "/motion.bvh");
    WriteFileAtomically(*track_ + "/summary.json", "{\"fps\": 50}\n");
  }
  static void TearDownTestSuite() {
    for (std::string* d : {take_, fit_, track_}) {
      fs::remove_all(*d);
      delete d;
    }
  }
  static std::string* take_;
  static std::string* fit_;
  static std::string* track_;
};
std::string* Export::take_ = nullptr;
std::string* Export::fit_ = nullptr;
std::string* Export::track_ = nullptr;

TEST_F(Export, TrcParsesBackWithTheNumbers) {
  const MarkerTrack truth = ReadMarkerCsv(*fit_ + "/markers.csv");
  for (const char* units : {"mm", "m"}) {
    SCOPED_TRACE(units);
    const std::string out = Tmp(std::string("est_") + units + ".trc");
    const Result r = RunCli("export --estimate " + *fit_ + " --format trc --units " + units + " --out " + out);
    ASSERT_EQ(r.code, 0) << r.out;
    const std::string text = ReadFileToString(out);
    const MarkerTable t = ParseTrc(text, out);
    EXPECT_EQ(t.fps, 25.0);  // the fit folder's take
    ASSERT_EQ(t.rows(), truth.size());
    ASSERT_EQ(t.names.size(), static_cast<size_t>(kNumMarkers));
    EXPECT_EQ(t.names[0], "pelvis");
    EXPECT_EQ(t.first_frame, truth.frames[0]);
    double worst = 0;
    for (int r2 = 0; r2 < t.rows(); ++r2) worst = std::max(worst, (t.positions[r2] - truth.positions[r2]).cwiseAbs().maxCoeff());
    EXPECT_LT(worst, 1e-8);
    // OpenSim's reader: line 2 keys, line 3 the values, Units as asked; no
    // data row has a trailing tab; Time of row 2 = 1 / 25 s.
    const auto lines = SplitLines(text);
    EXPECT_EQ(lines[1], "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames");
    const std::string n = std::to_string(truth.size());
    EXPECT_EQ(lines[2], "25\t25\t" + n + "\t19\t" + units + "\t25\t" + std::to_string(truth.frames[0] + 1) + "\t" + n);
    EXPECT_EQ(SplitDelimited(lines[5], '\t').size(), 2u + 3u * kNumMarkers);
    EXPECT_EQ(SplitDelimited(lines[6], '\t')[1], "0.04000000");
    // Re-export over our own file: fine; over a foreign file: exit 2 unless --force.
    EXPECT_EQ(RunCli("export --estimate " + *track_ + " --format trc --units " + std::string(units) + " --out " + out).code, 0);
    fs::remove(out);
  }
}

TEST_F(Export, C3dReadsBackEqualToMarkersCsv) {
  const MarkerTrack truth = ReadMarkerCsv(*track_ + "/markers.csv");
  const std::string out = Tmp("est.c3d");
  const Result r = RunCli("export --estimate " + *track_ + " --out " + out);  // format from the extension
  ASSERT_EQ(r.code, 0) << r.out;
  const C3dData c = ReadC3d(out);
  EXPECT_EQ(c.rate_hz, 50.0);
  EXPECT_EQ(c.units, "mm");
  EXPECT_EQ(c.num_frames, truth.size());
  EXPECT_EQ(c.first_frame, truth.frames[0] + 1);
  ASSERT_EQ(c.num_points, kNumMarkers);
  EXPECT_EQ(c.labels[1], "neck");
  double worst_mm = 0;
  for (int f = 0; f < c.num_frames; ++f) {
    for (int m = 0; m < kNumMarkers; ++m) {
      ASSERT_FALSE(c.Missing(f, m));
      for (int k = 0; k < 3; ++k) {
        worst_mm = std::max(worst_mm, std::abs(c.xyz[3 * c.Index(f, m) + k] - 1000.0 * truth.positions[f](k, m)));
      }
    }
  }
  EXPECT_LT(worst_mm, 1e-3);  // float precision at metres-scale coordinates in mm
  EXPECT_TRUE(IsSwarmcapC3d(out));
  EXPECT_EQ(RunCli("export --estimate " + *track_ + " --out " + out).code, 0);  // ours: replaced
  fs::remove(out);
}

TEST_F(Export, CsvAndBvh) {
  const std::string csv = Tmp("est.csv");
  ASSERT_EQ(RunCli("export --estimate " + *track_ + " --format csv --out " + csv).code, 0);
  const auto lines = SplitLines(ReadFileToString(csv));
  EXPECT_TRUE(StartsWith(lines[0], "frame,time,pelvis_x,pelvis_y,pelvis_z,neck_x"));
  EXPECT_EQ(SplitDelimited(lines[2], ',')[1], "0.02000000");  // 50 fps
  const std::string bvh = Tmp("est.bvh");
  ASSERT_EQ(RunCli("export --estimate " + *track_ + " --bvh-units cm --out " + bvh).code, 0);
  MotionReadOptions cm;
  cm.units = "cm";
  MotionReadOptions m;
  m.units = "m";
  const MotionClip a = ReadBvh(bvh, cm);
  const MotionClip b = ReadBvh(*track_ + "/motion.bvh", m);
  ASSERT_EQ(a.skeleton.joints.size(), b.skeleton.joints.size());
  EXPECT_NEAR(a.skeleton.RestHeight(), b.skeleton.RestHeight(), 1e-5);
  EXPECT_NE(ReadFileToString(bvh), ReadFileToString(*track_ + "/motion.bvh"));
  // A fit folder has no motion.bvh: exit 3.
  EXPECT_EQ(RunCli("export --estimate " + *fit_ + " --format bvh --out " + Tmp("none.bvh")).code, 3);
  fs::remove(csv);
  fs::remove(bvh);
}

TEST_F(Export, ForeignOutputRefusedUnlessForce) {
  for (const char* ext : {"trc", "c3d", "csv", "bvh"}) {
    SCOPED_TRACE(ext);
    const std::string out = Tmp(std::string("foreign.") + ext);
    WriteFileAtomically(out, "somebody else's file\n");
    const Result r = RunCli("export --estimate " + *track_ + " --out " + out);
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_EQ(ReadFileToString(out), "somebody else's file\n");
    EXPECT_EQ(RunCli("export --estimate " + *track_ + " --force --out " + out).code, 0);
    EXPECT_NE(ReadFileToString(out), "somebody else's file\n");
    fs::remove(out);
  }
}

TEST_F(Export, BadInputExitsThree) {
  const std::string bad = Tmp("bad_estimate");
  fs::create_directories(bad);
  WriteFileAtomically(bad + "/summary.json", "{\"fps\": 25}");
  WriteFileAtomically(bad + "/markers.csv", "frame,marker,x,y,z\n0,pelvis,1,2\n");
  const std::string out = Tmp("bad.trc");
  Result r = RunCli("export --estimate " + bad + " --format trc --out " + out);
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("markers.csv:2"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(out));
  WriteFileAtomically(bad + "/summary.json", "{not json");
  EXPECT_EQ(RunCli("export --estimate " + bad + " --format trc --out " + out).code, 3);
  EXPECT_EQ(RunCli("export --estimate " + Tmp("no_such_dir") + " --format trc --out " + out).code, 3);
  EXPECT_EQ(RunCli("export --estimate " + bad + " --out " + Tmp("x.txt")).code, 2);  // no format
  fs::remove_all(bad);
}

}  // namespace
}  // namespace swarmcap
