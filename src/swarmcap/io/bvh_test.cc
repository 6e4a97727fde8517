#include "swarmcap/io/bvh.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include <unistd.h>

#include "swarmcap/geometry/rotation.h"
#include "swarmcap/io/asf_amc.h"
#include "swarmcap/io/motion_io.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"
#include "tests/testing.h"

namespace swarmcap {
namespace {

using testing::TestData;

constexpr double kCm = 0.01;

double MaxPositionDifference(const std::vector<Eigen::Matrix3Xd>& a,
                             const std::vector<Eigen::Matrix3Xd>& b) {
  EXPECT_EQ(a.size(), b.size());
  double worst = 0;
  for (size_t f = 0; f < std::min(a.size(), b.size()); ++f) {
    EXPECT_EQ(a[f].cols(), b[f].cols());
    if (a[f].cols() != b[f].cols()) return 1e300;
    worst = std::max(worst, (a[f] - b[f]).cwiseAbs().maxCoeff());
  }
  return worst;
}

// World positions of each joint by name, so that clips whose joints are in a
// different order can be compared.
std::map<std::string, Eigen::Vector3d> PositionsByName(const MotionClip& clip, int frame) {
  auto pos = SkeletonJointPositions(clip.skeleton, clip.motion);
  std::map<std::string, Eigen::Vector3d> out;
  for (size_t j = 0; j < clip.skeleton.joints.size(); ++j) {
    out[clip.skeleton.joints[j].name] = pos[frame].col(static_cast<Eigen::Index>(j));
  }
  return out;
}

TEST(Bvh, ReadsSimpleSampleHierarchy) {
  MotionClip clip = ReadBvh(TestData("bvh/simple.bvh"));
  const Skeleton& s = clip.skeleton;
  ASSERT_EQ(s.joints.size(), 5u);
  EXPECT_EQ(s.name, "simple");
  EXPECT_EQ(s.joints[0].name, "Hips");
  EXPECT_EQ(s.joints[1].name, "Spine");
  EXPECT_EQ(s.joints[2].name, "Head");
  EXPECT_EQ(s.joints[3].name, "LeftUpLeg");
  EXPECT_EQ(s.joints[4].name, "LeftLeg");
  EXPECT_EQ(s.joints[0].parent, -1);
  EXPECT_EQ(s.joints[1].parent, 0);
  EXPECT_EQ(s.joints[2].parent, 1);
  EXPECT_EQ(s.joints[3].parent, 0);
  EXPECT_EQ(s.joints[4].parent, 3);
  EXPECT_EQ(s.num_channels, 17);
  EXPECT_EQ(s.joints[0].first_channel, 0);
  EXPECT_EQ(s.joints[1].first_channel, 6);
  EXPECT_EQ(s.joints[2].first_channel, 9);
  EXPECT_EQ(s.joints[3].first_channel, 12);
  EXPECT_EQ(s.joints[4].first_channel, 16);
  EXPECT_EQ(s.joints[0].channels,
            (std::vector<Channel>{Channel::kXposition, Channel::kYposition, Channel::kZposition,
                                  Channel::kZrotation, Channel::kXrotation, Channel::kYrotation}));
  EXPECT_EQ(s.joints[0].rotation_order, (std::vector<int>{3, 4, 5}));
  EXPECT_EQ(s.joints[2].channels, (std::vector<Channel>{Channel::kYrotation, Channel::kXrotation,
                                                        Channel::kZrotation}));
  EXPECT_EQ(s.joints[3].rotation_order, (std::vector<int>{1, 2, 3}));
  EXPECT_TRUE(s.joints[0].offset.isApprox(Eigen::Vector3d(0, 0.9, 0)));
  EXPECT_TRUE(s.joints[4].offset.isApprox(Eigen::Vector3d(0, -0.45, 0)));
  ASSERT_TRUE(s.joints[2].end_site.has_value());
  EXPECT_TRUE(s.joints[2].end_site->isApprox(Eigen::Vector3d(0, 0.2, 0)));
  EXPECT_FALSE(s.joints[0].end_site.has_value());
  EXPECT_TRUE(s.joints[0].axis.isIdentity());
  // LeftUpLeg's Yposition channel replaces its OFFSET y for the skeleton too:
  // the clip mean (0 + 5 - 2.5) / 3 cm, which lifts the legs: the rest height
  // is 0.9 m above the root plus 0.9 m - 0.83 cm below it.
  EXPECT_NEAR(s.joints[3].offset.y(), 2.5 / 3 * kCm, 1e-15);
  EXPECT_NEAR(s.joints[3].offset.x(), 0.10, 1e-15);
  EXPECT_NEAR(s.RestHeight(), 0.9 + 0.9 - 2.5 / 3 * kCm, 1e-12);
}

TEST(Bvh, ReadsSimpleSampleMotionAndGuessesCentimetres) {
  MotionClip clip = ReadBvh(TestData("bvh/simple.bvh"));
  EXPECT_EQ(clip.motion.num_frames(), 3);
  EXPECT_DOUBLE_EQ(clip.motion.frame_time_s, 0.04);
  EXPECT_EQ(clip.info.format, "bvh");
  EXPECT_EQ(clip.info.family, "generic");
  EXPECT_DOUBLE_EQ(clip.info.metres_per_unit, 0.01);
  EXPECT_TRUE(StartsWith(clip.info.units_source, "guessed")) << clip.info.units_source;
  EXPECT_NE(clip.info.units_source.find("cm"), std::string::npos) << clip.info.units_source;
  EXPECT_FALSE(clip.info.first_frame_is_tpose);
  const Eigen::MatrixXd& v = clip.motion.values;
  EXPECT_NEAR(v(1, 0), 5 * kCm, 1e-15);           // Xposition, metres
  EXPECT_NEAR(v(2, 1), 88.25 * kCm, 1e-15);       // Yposition
  EXPECT_NEAR(v(1, 3), DegToRad(90), 1e-15);      // Zrotation, radians
  EXPECT_NEAR(v(2, 16), DegToRad(-130), 1e-15);   // LeftLeg Xrotation
  EXPECT_NEAR(v(2, 12), -2.5 * kCm, 1e-15);       // LeftUpLeg Yposition
}

TEST(Bvh, ForwardKinematicsFollowsFileChannelOrder) {
  MotionClip clip = ReadBvh(TestData("bvh/simple.bvh"));
  auto pos = SkeletonJointPositions(clip.skeleton, clip.motion);
  // Frame 1 by hand: Hips at (5, 91, -2) cm, R = Rz(90) Rx(0) Ry(0).
  const Eigen::Vector3d hips(0.05, 0.91, -0.02);
  const Eigen::Matrix3d r_hips = AxisRotation(2, DegToRad(90));
  EXPECT_TRUE(pos[1].col(0).isApprox(hips, 1e-12));
  const Eigen::Vector3d spine = hips + r_hips * Eigen::Vector3d(0, 0.1, 0);
  EXPECT_TRUE(pos[1].col(1).isApprox(spine, 1e-12));
  // Spine: CHANNELS Xrotation Yrotation Zrotation = 90 90 0 -> Rx(90) Ry(90).
  const Eigen::Matrix3d r_spine = AxisRotation(0, DegToRad(90)) * AxisRotation(1, DegToRad(90));
  const Eigen::Vector3d head = spine + r_hips * r_spine * Eigen::Vector3d(0, 0.6, 0);
  EXPECT_LT((pos[1].col(2) - head).norm(), 1e-12);
  // The other product order would put the head elsewhere.
  const Eigen::Matrix3d r_wrong = AxisRotation(1, DegToRad(90)) * AxisRotation(0, DegToRad(90));
  EXPECT_GT((pos[1].col(2) - (spine + r_hips * r_wrong * Eigen::Vector3d(0, 0.6, 0))).norm(),
            0.1);
}

TEST(Bvh, PositionChannelOnAnyJointReplacesOffsetComponent) {
  MotionClip clip = ReadBvh(TestData("bvh/simple.bvh"));
  auto pos = SkeletonJointPositions(clip.skeleton, clip.motion);
  // Frame 2: LeftUpLeg has Yposition -2.5 cm replacing OFFSET y (0); x stays 10.
  Eigen::VectorXd frame = clip.motion.values.row(2).transpose();
  Eigen::Isometry3d local = JointLocalTransform(clip.skeleton.joints[3], frame);
  EXPECT_TRUE(local.translation().isApprox(Eigen::Vector3d(0.10, -0.025, 0), 1e-12));
  // The root's position channels replace its whole OFFSET (0, 90, 0).
  EXPECT_TRUE(pos[2].col(0).isApprox(Eigen::Vector3d(-0.015, 0.8825, 0.03), 1e-12));
}

TEST(Bvh, CrlfTabsAndMixedSpacingReadTheSame) {
  MotionClip a = ReadBvh(TestData("bvh/simple.bvh"));
  MotionClip b = ReadBvh(TestData("bvh/simple_crlf_tabs.bvh"));
  ASSERT_EQ(a.skeleton.joints.size(), b.skeleton.joints.size());
  for (size_t j = 0; j < a.skeleton.joints.size(); ++j) {
    EXPECT_EQ(a.skeleton.joints[j].name, b.skeleton.joints[j].name);
    EXPECT_EQ(a.skeleton.joints[j].channels, b.skeleton.joints[j].channels);
    EXPECT_TRUE(a.skeleton.joints[j].offset.isApprox(b.skeleton.joints[j].offset));
  }
  EXPECT_EQ(a.motion.values, b.motion.values);
}

TEST(Bvh, UnitsOptionOverridesGuess) {
  MotionReadOptions options;
  options.units = "m";
  MotionClip clip = ReadBvh(TestData("bvh/simple.bvh"), options);
  EXPECT_DOUBLE_EQ(clip.info.metres_per_unit, 1.0);
  EXPECT_TRUE(StartsWith(clip.info.units_source, "flag")) << clip.info.units_source;
  EXPECT_TRUE(clip.skeleton.joints[0].offset.isApprox(Eigen::Vector3d(0, 90, 0)));
  EXPECT_NEAR(clip.motion.values(1, 0), 5.0, 1e-15);
  EXPECT_NEAR(clip.motion.values(1, 3), DegToRad(90), 1e-15);  // angles unchanged
  options.units = "furlong";
  EXPECT_THROW(ReadBvh(TestData("bvh/simple.bvh"), options), UsageError);
}

// A tiny hierarchy with the given joint names chained under the root.
std::string ChainBvh(const std::vector<std::string>& names, double step_units,
                     const std::vector<std::string>& frames) {
  std::string t = "HIERARCHY\nROOT " + names[0] +
                  "\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation "
                  "Yrotation Xrotation\n";
  for (size_t i = 1; i < names.size(); ++i) {
    t += "JOINT " + names[i] + "\n{\nOFFSET 0 " + std::to_string(-step_units) +
         " 0\nCHANNELS 3 Zrotation Yrotation Xrotation\n";
  }
  t += "End Site\n{\nOFFSET 0 " + std::to_string(-step_units) + " 0\n}\n";
  for (size_t i = 0; i < names.size(); ++i) t += "}\n";
  t += "MOTION\nFrames: " + std::to_string(frames.size()) + "\nFrame Time: 0.0083333\n";
  for (const auto& f : frames) t += f + "\n";
  return t;
}

std::string Row(int num_channels, double fill, const std::map<int, double>& set = {}) {
  std::ostringstream ss;
  for (int c = 0; c < num_channels; ++c) {
    if (c) ss << ' ';
    auto it = set.find(c);
    ss << (it != set.end() ? it->second : fill);
  }
  return ss.str();
}

const std::vector<std::string> kCmuNames = {"Hips",   "LowerBack", "LHipJoint", "RHipJoint",
                                            "LThumb", "RThumb",    "Neck1"};

TEST(Bvh, DetectsCmuFamilyAndItsUnit) {
  // 7 joints * 5.0 units = 35 units tall -> 1.98 m in cmu units.
  const int nc = 6 + 3 * 6;
  std::string text = ChainBvh(kCmuNames, 5.0, {Row(nc, 0.5), Row(nc, 1.5)});
  MotionClip clip = ParseBvh(text, "x.bvh");
  EXPECT_EQ(clip.info.family, "cmu");
  EXPECT_NEAR(clip.info.metres_per_unit, 0.0254 / 0.45, 1e-15);
  EXPECT_NE(clip.info.units_source.find("cmu"), std::string::npos) << clip.info.units_source;
  EXPECT_FALSE(clip.info.first_frame_is_tpose);
}

TEST(Bvh, DetectsCmuCalibrationTPose) {
  const int nc = 6 + 3 * 6;
  // cgspeed style: whole degrees, mostly 0, a few +-21; later frames are real.
  std::string tpose = Row(nc, 0, {{0, 10.4}, {1, 16.7}, {2, -30.1}, {9, -21}, {12, 21}});
  std::string real = Row(nc, 3.25);
  MotionClip clip = ParseBvh(ChainBvh(kCmuNames, 5.0, {tpose, real, real}), "x.bvh");
  EXPECT_TRUE(clip.info.first_frame_is_tpose);
  EXPECT_EQ(clip.motion.num_frames(), 3);  // the frame is kept
  // All zero also counts.
  clip = ParseBvh(ChainBvh(kCmuNames, 5.0, {Row(nc, 0), real}), "x.bvh");
  EXPECT_TRUE(clip.info.first_frame_is_tpose);
  // Not when every frame looks alike.
  clip = ParseBvh(ChainBvh(kCmuNames, 5.0, {Row(nc, 0), Row(nc, 0)}), "x.bvh");
  EXPECT_FALSE(clip.info.first_frame_is_tpose);
  // Only for the cmu family.
  clip = ParseBvh(ChainBvh({"a", "b", "c", "d", "e", "f", "g"}, 5.0, {Row(nc, 0), real}), "x.bvh");
  EXPECT_FALSE(clip.info.first_frame_is_tpose);
}

TEST(Bvh, DetectsAccadAndCmuMrlFamiliesAsCentimetres) {
  const int nc = 6 + 3 * 5;
  MotionClip accad = ParseBvh(
      ChainBvh({"Hips", "ToSpine", "Spine", "Spine1", "LeftUpLeg", "LeftLeg"}, 30.0,
               {Row(nc, 1)}),
      "a.bvh");
  EXPECT_EQ(accad.info.family, "accad");
  EXPECT_DOUBLE_EQ(accad.info.metres_per_unit, 0.01);
  MotionClip mrl = ParseBvh(
      ChainBvh({"pelvis", "lfemur", "ltibia", "rfemur", "rtibia", "lfoot"}, 30.0, {Row(nc, 1)}),
      "m.bvh");
  EXPECT_EQ(mrl.info.family, "cmumrl");
  EXPECT_DOUBLE_EQ(mrl.info.metres_per_unit, 0.01);
}

TEST(Bvh, GenericUnitGuessPicksPlausibleHeight) {
  const int nc = 6 + 3 * 3;
  const std::vector<std::string> names = {"a", "b", "c", "d"};
  struct Case {
    double step;
    double mpu;
  } cases[] = {{0.4, 1.0}, {40, 0.01}, {400, 0.001}, {17, 0.0254}, {8, 0.0254 / 0.45}};
  for (const Case& c : cases) {
    MotionClip clip = ParseBvh(ChainBvh(names, c.step, {Row(nc, 0)}), "g.bvh");
    EXPECT_EQ(clip.info.family, "generic");
    EXPECT_DOUBLE_EQ(clip.info.metres_per_unit, c.mpu) << "step " << c.step << ": "
                                                       << clip.info.units_source;
  }
}

TEST(Bvh, AcceptsLooseButValidSyntax) {
  // Lower-case keywords, braces on the keyword's line, blank lines, a joint
  // without channels, '+' signs, a frame time without leading zero.
  const std::string text =
      "\n  hierarchy\nroot Root {\n offset 1 2 3\n channels 3 xposition yposition zposition\n"
      " joint Child { offset 0 1 0\n }\n}\n\nmotion\nframes: 2\nframe time: .5\n"
      "+1 2 3e0\n\n4 5 6\n\n";
  MotionClip clip = ParseBvh(text, "loose.bvh", MotionReadOptions{"m", "", 120});
  ASSERT_EQ(clip.skeleton.joints.size(), 2u);
  EXPECT_TRUE(clip.skeleton.joints[1].channels.empty());
  EXPECT_FALSE(clip.skeleton.joints[1].end_site.has_value());
  EXPECT_EQ(clip.motion.num_frames(), 2);
  EXPECT_DOUBLE_EQ(clip.motion.frame_time_s, 0.5);
  EXPECT_DOUBLE_EQ(clip.motion.values(0, 0), 1.0);
  EXPECT_DOUBLE_EQ(clip.motion.values(1, 2), 6.0);
}

// ---------------------------------------------------------------- errors

struct BrokenCase {
  const char* file;
  int line;
  const char* field;
  std::vector<const char*> message_parts;
};

void PrintTo(const BrokenCase& c, std::ostream* os) { *os << c.file; }

class BvhBroken : public ::testing::TestWithParam<BrokenCase> {};

TEST_P(BvhBroken, NamesLineAndField) {
  const BrokenCase& c = GetParam();
  const std::string path = TestData(std::string("broken/bvh/") + c.file);
  ASSERT_TRUE(std::filesystem::exists(path)) << path;
  try {
    ReadBvh(path);
    FAIL() << "no error for " << c.file;
  } catch (const InputError& e) {
    EXPECT_EQ(e.where().file, path);
    EXPECT_EQ(e.where().line, c.line) << e.what();
    EXPECT_EQ(e.where().field, c.field) << e.what();
    for (const char* part : c.message_parts) {
      EXPECT_NE(e.message().find(part), std::string::npos)
          << "'" << part << "' not in: " << e.what();
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    Files, BvhBroken,
    ::testing::Values(
        BrokenCase{"truncated_hierarchy.bvh", 11, "}", {"truncated", "End Site", "Spine"}},
        BrokenCase{"truncated_after_motion.bvh", 16, "Frames", {"truncated", "Frames"}},
        BrokenCase{"wrong_value_count.bvh", 20, "MOTION", {"frame 1", "expected 9", "got 8"}},
        BrokenCase{"non_numeric_value.bvh", 20, "Spine.Yrotation", {"frame 1", "'abc'"}},
        BrokenCase{"nan_value.bvh", 21, "Hips.Xrotation", {"frame 2", "finite", "'nan'"}},
        BrokenCase{"inf_value.bvh", 19, "Hips.Yposition", {"frame 0", "finite", "'inf'"}},
        BrokenCase{"missing_motion.bvh", 15, "MOTION", {"missing MOTION"}},
        BrokenCase{"zero_frames.bvh", 17, "Frames", {"zero frames"}},
        BrokenCase{"frames_more_than_lines.bvh", 17, "Frames", {"Frames: 4", "only 3"}},
        BrokenCase{"frames_fewer_than_lines.bvh", 21, "Frames", {"Frames: 2", "more frame lines"}},
        BrokenCase{"duplicate_joint.bvh", 6, "JOINT", {"'Hips'", "twice", "line 2"}},
        BrokenCase{"extra_closing_brace.bvh", 16, "}", {"without a matching", "unbalanced"}},
        BrokenCase{"missing_closing_brace.bvh", 15, "}", {"unbalanced", "'Hips'"}},
        BrokenCase{"unknown_channel.bvh", 9, "CHANNELS", {"unknown channel 'Wrotation'"}},
        BrokenCase{"channels_count_mismatch.bvh", 9, "CHANNELS", {"says 3", "lists 2"}},
        BrokenCase{"zero_frame_time.bvh", 18, "Frame Time", {"positive"}},
        BrokenCase{"negative_frame_time.bvh", 18, "Frame Time", {"positive", "-0.0333333"}},
        BrokenCase{"offset_two_values.bvh", 8, "OFFSET", {"expected 3 values, got 2"}},
        BrokenCase{"missing_hierarchy.bvh", 1, "HIERARCHY", {"HIERARCHY", "'ROOT'"}}));

TEST(BvhBroken, EveryBrokenSampleHasATest) {
  // Keeps the table above and the folder in step.
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(TestData("broken/bvh"))) {
    n += e.path().extension() == ".bvh" ? 1 : 0;
  }
  EXPECT_EQ(n, 19);
}

TEST(BvhBroken, MissingFileIsAnInputError) {
  EXPECT_THROW(ReadBvh(TestData("bvh/does_not_exist.bvh")), InputError);
}

TEST(BvhBroken, HugeFrameCountDoesNotAllocate) {
  std::string text = ReadFileToString(TestData("bvh/simple.bvh"));
  text.replace(text.find("Frames: 3"), 9, "Frames: 2000000000");
  try {
    ParseBvh(text, "huge.bvh");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.where().field, "Frames");
    EXPECT_NE(e.message().find("only 3"), std::string::npos) << e.what();
  }
}

TEST(BvhBroken, EveryTruncationOrByteFlipIsAnInputErrorOrParses) {
  // Never a crash or another exception type, wherever the file is cut or a
  // byte goes bad.
  const std::string text = ReadFileToString(TestData("bvh/simple.bvh"));
  int errors = 0;
  for (size_t n = 0; n < text.size(); ++n) {
    try {
      ParseBvh(text.substr(0, n), "cut.bvh");
    } catch (const InputError&) {
      ++errors;
    }
  }
  EXPECT_GT(errors, static_cast<int>(text.size()) * 9 / 10);
  const char bad[] = {'{', '}', 'x', '\n', ' ', '-', '.', '\0'};
  for (size_t n = 0; n < text.size(); n += 3) {
    for (char c : bad) {
      std::string t = text;
      t[n] = c;
      try {
        ParseBvh(t, "flip.bvh");
      } catch (const InputError&) {
      }
    }
  }
}

// ---------------------------------------------------------------- writing

TEST(BvhWrite, LayoutIsStandard) {
  MotionClip clip = ReadBvh(TestData("bvh/simple.bvh"));
  const std::string text = BvhToString(clip);
  EXPECT_TRUE(StartsWith(text, "HIERARCHY\nROOT Hips\n{\n\tOFFSET 0.000000 90.000000 0.000000\n"
                               "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation "
                               "Yrotation\n\tJOINT Spine\n\t{\n"))
      << text;
  EXPECT_NE(text.find("\t\t\tEnd Site\n\t\t\t{\n\t\t\t\tOFFSET 0.000000 20.000000 0.000000\n"
                      "\t\t\t}\n\t\t}\n\t}\n\tJOINT LeftUpLeg\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("}\nMOTION\nFrames: 3\nFrame Time: 0.04\n"), std::string::npos) << text;
  EXPECT_EQ(text.find("-0.000000"), std::string::npos);
  EXPECT_EQ(text.back(), '\n');
}

TEST(BvhWrite, RoundTripKeepsJointPositionsAndLayout) {
  MotionClip a = ReadBvh(TestData("bvh/simple.bvh"));
  MotionClip b = ParseBvh(BvhToString(a), "simple.bvh");
  EXPECT_EQ(b.info.metres_per_unit, a.info.metres_per_unit);
  EXPECT_EQ(b.motion.frame_time_s, a.motion.frame_time_s);
  ASSERT_EQ(b.skeleton.joints.size(), a.skeleton.joints.size());
  // Every channel keeps its value; a joint with 1 or 2 rotation channels
  // gets the missing axes after them, always zero (Blender needs three).
  for (size_t j = 0; j < a.skeleton.joints.size(); ++j) {
    const SkeletonJoint& ja = a.skeleton.joints[j];
    const SkeletonJoint& jb = b.skeleton.joints[j];
    ASSERT_GE(jb.channels.size(), ja.channels.size());
    for (size_t k = 0; k < jb.channels.size(); ++k) {
      if (k < ja.channels.size()) {
        EXPECT_EQ(jb.channels[k], ja.channels[k]) << ja.name;
        EXPECT_LT((a.motion.values.col(ja.first_channel + k) - b.motion.values.col(jb.first_channel + k))
                      .cwiseAbs()
                      .maxCoeff(),
                  1e-8)
            << ja.name;
      } else {
        EXPECT_TRUE(IsRotation(jb.channels[k])) << ja.name;
        EXPECT_EQ(b.motion.values.col(jb.first_channel + k).cwiseAbs().maxCoeff(), 0.0) << ja.name;
      }
    }
    int rotations = 0;
    for (Channel c : jb.channels) rotations += IsRotation(c) ? 1 : 0;
    EXPECT_TRUE(rotations == 0 || rotations == 3) << ja.name;
    EXPECT_EQ(jb.end_site.has_value(), ja.end_site.has_value());
  }
  EXPECT_LT(MaxPositionDifference(SkeletonJointPositions(a.skeleton, a.motion),
                                  SkeletonJointPositions(b.skeleton, b.motion)),
            1e-6);
}

TEST(BvhWrite, WriteBvhWritesAFileThatReadsBack) {
  MotionClip a = ReadBvh(TestData("bvh/simple.bvh"));
  const std::string path =
      (std::filesystem::temp_directory_path() / ("swarmcap_bvh_test_" + std::to_string(::getpid()) + ".bvh")).string();
  WriteBvh(a, path, 8);
  MotionClip b = ReadBvh(path);
  std::filesystem::remove(path);
  EXPECT_LT(MaxPositionDifference(SkeletonJointPositions(a.skeleton, a.motion),
                                  SkeletonJointPositions(b.skeleton, b.motion)),
            1e-9);
}

// An ASF-like clip built by hand: metres, a bone with a non-identity axis
// and reversed rotation order, joints not in depth-first order.
MotionClip AsfLikeClip() {
  MotionClip clip;
  clip.info.metres_per_unit = 0.0254 / 0.45;
  clip.motion.frame_time_s = 1.0 / 120.0;
  Skeleton& s = clip.skeleton;
  auto add = [&](const std::string& name, int parent, Eigen::Vector3d offset,
                 std::vector<Channel> channels, std::vector<int> order) {
    SkeletonJoint j;
    j.name = name;
    j.parent = parent;
    j.offset = offset;
    j.channels = std::move(channels);
    j.rotation_order = std::move(order);
    j.first_channel = s.num_channels;
    s.num_channels += static_cast<int>(j.channels.size());
    s.joints.push_back(j);
    return static_cast<int>(s.joints.size()) - 1;
  };
  using C = Channel;
  add("root", -1, {0, 0, 0},
      {C::kXposition, C::kYposition, C::kZposition, C::kXrotation, C::kYrotation, C::kZrotation},
      {5, 4, 3});
  int lf = add("lfemur", 0, {0.1, -0.05, 0}, {C::kXrotation, C::kYrotation, C::kZrotation},
               {2, 1, 0});
  int rf = add("rfemur", 0, {-0.1, -0.05, 0}, {C::kXrotation, C::kZrotation}, {1, 0});
  int lt = add("ltibia", lf, {0.05, -0.4, 0.01}, {C::kXrotation}, {0});
  add("rtibia", rf, {-0.05, -0.4, 0.01}, {C::kXrotation}, {0});
  s.joints[lf].axis = (AxisRotation(2, 0.35) * AxisRotation(1, -0.2) * AxisRotation(0, 0.1));
  s.joints[lt].axis = AxisRotation(2, -0.3);
  s.joints[lt].end_site = Eigen::Vector3d(0.02, -0.38, 0);
  s.joints[4].end_site = Eigen::Vector3d(-0.02, -0.38, 0);
  const int frames = 20;
  clip.motion.values.resize(frames, s.num_channels);
  for (int f = 0; f < frames; ++f) {
    for (int c = 0; c < s.num_channels; ++c) {
      clip.motion.values(f, c) = 0.8 * std::sin(0.37 * f + 1.3 * c) + (c < 3 ? 1.0 : 0.0);
    }
  }
  return clip;
}

TEST(BvhWrite, BakesAxisAndReordersRotations) {
  MotionClip a = AsfLikeClip();
  const std::string text = BvhToString(a);
  MotionClip b = ParseBvh(text, "asf_like.bvh", MotionReadOptions{"cmu", "", 120});
  ASSERT_EQ(b.skeleton.joints.size(), 5u);
  // Depth-first: root, lfemur, ltibia, rfemur, rtibia.
  EXPECT_EQ(b.skeleton.joints[2].name, "ltibia");
  EXPECT_EQ(b.skeleton.joints[3].name, "rfemur");
  using C = Channel;
  // Reversed order, identity axis: rotations written in rotation_order.
  EXPECT_EQ(b.skeleton.joints[0].channels,
            (std::vector<C>{C::kXposition, C::kYposition, C::kZposition, C::kZrotation,
                            C::kYrotation, C::kXrotation}));
  // Baked (non-identity axis): Z Y X.
  EXPECT_EQ(b.skeleton.joints[1].channels,
            (std::vector<C>{C::kZrotation, C::kYrotation, C::kXrotation}));
  EXPECT_EQ(b.skeleton.joints[2].channels,
            (std::vector<C>{C::kZrotation, C::kYrotation, C::kXrotation}));
  // Identity axis, fewer than three rotations: the missing axes follow (zero).
  EXPECT_EQ(b.skeleton.joints[3].channels, (std::vector<C>{C::kZrotation, C::kXrotation, C::kYrotation}));
  EXPECT_EQ(b.skeleton.joints[4].channels, (std::vector<C>{C::kXrotation, C::kYrotation, C::kZrotation}));
  for (int f = 0; f < a.motion.num_frames(); f += 7) {
    auto pa = PositionsByName(a, f);
    auto pb = PositionsByName(b, f);
    for (const auto& [name, p] : pa) {
      EXPECT_LT((p - pb.at(name)).norm(), 1e-6) << name << " frame " << f;
    }
  }
  // End sites survive (in the joint's frame, unaffected by the baking).
  EXPECT_LT((*b.skeleton.joints[2].end_site - *a.skeleton.joints[3].end_site).norm(), 1e-7);
}

TEST(BvhWrite, JointWithoutChannelsGetsZeroRotationChannels) {
  MotionClip a = AsfLikeClip();
  SkeletonJoint hip;
  hip.name = "lhipjoint";
  hip.parent = 0;
  hip.offset = Eigen::Vector3d(0.01, 0, 0);
  hip.axis = AxisRotation(1, 0.7);
  a.skeleton.joints.push_back(hip);
  MotionClip b = ParseBvh(BvhToString(a), "hip.bvh", MotionReadOptions{"cmu", "", 120});
  const int j = b.skeleton.FindJoint("lhipjoint");
  ASSERT_GE(j, 0);
  // A joint without channels gets three zero rotation channels (strict
  // readers need a CHANNELS line); ltibia (1 channel, axis) became 3.
  using C = Channel;
  EXPECT_EQ(b.skeleton.joints[j].channels,
            (std::vector<C>{C::kZrotation, C::kYrotation, C::kXrotation}));
  // rfemur (2 rotations) and rtibia (1) got the missing axes: 1 + 2 more.
  EXPECT_EQ(b.skeleton.num_channels, a.skeleton.num_channels + 2 + 3 + 1 + 2);
  const int first = b.skeleton.joints[j].first_channel;
  EXPECT_EQ(b.motion.values.middleCols(first, 3).cwiseAbs().maxCoeff(), 0.0);
  for (int f = 0; f < a.motion.num_frames(); f += 7) {
    auto pa = PositionsByName(a, f);
    auto pb = PositionsByName(b, f);
    for (const auto& [name, p] : pa) EXPECT_LT((p - pb.at(name)).norm(), 1e-6) << name;
  }
}

TEST(BvhWrite, BakingIsNeededForAxis) {
  // Writing the axis joint's channels unbaked would move the tibia: checks
  // that the test above can fail.
  MotionClip a = AsfLikeClip();
  MotionClip plain = a;
  for (auto& j : plain.skeleton.joints) j.axis.setIdentity();
  auto pa = PositionsByName(a, 5);
  auto pp = PositionsByName(plain, 5);
  EXPECT_GT((pa.at("ltibia") - pp.at("ltibia")).norm(), 1e-3);
}

// ---------------------------------------------------------------- shared clips

struct SourcesRow {
  double fps = 0;
  int frames = 0;
};

// The per-file table of SOURCES.md: | file | action | original | source | fps | frames | ...
std::map<std::string, SourcesRow> ReadSourcesTable(const std::string& dir) {
  std::map<std::string, SourcesRow> out;
  for (const std::string& line : SplitLines(ReadFileToString(dir + "/SOURCES.md"))) {
    if (!StartsWith(line, "| ")) continue;
    auto cells = SplitDelimited(line, '|');
    if (cells.size() < 8) continue;
    std::string file(Trim(cells[1]));
    if (file.size() < 4 || file.substr(file.size() - 4) != ".bvh") continue;
    SourcesRow row;
    row.fps = std::atof(std::string(Trim(cells[5])).c_str());
    row.frames = std::atoi(std::string(Trim(cells[6])).c_str());
    out[file] = row;
  }
  return out;
}

std::vector<std::string> SharedBvhFiles(const std::string& dir) {
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() == ".bvh") files.push_back(e.path().filename().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

TEST(BvhShared, EveryClipMatchesSourcesTable) {
  SWARMCAP_REQUIRE_SHARED_MOCAP(dir);
  auto table = ReadSourcesTable(dir);
  ASSERT_GE(table.size(), 11u);
  // Spot checks that the table was parsed as meant.
  EXPECT_EQ(table["cmu_s02_walk_t01.bvh"].frames, 344);
  EXPECT_EQ(table["cmu_s02_walk_t01.bvh"].fps, 120);
  EXPECT_EQ(table["accad_female1_walk_B03.bvh"].frames, 230);
  EXPECT_EQ(table["accad_female1_walk_B03.bvh"].fps, 30);
  EXPECT_EQ(table["cmumrl_s16_jump_t01.bvh"].frames, 80);
  EXPECT_EQ(table["cmumrl_s16_jump_t01.bvh"].fps, 30);
  auto files = SharedBvhFiles(dir);
  ASSERT_FALSE(files.empty());
  for (const std::string& name : files) {
    SCOPED_TRACE(name);
    MotionClip clip = ReadBvh(dir + "/" + name);
    ASSERT_TRUE(table.count(name)) << "not in SOURCES.md";
    EXPECT_EQ(clip.motion.num_frames(), table[name].frames);
    EXPECT_NEAR(clip.motion.fps(), table[name].fps, 0.05);
    const std::string family = name.substr(0, name.find('_'));
    EXPECT_EQ(clip.info.family, family);
    const double expected_mpu = family == "cmu" ? 0.0254 / 0.45 : 0.01;
    EXPECT_NEAR(clip.info.metres_per_unit, expected_mpu, 1e-12) << clip.info.units_source;
    EXPECT_NEAR(clip.info.metres_per_unit, family == "cmu" ? 0.05644 : 0.01, 1e-5);
    // Rest height (joints and End Sites). cgspeed CMU skeletons are short by
    // construction (the thorax bone is zeroed): 1.42..1.45 m; the re-saved
    // cmu_s16/cmu_s141 also zero every End Site, the head's included, so
    // their height stops at the head joint (1.35 m).
    const double height = clip.skeleton.RestHeight();
    const int head = clip.skeleton.FindJoint(family == "cmumrl" ? "head" : "Head");
    ASSERT_GE(head, 0);
    const auto& head_end = clip.skeleton.joints[head].end_site;
    const bool head_top_known = head_end && head_end->norm() > 0;
    EXPECT_GE(height, head_top_known ? 1.4 : 1.3) << clip.info.units_source;
    EXPECT_LE(height, 2.1) << clip.info.units_source;
    const bool tpose = name == "cmu_s01_jump_t01.bvh" || name == "cmu_s02_walk_t01.bvh";
    EXPECT_EQ(clip.info.first_frame_is_tpose, tpose);
    EXPECT_EQ(clip.skeleton.joints.size(), family == "cmu" ? 31u : family == "accad" ? 22u : 19u);
  }
}

TEST(BvhShared, AccadFeetAreOnTheFloorInFrameZero) {
  SWARMCAP_REQUIRE_SHARED_MOCAP(dir);
  int checked = 0;
  for (const std::string& name : SharedBvhFiles(dir)) {
    if (!StartsWith(name, "accad_")) continue;
    SCOPED_TRACE(name);
    MotionClip clip = ReadBvh(dir + "/" + name);
    Eigen::VectorXd frame = clip.motion.values.row(0).transpose();
    std::vector<Eigen::Isometry3d> w;
    SkeletonForwardKinematics(clip.skeleton, frame, &w);
    double lowest = 1e9;
    for (const char* foot : {"LeftToeBase", "RightToeBase", "LeftFoot", "RightFoot"}) {
      int j = clip.skeleton.FindJoint(foot);
      ASSERT_GE(j, 0) << foot;
      lowest = std::min(lowest, w[j].translation().y());
      if (auto end = clip.skeleton.joints[j].end_site) lowest = std::min(lowest, (w[j] * *end).y());
    }
    EXPECT_LT(std::abs(lowest), 0.15) << "lowest foot point " << lowest << " m";
    ++checked;
  }
  EXPECT_EQ(checked, 6);
}

TEST(BvhShared, EveryClipRoundTrips) {
  SWARMCAP_REQUIRE_SHARED_MOCAP(dir);
  for (const std::string& name : SharedBvhFiles(dir)) {
    SCOPED_TRACE(name);
    MotionClip a = ReadBvh(dir + "/" + name);
    MotionClip b = ParseBvh(BvhToString(a), name);
    EXPECT_EQ(b.info.family, a.info.family);
    EXPECT_EQ(b.info.metres_per_unit, a.info.metres_per_unit);
    EXPECT_EQ(b.motion.frame_time_s, a.motion.frame_time_s);
    EXPECT_LT(MaxPositionDifference(SkeletonJointPositions(a.skeleton, a.motion),
                                    SkeletonJointPositions(b.skeleton, b.motion)),
              1e-6);
  }
}

TEST(BvhShared, AsfAmcClipIsBakedAndRoundTrips) {
  // Real ASF bones have non-identity axes and reversed DOF order.
  SWARMCAP_REQUIRE_SHARED_MOCAP(dir);
  MotionReadOptions options;
  options.skeleton_path = dir + "/cmu_s02.asf";
  MotionClip a = ReadAmc(dir + "/cmu_s02_walk_t01.amc", options.skeleton_path, options);
  const std::string text = BvhToString(a);
  MotionClip b = ParseBvh(text, "cmu_s02_walk_t01_from_amc.bvh", MotionReadOptions{"cmu", "", 120});
  EXPECT_DOUBLE_EQ(b.info.metres_per_unit, a.info.metres_per_unit);
  ASSERT_EQ(b.motion.num_frames(), a.motion.num_frames());
  ASSERT_EQ(b.skeleton.joints.size(), a.skeleton.joints.size());
  double worst = 0;
  for (int f = 0; f < a.motion.num_frames(); f += 17) {
    auto pa = PositionsByName(a, f);
    auto pb = PositionsByName(b, f);
    for (const auto& [name, p] : pa) worst = std::max(worst, (p - pb.at(name)).norm());
  }
  EXPECT_LT(worst, 1e-6);
}

// The longest shared CMU clip parses whole. Its parse time is recorded
// (not asserted: a loaded machine would fail a timed unit test).
TEST(BvhShared, LongCmuClipParses) {
  SWARMCAP_REQUIRE_SHARED_MOCAP(dir);
  const std::string path = dir + "/cmu_s01_jump_t01.bvh";
  const std::string text = ReadFileToString(path);
  const auto start = std::chrono::steady_clock::now();
  MotionClip clip = ParseBvh(text, path);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(clip.motion.num_frames(), 2752);
  EXPECT_EQ(clip.skeleton.num_channels, 96);
  RecordProperty("parse_seconds", std::to_string(seconds));
}

}  // namespace
}  // namespace swarmcap
