// `swarmcap synth --markers` run as a user runs it: the take's files, the
// errors, the output-folder rule, and the verbs that refuse or describe it.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "swarmcap/io/c3d.h"
#include "swarmcap/io/marker_take.h"
#include "swarmcap/util/text.h"
#include "tests/cli_testing.h"
#include "tests/testing.h"

namespace swarmcap {
namespace {

namespace fs = std::filesystem;
using testing::FreshTempPath;
using testing::RunCli;

// A Z-up recording (mm, 120 Hz, 24 frames): four head and leg markers, a
// gap in LKNE at frame 6, and one unlabelled point.
std::string WriteRecording(const std::string& dir, bool labelled = true) {
  C3dData c;
  c.rate_hz = 120.0;
  c.units = "mm";
  c.first_frame = 1;
  c.num_frames = 24;
  c.labels = {"Ann:LFHD", "Ann:RFHD", "Ann:LKNE", "Ann:LANK", "*3"};
  if (!labelled) c.labels = {"*1", "*2", "", "*4", "*5"};
  c.num_points = 5;
  c.descriptions.assign(5, "");
  c.AllocateSamples();
  const double z[5] = {1700, 1700, 500, 80, 1000};
  for (int f = 0; f < c.num_frames; ++f) {
    for (int p = 0; p < 5; ++p) {
      const size_t s = c.Index(f, p);
      c.xyz[3 * s] = static_cast<float>(100.0 * p + 4.0 * f);
      c.xyz[3 * s + 1] = static_cast<float>(50.0 * (p % 2) + 10.0 * f);
      c.xyz[3 * s + 2] = static_cast<float>(z[p]);
      c.residual[s] = 1.0f;
      c.camera_mask[s] = 1;
    }
  }
  c.SetMissing(6, 2);
  fs::create_directories(dir);
  const std::string path = dir + (labelled ? "/trial.c3d" : "/ghosts.c3d");
  WriteC3d(c, path);
  return path;
}

long DataRows(const std::string& path) {
  return static_cast<long>(SplitLines(ReadFileToString(path)).size()) - 1;
}

TEST(MarkerSynthCliTest, WritesTheTakeAndTheOtherVerbsKnowIt) {
  const std::string dir = FreshTempPath("marker_synth_cli_", "take");
  const std::string c3d = WriteRecording(dir);
  const std::string out = dir + "/take";
  auto r = RunCli("synth --markers " + c3d + " --fps 60 --detection-rate 0.9 --seed 3 --out " + out);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("4 labelled markers"), std::string::npos) << r.out;
  for (const char* f : {"take.json", "cameras.json", "detections.csv", "detection_labels.csv", "truth.csv",
                        "points.csv", "point_labels.csv"}) {
    EXPECT_TRUE(fs::exists(out + "/" + f)) << f;
  }
  EXPECT_FALSE(fs::exists(out + "/subject.bvh"));
  const nlohmann::json j = nlohmann::json::parse(ReadFileToString(out + "/take.json"));
  EXPECT_EQ(j["markers"]["model"], "recorded");
  EXPECT_EQ(j["markers"]["labels"], nlohmann::json({"LFHD", "RFHD", "LKNE", "LANK"}));
  EXPECT_EQ(j["frames"], 12);  // 24 frames at 120 Hz -> 60 fps
  EXPECT_EQ(j["placement"]["lab_up_axis"], "+z");
  EXPECT_EQ(j["synthesis"]["seed"], 3);
  // Row counts agree: one label per detection and per point.
  EXPECT_EQ(DataRows(out + "/detection_labels.csv"), DataRows(out + "/detections.csv"));
  EXPECT_EQ(DataRows(out + "/point_labels.csv"), DataRows(out + "/points.csv"));
  // 12 frames x 4 markers - LKNE at 60 fps frame 3 (source frame 6); points add the unlabelled one.
  EXPECT_EQ(DataRows(out + "/truth.csv"), 12 * 4 - 1);
  EXPECT_EQ(DataRows(out + "/points.csv"), 12 * 5 - 1);
  const MarkerTake t = ReadMarkerTake(out);
  EXPECT_FALSE(t.truth.positions[3].col(2).allFinite());
  // The same command again: the same files (the seed decides).
  const std::string again = dir + "/again";
  ASSERT_EQ(RunCli("synth --markers " + c3d + " --fps 60 --detection-rate 0.9 --seed 3 --out " + again).code,
            0);
  EXPECT_EQ(ReadFileToString(out + "/detections.csv"), ReadFileToString(again + "/detections.csv"));
  EXPECT_EQ(ReadFileToString(out + "/points.csv"), ReadFileToString(again + "/points.csv"));
  // track (19-marker model) refuses it, saying a subject is needed; info describes it.
  r = RunCli("track --take " + out + " --out " + dir + "/track");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("subject"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir + "/track/poses.csv"));
  r = RunCli("info --json " + out, false);
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json info = nlohmann::json::parse(r.out);
  EXPECT_EQ(info["kind"], "take");
  EXPECT_EQ(info["markers"]["count"], 4);
  EXPECT_EQ(info["points"], 12 * 5 - 1);
  // Its own folder again: fine; a folder of the user's: refused.
  EXPECT_EQ(RunCli("synth --markers " + c3d + " --out " + out).code, 0);
  const std::string mine = dir + "/mine";
  fs::create_directories(mine);
  std::ofstream(mine + "/notes.txt") << "keep";
  r = RunCli("synth --markers " + c3d + " --out " + mine);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--force"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(mine + "/take.json"));
  fs::remove_all(dir);
}

TEST(MarkerSynthCliTest, ErrorsLeaveNothingBehind) {
  const std::string dir = FreshTempPath("marker_synth_cli_", "err");
  const std::string c3d = WriteRecording(dir);
  // A broken C3D: exit 3 naming it.
  std::ofstream(dir + "/broken.c3d") << "not a c3d file at all";
  auto r = RunCli("synth --markers " + dir + "/broken.c3d --out " + dir + "/o1");
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("broken.c3d"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir + "/o1"));
  // No labelled marker: exit 3 naming POINT:LABELS.
  r = RunCli("synth --markers " + WriteRecording(dir, false) + " --out " + dir + "/o2");
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("POINT:LABELS"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir + "/o2"));
  // Bad flags: exit 2, nothing written.
  for (const std::string& bad : std::vector<std::string>{" --place centre", " --fps 0", " --views 0,99",
                                                         " --truth model", " --motion builtin:walk",
                                                         " --frames 50:60", " --rig " + dir + "/none.toml"}) {
    r = RunCli("synth --markers " + c3d + bad + " --out " + dir + "/o3");
    EXPECT_EQ(r.code, 2) << bad << ": " << r.out;
    EXPECT_FALSE(fs::exists(dir + "/o3")) << bad;
  }
  EXPECT_EQ(RunCli("synth --place none --motion builtin:walk --out " + dir + "/o4").code, 2);
  r = RunCli("synth --markers " + c3d + " --markerset nosuchset --out " + dir + "/o6");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("plug-in-gait"), std::string::npos) << r.out;  // the known sets listed
  EXPECT_FALSE(fs::exists(dir + "/o6"));
  // A marker set given: recorded in take.json; one without head and leg markers finds no up axis and says so.
  r = RunCli("synth --markers " + c3d + " --markerset virtual19 --out " + dir + "/o7");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("up axis"), std::string::npos) << r.out;
  const nlohmann::json j = nlohmann::json::parse(ReadFileToString(dir + "/o7/take.json"));
  EXPECT_EQ(j["markers"]["marker_set"], "virtual19");
  EXPECT_EQ(j["markers"]["unmatched_labels"].size(), 4u);
  EXPECT_EQ(j["placement"]["lab_up_axis_found"], false);
  EXPECT_EQ(RunCli("synth --markers " + dir + "/absent.c3d --out " + dir + "/o5").code, 3);
  EXPECT_FALSE(fs::exists(dir + "/o5"));
  fs::remove_all(dir);
}

TEST(MarkerSynthCliTest, SharedSquatOnTheQualisysRig) {
  SWARMCAP_REQUIRE_SHARED_MARKERS(markers);
  SWARMCAP_REQUIRE_SHARED_MOCAP(mocap);
  const std::string out = FreshTempPath("marker_synth_cli_", "squat");
  const auto r = RunCli("synth --markers " + markers + "/nimble_squat.c3d --frames 0:120 --rig " + mocap +
                        "/calib_pose2sim_4cam_qualisys.qca.txt --out " + out);
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(ReadFileToString(out + "/take.json"));
  EXPECT_EQ(j["markers"]["count"], 53);
  EXPECT_EQ(j["markers"]["marker_set"], "squat53");
  EXPECT_EQ(j["placement"]["lab_up_axis"], "+y");
  EXPECT_EQ(j["placement"]["rig_up_axis"], "+z");
  EXPECT_EQ(j["views"].size(), 4u);
  EXPECT_TRUE(j["synthesis"]["cameras_not_seeing_subject"].empty());
  fs::remove_all(out);
}

}  // namespace
}  // namespace swarmcap
