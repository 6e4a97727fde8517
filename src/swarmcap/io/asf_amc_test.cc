#include "swarmcap/io/asf_amc.h"

#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"
#include "tests/testing.h"

namespace swarmcap {
namespace {

using testing::TestData;

constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr double kTinyUnitM = 0.0254 / 0.5;  // tiny.asf: `length 0.5`

Eigen::Matrix3d Rx(double deg) { return Eigen::AngleAxisd(deg * kDeg, Eigen::Vector3d::UnitX()).toRotationMatrix(); }
Eigen::Matrix3d Ry(double deg) { return Eigen::AngleAxisd(deg * kDeg, Eigen::Vector3d::UnitY()).toRotationMatrix(); }
Eigen::Matrix3d Rz(double deg) { return Eigen::AngleAxisd(deg * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }

std::string TinyAsf() { return TestData("asf/tiny.asf"); }

TEST(AsfReader, TinySkeletonStructure) {
  AsfInfo info;
  Skeleton s = ReadAsf(TinyAsf(), {}, &info);
  EXPECT_EQ(s.name, "tiny");
  ASSERT_EQ(s.joints.size(), 5u);
  // Depth-first through :hierarchy: root, hip, thigh, shin, spine.
  const char* names[] = {"root", "hip", "thigh", "shin", "spine"};
  const int parents[] = {-1, 0, 1, 2, 0};
  for (int k = 0; k < 5; ++k) {
    EXPECT_EQ(s.joints[k].name, names[k]);
    EXPECT_EQ(s.joints[k].parent, parents[k]) << names[k];
  }
  EXPECT_EQ(s.num_channels, 6 + 0 + 3 + 1 + 2);

  const SkeletonJoint& root = s.joints[0];
  ASSERT_EQ(root.channels.size(), 6u);
  EXPECT_EQ(root.channels[0], Channel::kXposition);
  EXPECT_EQ(root.channels[2], Channel::kZposition);
  EXPECT_EQ(root.channels[3], Channel::kXrotation);
  EXPECT_EQ(root.channels[5], Channel::kZrotation);
  EXPECT_EQ(root.rotation_order, (std::vector<int>{5, 4, 3}));  // RX RY RZ -> Rz Ry Rx
  EXPECT_EQ(root.first_channel, 0);
  EXPECT_FALSE(root.end_site.has_value());

  const SkeletonJoint& hip = s.joints[1];
  EXPECT_TRUE(hip.channels.empty());
  EXPECT_TRUE(hip.rotation_order.empty());
  EXPECT_TRUE(hip.offset.isZero());  // a child of the root starts at the root
  ASSERT_TRUE(hip.end_site.has_value());
  EXPECT_TRUE(hip.end_site->isApprox(Eigen::Vector3d(2, 0, 0) * kTinyUnitM));

  const SkeletonJoint& thigh = s.joints[2];
  EXPECT_TRUE(thigh.offset.isApprox(Eigen::Vector3d(2, 0, 0) * kTinyUnitM));  // hip's end
  EXPECT_TRUE(thigh.end_site->isApprox(Eigen::Vector3d(0, -10, 0) * kTinyUnitM));
  EXPECT_EQ(thigh.channels, (std::vector<Channel>{Channel::kXrotation, Channel::kYrotation,
                                                  Channel::kZrotation}));
  EXPECT_EQ(thigh.rotation_order, (std::vector<int>{2, 1, 0}));
  EXPECT_EQ(thigh.first_channel, 6);
  ASSERT_EQ(thigh.limits.size(), 3u);
  EXPECT_NEAR(thigh.limits[0].first, -160 * kDeg, 1e-12);
  EXPECT_NEAR(thigh.limits[0].second, 20 * kDeg, 1e-12);
  EXPECT_NEAR(thigh.limits[2].first, -60 * kDeg, 1e-12);
  EXPECT_NEAR(thigh.limits[2].second, 70 * kDeg, 1e-12);

  const SkeletonJoint& shin = s.joints[3];
  EXPECT_TRUE(shin.offset.isApprox(Eigen::Vector3d(0, -10, 0) * kTinyUnitM));
  EXPECT_TRUE(shin.end_site->isApprox(Eigen::Vector3d(0, -0.6, 0.8) * 8 * kTinyUnitM));
  EXPECT_EQ(shin.first_channel, 9);
  ASSERT_EQ(shin.limits.size(), 1u);
  EXPECT_NEAR(shin.limits[0].second, 170 * kDeg, 1e-12);

  const SkeletonJoint& spine = s.joints[4];
  EXPECT_TRUE(spine.offset.isZero());
  EXPECT_EQ(spine.channels, (std::vector<Channel>{Channel::kZrotation, Channel::kXrotation}));
  EXPECT_EQ(spine.rotation_order, (std::vector<int>{1, 0}));  // dof rz rx -> Rx Rz
  EXPECT_TRUE(spine.limits.empty());
  EXPECT_EQ(spine.first_channel, 10);

  EXPECT_EQ(info.version, "1.10");
  EXPECT_EQ(info.name, "tiny");
  EXPECT_DOUBLE_EQ(info.length, 0.5);
  EXPECT_TRUE(info.angles_in_degrees);
  EXPECT_DOUBLE_EQ(info.metres_per_unit, kTinyUnitM);
  EXPECT_EQ(info.units_source, "file");
  ASSERT_EQ(info.bones.size(), 4u);
  EXPECT_EQ(info.bones[2].name, "shin");
  EXPECT_EQ(info.bones[2].id, 3);
  EXPECT_EQ(info.bones[2].line, 35);
  EXPECT_DOUBLE_EQ(info.bones[2].length_m, 8 * kTinyUnitM);
}

TEST(AsfReader, AxisIsFirstListedRotationAppliedFirst) {
  Skeleton s = ReadAsf(TinyAsf());
  // axis 0 0 30 XYZ and axis 10 20 30 XYZ: C = Rz(az) Ry(ay) Rx(ax).
  EXPECT_TRUE(s.joints[2].axis.isApprox(Rz(30), 1e-12));
  EXPECT_TRUE(s.joints[3].axis.isApprox(Rz(30) * Ry(20) * Rx(10), 1e-12));
  EXPECT_FALSE(s.joints[3].axis.isApprox(Rx(10) * Ry(20) * Rz(30), 1e-3));
  EXPECT_TRUE(s.joints[0].axis.isIdentity());
  // Another order: "axis 10 20 30 ZYX" is Rz(10) first, then Ry(20), then Rx(30).
  std::string text = ReadFileToString(TinyAsf());
  const std::string from = "axis 10 20 30  XYZ";
  text.replace(text.find(from), from.size(), "axis 10 20 30 ZYX");
  Skeleton zyx = ParseAsf(text, "zyx.asf");
  EXPECT_TRUE(zyx.joints[3].axis.isApprox(Rx(30) * Ry(20) * Rz(10), 1e-12));
  EXPECT_EQ(zyx.name, "zyx");
}

TEST(AsfReader, UnitsOptionOverridesTheFile) {
  MotionReadOptions options;
  options.units = "m";
  AsfInfo info;
  Skeleton s = ReadAsf(TinyAsf(), options, &info);
  EXPECT_DOUBLE_EQ(info.metres_per_unit, 1.0);
  EXPECT_EQ(info.units_source, "flag");
  EXPECT_TRUE(s.joints[2].offset.isApprox(Eigen::Vector3d(2, 0, 0)));
  options.units = "furlong";
  EXPECT_THROW(ReadAsf(TinyAsf(), options), UsageError);
}

TEST(AsfReader, RadiansAndCrlfAndNoLimits) {
  std::string text = ReadFileToString(TinyAsf());
  // CRLF line ends, tabs and a radian angle unit.
  std::string crlf;
  for (char c : text) {
    if (c == '\n') {
      crlf += "\r\n";
    } else {
      crlf += c;
    }
  }
  const std::string from = "angle deg";
  crlf.replace(crlf.find(from), from.size(), "angle\trad");
  AsfInfo info;
  Skeleton s = ParseAsf(crlf, "crlf.asf", {}, &info);
  EXPECT_FALSE(info.angles_in_degrees);
  ASSERT_EQ(s.joints.size(), 5u);
  EXPECT_TRUE(s.joints[2].axis.isApprox(Eigen::AngleAxisd(30.0, Eigen::Vector3d::UnitZ()).toRotationMatrix()));
  EXPECT_NEAR(s.joints[2].limits[0].first, -160.0, 1e-12);
}

TEST(AsfReader, MissingFileNamesTheFile) {
  try {
    ReadAsf("tests/data/asf/no_such_file.asf");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.where().file, "tests/data/asf/no_such_file.asf");
  }
}

TEST(AmcReader, TinyValuesAreConverted) {
  MotionClip clip = ReadAmc(TestData("asf/tiny.amc"), TinyAsf(), {});
  EXPECT_EQ(clip.info.format, "asf/amc");
  EXPECT_EQ(clip.info.family, "cmu-asf");
  EXPECT_EQ(clip.info.path, TestData("asf/tiny.amc"));
  EXPECT_FALSE(clip.info.first_frame_is_tpose);
  EXPECT_DOUBLE_EQ(clip.info.metres_per_unit, kTinyUnitM);
  EXPECT_EQ(clip.info.units_source, "file");
  const Motion& m = clip.motion;
  ASSERT_EQ(m.num_frames(), 2);
  ASSERT_EQ(m.values.cols(), 12);
  EXPECT_DOUBLE_EQ(m.frame_time_s, 1.0 / 120.0);
  const double f0[12] = {1 * kTinyUnitM, 2 * kTinyUnitM, 3 * kTinyUnitM, 10 * kDeg, 20 * kDeg,
                         30 * kDeg, 10 * kDeg, 20 * kDeg, 30 * kDeg, 45 * kDeg, 5 * kDeg,
                         15 * kDeg};
  const double f1[12] = {1.5 * kTinyUnitM, 2 * kTinyUnitM, 3 * kTinyUnitM, 0, 0, 0,
                         -10 * kDeg, 0, 0, 90 * kDeg, 0, 0};
  for (int c = 0; c < 12; ++c) {
    EXPECT_NEAR(m.values(0, c), f0[c], 1e-12) << c;
    EXPECT_NEAR(m.values(1, c), f1[c], 1e-12) << c;
  }
}

// The Acclaim chain written out independently of the library: with G the
// rotation of a bone's own (axis) frame, G_b = G_p C_p^-1 C_b M_b, and a bone
// vector d (world-aligned at rest) maps to G_b C_b^-1 d.
TEST(AmcReader, WorldPositionsFollowTheAcclaimChain) {
  MotionClip clip = ReadAmc(TestData("asf/tiny.amc"), TinyAsf(), {});
  std::vector<Eigen::Isometry3d> w;
  Eigen::VectorXd frame = clip.motion.values.row(0).transpose();
  SkeletonForwardKinematics(clip.skeleton, frame, &w);

  const double u = kTinyUnitM;
  const Eigen::Matrix3d c_hip = Eigen::Matrix3d::Identity(), c_thigh = Rz(30),
                        c_shin = Rz(30) * Ry(20) * Rx(10), c_spine = Eigen::Matrix3d::Identity();
  const Eigen::Vector3d d_hip = Eigen::Vector3d(1, 0, 0) * 2 * u,
                        d_thigh = Eigen::Vector3d(0, -1, 0) * 10 * u,
                        d_shin = Eigen::Vector3d(0, -0.6, 0.8) * 8 * u,
                        d_spine = Eigen::Vector3d(0, 1, 0) * 4 * u;
  // Frame 1: root 1 2 3 10 20 30, thigh 10 20 30, shin 45, spine 5 15 (rz rx).
  const Eigen::Vector3d root_pos = Eigen::Vector3d(1, 2, 3) * u;
  const Eigen::Matrix3d g_root = Rz(30) * Ry(20) * Rx(10);  // root axis is identity
  const Eigen::Matrix3d g_hip = g_root * c_hip;              // no dofs
  const Eigen::Matrix3d g_thigh = g_hip * c_hip.inverse() * c_thigh * (Rz(30) * Ry(20) * Rx(10));
  const Eigen::Matrix3d g_shin = g_thigh * c_thigh.inverse() * c_shin * Rx(45);
  const Eigen::Matrix3d g_spine = g_root * c_spine * (Rx(15) * Rz(5));

  const Eigen::Vector3d hip_start = root_pos;
  const Eigen::Vector3d thigh_start = hip_start + g_hip * c_hip.inverse() * d_hip;
  const Eigen::Vector3d shin_start = thigh_start + g_thigh * c_thigh.inverse() * d_thigh;
  const Eigen::Vector3d shin_end = shin_start + g_shin * c_shin.inverse() * d_shin;
  const Eigen::Vector3d spine_end = root_pos + g_spine * c_spine.inverse() * d_spine;

  EXPECT_TRUE(w[0].translation().isApprox(root_pos, 1e-12));
  EXPECT_LT((w[1].translation() - hip_start).norm(), 1e-12);
  EXPECT_LT((w[2].translation() - thigh_start).norm(), 1e-12);
  EXPECT_LT((w[3].translation() - shin_start).norm(), 1e-12);
  EXPECT_LT((w[3] * *clip.skeleton.joints[3].end_site - shin_end).norm(), 1e-12);
  EXPECT_LT((w[4] * *clip.skeleton.joints[4].end_site - spine_end).norm(), 1e-12);
  // The shin moved: the check is not vacuous.
  EXPECT_GT((shin_end - (thigh_start + d_thigh + d_shin)).norm(), 0.05);
}

TEST(AmcReader, RadiansHeaderAndFrameRate) {
  MotionReadOptions options;
  options.amc_fps = 60.0;
  MotionClip clip = ReadAmc(TestData("asf/tiny_radians.amc"), TinyAsf(), options);
  ASSERT_EQ(clip.motion.num_frames(), 1);
  EXPECT_DOUBLE_EQ(clip.motion.frame_time_s, 1.0 / 60.0);
  EXPECT_DOUBLE_EQ(clip.motion.values(0, 1), 1.0 * kTinyUnitM);
  EXPECT_DOUBLE_EQ(clip.motion.values(0, 6), 0.5);
  EXPECT_DOUBLE_EQ(clip.motion.values(0, 9), 1.0);
  EXPECT_DOUBLE_EQ(clip.motion.values(0, 11), 0.25);
  options.amc_fps = 0.0;
  EXPECT_THROW(ReadAmc(TestData("asf/tiny_radians.amc"), TinyAsf(), options), UsageError);
}

TEST(AmcReader, AsfAsClipIsOneRestFrame) {
  MotionClip clip = ReadAsfAsClip(TinyAsf(), {});
  ASSERT_EQ(clip.motion.num_frames(), 1);
  ASSERT_EQ(clip.motion.values.cols(), 12);
  EXPECT_TRUE(clip.motion.values.isZero());
  EXPECT_EQ(clip.info.path, TinyAsf());
  EXPECT_EQ(clip.info.format, "asf/amc");
  EXPECT_EQ(clip.info.family, "cmu-asf");
  EXPECT_EQ(clip.skeleton.name, "tiny");
  // Rest pose: the shin starts 2 units along x and 10 down.
  auto pos = SkeletonJointPositions(clip.skeleton, clip.motion);
  EXPECT_TRUE(pos[0].col(3).isApprox(Eigen::Vector3d(2, -10, 0) * kTinyUnitM));
}

struct BrokenCase {
  const char* file;  // under tests/data/broken/asf/
  int line;
  const char* field;
  const char* message_part;
};

void PrintTo(const BrokenCase& c, std::ostream* os) { *os << c.file; }

class BrokenAsfAmc : public ::testing::TestWithParam<BrokenCase> {};

TEST_P(BrokenAsfAmc, ThrowsInputErrorWithFileLineAndField) {
  const BrokenCase& c = GetParam();
  const std::string path = TestData(std::string("broken/asf/") + c.file);
  const bool is_amc = path.size() > 4 && path.substr(path.size() - 4) == ".amc";
  try {
    if (is_amc) {
      ReadAmc(path, TinyAsf(), {});
    } else {
      ReadAsf(path);
    }
    FAIL() << "expected InputError for " << c.file;
  } catch (const InputError& e) {
    EXPECT_EQ(e.where().file, path) << e.what();
    EXPECT_EQ(e.where().line, c.line) << e.what();
    EXPECT_EQ(e.where().field, c.field) << e.what();
    EXPECT_NE(std::string(e.what()).find(c.message_part), std::string::npos) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Corpus, BrokenAsfAmc,
    ::testing::Values(
        BrokenCase{"truncated_bonedata.asf", 34, "end", "not closed by 'end' (end of file)"},
        BrokenCase{"bone_not_closed.asf", 43, "end", "found ':hierarchy' at line 50"},
        BrokenCase{"bad_direction_number.asf", 26, "direction", "'-1x'"},
        BrokenCase{"direction_two_numbers.asf", 19, "direction", "expected 3 numbers, got 2"},
        BrokenCase{"unknown_dof.asf", 29, "dof", "unknown dof 'rw'"},
        BrokenCase{"stretch_dof.asf", 40, "dof", "'l' is not supported"},
        BrokenCase{"hierarchy_unknown_bone.asf", 55, "hierarchy", "unknown bone 'shinn'"},
        BrokenCase{"bone_named_twice.asf", 45, "name", "defined twice (first at line 25)"},
        BrokenCase{"limits_count.asf", 30, "limits", "2 limit pairs for 3 dofs"},
        BrokenCase{"unclosed_limits.asf", 31, "limits", "unclosed '('"},
        BrokenCase{"missing_length.asf", 34, "length", "'shin' has no length"},
        BrokenCase{"negative_length.asf", 38, "length", "length >= 0"},
        BrokenCase{"bad_angle_unit.asf", 7, "angle", "'grad'"},
        BrokenCase{"bad_axis_order.asf", 28, "axis", "'XYX'"},
        BrokenCase{"bad_root_order.asf", 11, "order", "unknown dof 'RW'"},
        BrokenCase{"unconnected_bone.asf", 36, "hierarchy", "'shin' is not connected"},
        BrokenCase{"two_parents.asf", 54, "hierarchy", "already has a parent (line 53)"},
        BrokenCase{"hierarchy_not_closed.asf", 52, "hierarchy", "not closed by 'end'"},
        BrokenCase{"unknown_bone_keyword.asf", 47, "colour", "unknown bone keyword"},
        BrokenCase{"wrong_value_count.amc", 6, "thigh", "3 dofs, got 2 values"},
        BrokenCase{"missing_bone.amc", 9, "shin", "frame 2 (line 9) has no values for bone 'shin'"},
        BrokenCase{"truncated_last_frame.amc", 9, "thigh", "frame 2 (line 9) has no values"},
        BrokenCase{"nan_value.amc", 7, "shin", "'nan'"},
        BrokenCase{"overflow_value.amc", 12, "shin", "'1e999'"},
        BrokenCase{"non_numeric.amc", 8, "spine", "value 2 of 2 of bone 'spine'"},
        BrokenCase{"zero_frames.amc", 3, "frames", "no frames"},
        BrokenCase{"frame_out_of_sequence.amc", 9, "frame", "expected 2, got 3"},
        BrokenCase{"unknown_bone.amc", 7, "knee", "unknown bone 'knee'"},
        BrokenCase{"bone_twice.amc", 8, "shin", "appears twice in frame 1 (first at line 7)"},
        BrokenCase{"values_before_frame.amc", 4, "frame", "expected a frame number"},
        BrokenCase{"unknown_header.amc", 3, ":radian", "unknown AMC header"},
        BrokenCase{"bad_frame_number.amc", 9, "frame", "'2x'"}));

// ---- The shared CMU clips (skipped when ../shared/data/mocap is absent). ----

TEST(SharedCmuAsfAmc, EverySkeletonAndClipLoads) {
  SWARMCAP_REQUIRE_SHARED_MOCAP(dir);
  struct Clip {
    const char* amc;
    const char* asf;
    int frames;
    double root_y_units;  // frame 0, from the file
  };
  const Clip clips[] = {
      {"cmu_s02_walk_t01.amc", "cmu_s02.asf", 343, 16.7048},
      {"cmu_s02_jog_t03.amc", "cmu_s02.asf", 173, 16.95},
      {"cmu_s02_jump_t04.amc", "cmu_s02.asf", 483, 17.861},
      {"cmu_s09_run_t01.amc", "cmu_s09.asf", 148, 17.6356},
      {"cmu_s127_run_t03.amc", "cmu_s127.asf", 332, 17.1586},
      {"cmu_s127_runjump_t22.amc", "cmu_s127.asf", 359, 14.7819},
      {"cmu_s127_stretch-rom_t02.amc", "cmu_s127.asf", 1760, 17.9104},
  };
  const double unit_m = 0.0254 / 0.45;
  for (const char* asf : {"cmu_s02.asf", "cmu_s09.asf", "cmu_s127.asf"}) {
    AsfInfo info;
    Skeleton s = ReadAsf(dir + "/" + asf, {}, &info);
    EXPECT_EQ(info.bones.size(), 30u) << asf;
    EXPECT_EQ(s.joints.size(), 31u) << asf;
    // root 6 + ten 3-dof + eight 2-dof + ten 1-dof bones.
    EXPECT_EQ(s.num_channels, 6 + 30 + 16 + 10) << asf;
    EXPECT_NEAR(info.metres_per_unit, 0.05644, 1e-5) << asf;
    EXPECT_GT(s.RestHeight(), 1.5) << asf;
    EXPECT_LT(s.RestHeight(), 2.0) << asf;
    for (size_t j = 0; j < s.joints.size(); ++j) {
      if (s.joints[j].parent >= 0) {
        EXPECT_LT(s.joints[j].parent, static_cast<int>(j));
      }
    }
  }
  for (const Clip& c : clips) {
    MotionClip clip = ReadAmc(dir + "/" + c.amc, dir + "/" + c.asf, {});
    EXPECT_EQ(clip.motion.num_frames(), c.frames) << c.amc;
    EXPECT_EQ(clip.skeleton.name, std::string(c.asf).substr(0, std::string(c.asf).size() - 4));
    const double root_y = clip.motion.values(0, 1);
    EXPECT_NEAR(root_y, c.root_y_units * unit_m, 1e-9) << c.amc;
    EXPECT_GT(root_y, 0.8) << c.amc;  // hip height in metres
    EXPECT_LT(root_y, 1.05) << c.amc;
    EXPECT_TRUE(clip.motion.values.allFinite()) << c.amc;
  }
}

// The longest shared AMC parses whole; the time is recorded, not asserted
// (speed is measured in benchmarks: a loaded machine fails timed unit tests).
TEST(SharedCmuAsfAmc, LongestClipParses) {
  SWARMCAP_REQUIRE_SHARED_MOCAP(dir);
  const std::string asf = dir + "/cmu_s127.asf";
  const std::string amc = dir + "/cmu_s127_stretch-rom_t02.amc";
  const std::string text = ReadFileToString(amc);
  AsfInfo info;
  Skeleton s = ReadAsf(asf, {}, &info);
  const auto t0 = std::chrono::steady_clock::now();
  Motion m = ParseAmc(text, amc, s, info);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(m.num_frames(), 1760);
  RecordProperty("parse_seconds", std::to_string(seconds));
}

}  // namespace
}  // namespace swarmcap
