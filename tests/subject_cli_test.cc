// `swarmcap subject` run as a user runs it.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "swarmcap/io/bvh.h"
#include "swarmcap/io/c3d.h"
#include "swarmcap/subject/subject.h"
#include "tests/cli_testing.h"
#include "tests/recording_fixture.h"
#include "tests/testing.h"

namespace swarmcap {
namespace {

namespace fs = std::filesystem;
using testing::FreshTempPath;
using testing::RunCli;

// A recording of frames 101..220 moving every joint, plus one label the
// set does not have.
std::string WriteRecording(const std::string& dir) {
  testing::TestRecording r;
  r.first_swaying_param = 3;
  r.amplitude = 0.4;
  r.extra_labels = {"Kim:EXTRA"};
  r.extra_mm = [](int, int) { return Eigen::Vector3d(1, 2, 3); };
  return testing::WriteTestRecording(dir, r);
}

TEST(SubjectCliTest, CalibratesFromAC3dAndWritesTheSubjectFolder) {
  const std::string dir = FreshTempPath("subject_cli_", "cal");
  const std::string c3d = WriteRecording(dir);
  const std::string out = dir + "/subject";
  const auto r = RunCli("subject --c3d " + c3d + " --frames 101:201 --out " + out);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("LKNE"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("EXTRA"), std::string::npos) << r.out;  // the warning
  const Subject s = ReadSubjectJson(out + "/subject.json");
  EXPECT_EQ(s.name, "Kim");
  EXPECT_EQ(s.marker_set, "plug-in-gait");
  EXPECT_EQ(s.frame_begin, 101);
  EXPECT_EQ(s.frame_end, 201);
  EXPECT_EQ(s.lab_up_axis, "+y");
  EXPECT_LT(s.rms_mm, 1.0);
  ASSERT_EQ(s.unmatched_labels.size(), 1u);
  EXPECT_EQ(s.unmatched_labels[0], "EXTRA");
  const MotionClip bvh = ReadBvh(out + "/subject.bvh");
  EXPECT_EQ(bvh.motion.num_frames(), 1);
  EXPECT_NEAR(bvh.skeleton.RestHeight(), SubjectSkeleton(s).RestHeight(), 1e-4);
  // Again into its own folder: fine. Into a folder of the user's: refused.
  EXPECT_EQ(RunCli("subject --c3d " + c3d + " --out " + out + " --quiet").code, 0);
  const std::string mine = dir + "/mine";
  fs::create_directories(mine);
  std::ofstream(mine + "/notes.txt") << "keep";
  const auto refused = RunCli("subject --c3d " + c3d + " --out " + mine);
  EXPECT_EQ(refused.code, 2) << refused.out;
  EXPECT_NE(refused.out.find("--force"), std::string::npos) << refused.out;
  EXPECT_TRUE(fs::exists(mine + "/notes.txt"));
  fs::remove_all(dir);
}

TEST(SubjectCliTest, UsageAndInputErrors) {
  const std::string dir = FreshTempPath("subject_cli_", "err");
  const std::string c3d = WriteRecording(dir);
  // Frames outside the file (its frames are 101..220).
  auto r = RunCli("subject --c3d " + c3d + " --frames 1:50 --out " + dir + "/o1");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("101"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir + "/o1"));
  EXPECT_EQ(RunCli("subject --out " + dir + "/o2").code, 2);
  EXPECT_EQ(RunCli("subject --c3d " + c3d + " --max-frames 0 --out " + dir + "/o3").code, 2);
  // A broken C3D: exit 3, the file named, nothing written.
  std::ofstream(dir + "/broken.c3d") << "not a c3d file at all";
  r = RunCli("subject --c3d " + dir + "/broken.c3d --out " + dir + "/o4");
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("broken.c3d"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir + "/o4"));
  // A marker set that names none of the labels: exit 3 naming --markerset.
  r = RunCli("subject --c3d " + c3d + " --markerset virtual19 --out " + dir + "/o5");
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("--markerset"), std::string::npos) << r.out;
  fs::remove_all(dir);
}

TEST(SubjectCliTest, ImportsTheSharedVsk) {
  const std::string markers = testing::SharedMarkersDir();
  if (markers.empty()) GTEST_SKIP() << "../shared/data/markers not found";
  const std::string out = FreshTempPath("subject_cli_", "vsk");
  const auto r = RunCli("subject --vsk " + markers + "/nimble_SehoonVSK3.vsk --out " + out);
  ASSERT_EQ(r.code, 0) << r.out;
  const Subject s = ReadSubjectJson(out + "/subject.json");
  EXPECT_EQ(s.method, "imported");
  EXPECT_EQ(s.markers.size(), 53u);
  fs::remove_all(out);
}

}  // namespace
}  // namespace swarmcap
