// Every BVH swarmcap writes is valid for strict readers (Blender,
// MotionBuilder-style; tests/bvh_grammar.h) and reads back through our
// reader with the same joint positions: subject.bvh of a take made from a
// BVH clip, from ASF/AMC and from a built-in motion, and the tracker's
// motion.bvh. And SOURCES.md's position-channel rule on a BVH with 6
// channels on every joint (game-engine exports): the oracle floor equals
// the 3-channel file's.
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "swarmcap/body/builtin_skeleton.h"
#include "swarmcap/body/joint_mapping.h"
#include "swarmcap/body/source_markers.h"
#include "swarmcap/io/asf_amc.h"
#include "swarmcap/io/bvh.h"
#include "swarmcap/io/take_files.h"
#include "swarmcap/synth/procedural.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"
#include "tests/bvh_grammar.h"
#include "tests/cli_testing.h"
#include "tests/testing.h"

namespace swarmcap {
namespace {
namespace fs = std::filesystem;
using testing::CheckStrictBvh;
using testing::TestData;

using Result = swarmcap::testing::CliResult;
using swarmcap::testing::RunCli;

std::string Tmp(const std::string& name) { return swarmcap::testing::FreshTempPath("swarmcap_bvhx_", name); }

double MaxJointDifference(const MotionClip& a, const MotionClip& b) {
  const auto pa = SkeletonJointPositions(a.skeleton, a.motion);
  const auto pb = SkeletonJointPositions(b.skeleton, b.motion);
  EXPECT_EQ(pa.size(), pb.size());
  double worst = 0;
  for (size_t f = 0; f < pa.size() && f < pb.size(); ++f) {
    // Joints by name: a re-read skeleton keeps every joint (the writer adds none).
    for (size_t j = 0; j < a.skeleton.joints.size(); ++j) {
      const int k = b.skeleton.FindJoint(a.skeleton.joints[j].name);
      EXPECT_GE(k, 0) << a.skeleton.joints[j].name;
      if (k < 0) return 1e9;
      worst = std::max(worst, (pa[f].col(static_cast<Eigen::Index>(j)) - pb[f].col(k)).norm());
    }
  }
  return worst;
}

// Strict grammar + round trip through our reader.
void ExpectStrictAndRoundTrips(const MotionClip& clip, const std::string& what) {
  SCOPED_TRACE(what);
  const std::string text = BvhToString(clip);
  EXPECT_EQ(CheckStrictBvh(text), "");
  MotionReadOptions ro;
  ro.units = "m";
  MotionClip copy = clip;
  copy.info.metres_per_unit = 1.0;
  const MotionClip back = ParseBvh(BvhToString(copy), what + ".bvh", ro);
  EXPECT_LT(MaxJointDifference(clip, back), 1e-5);  // 0.01 mm: 6 decimals of a metre per value
}

TEST(BvhGrammar, CheckerRejectsWhatStrictReadersReject) {
  const std::string good =
      "HIERARCHY\nROOT a\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition Zposition\n JOINT b\n {\n  OFFSET 0 1 0\n"
      "  CHANNELS 3 Zrotation Xrotation Yrotation\n  End Site\n  {\n   OFFSET 0 1 0\n  }\n }\n}\nMOTION\n"
      "Frames: 2\nFrame Time: 0.1\n0 0 0 0 0 0\n1 1 1 1 1 1\n";
  EXPECT_EQ(CheckStrictBvh(good), "");
  auto replace = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    t.replace(t.find(from), from.size(), to);
    return t;
  };
  EXPECT_NE(CheckStrictBvh(replace("  CHANNELS 3 Zrotation Xrotation Yrotation\n", "")), "");  // no CHANNELS
  EXPECT_NE(CheckStrictBvh(replace(" JOINT b", " End Site\n {\n  OFFSET 0 0 0\n }\n JOINT b")), "");  // beside
  EXPECT_NE(CheckStrictBvh(replace("1 1 1 1 1 1\n", "1 1 1 1 1\n")), "");            // values
  EXPECT_NE(CheckStrictBvh(replace("Frames: 2", "Frames: 3")), "");
  EXPECT_NE(CheckStrictBvh(replace("  End Site\n  {\n   OFFSET 0 1 0\n  }\n", "")), "");  // leaf without end
  EXPECT_NE(CheckStrictBvh(replace("CHANNELS 3 Z", "CHANNELS 4 Z")), "");
  // One or two rotation channels: Blender's importer fails on them.
  const std::string one_rotation =
      "HIERARCHY\nROOT a\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition Zposition\n JOINT b\n {\n  OFFSET 0 1 0\n"
      "  CHANNELS 1 Zrotation\n  End Site\n  {\n   OFFSET 0 1 0\n  }\n }\n}\nMOTION\nFrames: 2\nFrame Time: 0.1\n"
      "0 0 0 0\n1 1 1 1\n";
  EXPECT_NE(CheckStrictBvh(one_rotation).find("rotation channels"), std::string::npos) << CheckStrictBvh(one_rotation);
}

TEST(BvhExport, EveryKindOfClipIsStrictAndRoundTrips) {
  ExpectStrictAndRoundTrips(ReadBvh(TestData("bvh/simple.bvh")), "simple.bvh");
  MotionReadOptions ro;
  ro.skeleton_path = TestData("asf/tiny.asf");
  ExpectStrictAndRoundTrips(ReadAmc(TestData("asf/tiny.amc"), ro.skeleton_path, ro), "tiny.amc");
  ExpectStrictAndRoundTrips(ReadAsfAsClip(TestData("asf/tiny.asf"), ro), "tiny.asf");
  ExpectStrictAndRoundTrips(BuiltinRestClip(), "builtin rest");
  ExpectStrictAndRoundTrips(ProceduralMotion("walk", BuiltinSkeleton(), ProceduralOptions{}), "builtin walk");
  const std::string dir = testing::SharedMocapDir();
  if (dir.empty()) return;
  for (const char* name : {"cmu_s02_walk_t01.bvh", "accad_female1_run_C03.bvh", "cmumrl_s16_jump_t01.bvh"}) {
    ExpectStrictAndRoundTrips(ReadBvh(dir + "/" + name), name);
  }
  ro.skeleton_path = dir + "/cmu_s02.asf";
  ExpectStrictAndRoundTrips(ReadAmc(dir + "/cmu_s02_jog_t03.amc", ro.skeleton_path, ro), "cmu_s02_jog_t03.amc");
}

// The clip with Xposition Yposition Zposition added to every non-root joint
// (value: the joint's OFFSET, so the motion is the same), its OFFSET lines
// multiplied by `offset_scale` (what the position channels must override).
MotionClip SixChannels(const MotionClip& clip, double offset_scale) {
  MotionClip out = clip;
  Skeleton& s = out.skeleton;
  std::vector<std::vector<int>> column_of(s.joints.size());  // new column of each old channel
  int next = 0;
  std::vector<int> added(s.joints.size(), 0);
  for (size_t j = 0; j < s.joints.size(); ++j) {
    SkeletonJoint& joint = s.joints[j];
    bool has_position = false;
    for (Channel c : joint.channels) has_position |= !IsRotation(c);
    joint.first_channel = next;
    if (joint.parent >= 0 && !has_position) {
      added[j] = 3;
      joint.channels.insert(joint.channels.begin(), {Channel::kXposition, Channel::kYposition, Channel::kZposition});
      for (int& k : joint.rotation_order) k += 3;
    }
    next += static_cast<int>(joint.channels.size());
  }
  s.num_channels = next;
  out.motion.values.resize(clip.motion.num_frames(), next);
  for (size_t j = 0; j < s.joints.size(); ++j) {
    const SkeletonJoint& before = clip.skeleton.joints[j];
    SkeletonJoint& joint = s.joints[j];
    for (int f = 0; f < clip.motion.num_frames(); ++f) {
      for (int k = 0; k < added[j]; ++k) out.motion.values(f, joint.first_channel + k) = before.offset[k];
      for (size_t k = 0; k < before.channels.size(); ++k) {
        out.motion.values(f, joint.first_channel + added[j] + static_cast<int>(k)) =
            clip.motion.values(f, before.first_channel + static_cast<int>(k));
      }
    }
    if (joint.parent >= 0) joint.offset *= offset_scale;
  }
  return out;
}

TEST(BvhSixChannels, PositionChannelsReplaceOffsetsForTheSkeletonToo) {
  const MotionClip walk = ProceduralMotion("walk", BuiltinSkeleton(), ProceduralOptions{});
  MotionClip three = walk;
  three.info.metres_per_unit = MetresPerUnit("cm");
  MotionClip six = SixChannels(three, 0.37);  // OFFSETs that would read as the wrong unit
  const MotionClip a = ParseBvh(BvhToString(three), "three.bvh");
  const MotionClip b = ParseBvh(BvhToString(six), "six.bvh");
  EXPECT_EQ(b.info.metres_per_unit, a.info.metres_per_unit) << b.info.units_source;
  EXPECT_NEAR(b.skeleton.RestHeight(), a.skeleton.RestHeight(), 1e-6);
  EXPECT_LT(MaxJointDifference(a, b), 1e-6);
  // The bones (OFFSETs) are the channels', for the body model.
  for (size_t j = 1; j < a.skeleton.joints.size(); ++j) {
    EXPECT_LT((b.skeleton.joints[j].offset - a.skeleton.joints[j].offset).norm(), 1e-7) << a.skeleton.joints[j].name;
  }
  EXPECT_EQ(CheckStrictBvh(BvhToString(b)), "");
}

TEST(BvhSixChannels, ImplausibleHeightIsRefusedUnlessUnitsAreGiven) {
  MotionClip tiny = BuiltinRestClip();
  tiny.info.metres_per_unit = 1.0;
  for (auto& j : tiny.skeleton.joints) j.offset *= 0.1;  // 0.17 m tall: no unit makes it a person
  const std::string text = BvhToString(tiny);
  try {
    ParseBvh(text, "tiny.bvh");
    ADD_FAILURE() << "a 0.17 m subject was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--units"), std::string::npos) << e.what();
  }
  MotionReadOptions ro;
  ro.units = "m";
  EXPECT_NO_THROW(ParseBvh(text, "tiny.bvh", ro));
  const std::string path = Tmp("tiny.bvh");
  WriteFileAtomically(path, text);
  const Result r = RunCli("info " + path);
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("--units"), std::string::npos) << r.out;
  EXPECT_EQ(RunCli("info " + path + " --units m").code, 0);
  fs::remove(path);
}

double FloorMm(const std::string& clip, const std::string& name, const std::string& extra = "") {
  const std::string take = Tmp(name + "_take"), fit = Tmp(name + "_fit");
  Result r = RunCli("synth --motion " + clip + " --out " + take + " " + extra);
  EXPECT_EQ(r.code, 0) << r.out;
  r = RunCli("fit --json --take " + take + " --out " + fit);
  EXPECT_EQ(r.code, 0) << r.out;
  double mean = 1e9;
  try {
    mean = nlohmann::json::parse(r.out.substr(r.out.find('{')))["mean_mm"].get<double>();
  } catch (const std::exception& e) {
    ADD_FAILURE() << e.what() << ": " << r.out;
  }
  EXPECT_EQ(CheckStrictBvh(ReadFileToString(take + "/subject.bvh")), "") << name;
  fs::remove_all(take);
  fs::remove_all(fit);
  return mean;
}

TEST(BvhSixChannels, OracleFloorEqualsTheThreeChannelFile) {
  ProceduralOptions po;
  po.duration_s = 1.0;
  MotionClip three = ProceduralMotion("walk", BuiltinSkeleton(), po);
  three.info.metres_per_unit = MetresPerUnit("cm");
  const std::string p3 = Tmp("walk3.bvh"), p6 = Tmp("walk6.bvh");
  WriteFileAtomically(p3, BvhToString(three));
  WriteFileAtomically(p6, BvhToString(SixChannels(three, 0.37)));
  const double floor3 = FloorMm(p3, "walk3");
  const double floor6 = FloorMm(p6, "walk6");
  EXPECT_LT(floor6, 5.0);
  EXPECT_NEAR(floor6, floor3, 0.01);
  fs::remove(p3);
  fs::remove(p6);
}

TEST(BvhSixChannels, SharedClipsFloorEqualsTheThreeChannelFile) {
  SWARMCAP_REQUIRE_SHARED_MOCAP(dir);
  for (const char* name : {"cmu_s02_walk_t01.bvh", "accad_female1_walk_B03.bvh"}) {
    SCOPED_TRACE(name);
    const MotionClip clip = ReadBvh(dir + "/" + name);
    const std::string p6 = Tmp(std::string("six_") + name);
    WriteFileAtomically(p6, BvhToString(SixChannels(clip, 0.0)));  // OFFSETs all zero
    const double floor3 = FloorMm(dir + "/" + name, "s3", "--frames 0:12");
    const double floor6 = FloorMm(p6, "s6", "--frames 0:12");
    EXPECT_LT(floor6, 5.0);
    EXPECT_NEAR(floor6, floor3, 0.01);
    fs::remove(p6);
  }
}

// Markers of the 19-marker set computed from a motion.bvh through our reader.
MarkerTrack MarkersOfBvh(const std::string& path) {
  MotionReadOptions ro;
  ro.units = "m";
  const MotionClip clip = ReadBvh(path, ro);
  const JointMapping mapping = MapSkeleton(clip.skeleton);
  const SourceMarkerSet set = SourceMarkerSet::Make(clip.skeleton, mapping);
  MarkerTrack out;
  for (int f = 0; f < clip.motion.num_frames(); ++f) {
    out.frames.push_back(f);
    out.positions.push_back(set.Compute(clip.skeleton, clip.motion.values.row(f).transpose()));
  }
  return out;
}

// A take, its subject.bvh, and the tracker's motion.bvh: strict, and the
// motion's markers equal markers.csv.
void ExpectTakeAndTrackBvhsAreStrict(const std::string& synth_args, const std::string& name) {
  SCOPED_TRACE(name);
  const std::string take = Tmp(name + "_take"), track = Tmp(name + "_track");
  Result r = RunCli("synth " + synth_args + " --out " + take);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(CheckStrictBvh(ReadFileToString(take + "/subject.bvh")), "");
  r = RunCli("track --quiet --take " + take + " --out " + track +
             " --init truth --particles 8 --iterations 2 --head-particles 4 --head-iterations 2 --no-refine "
             "--recovery-sweeps 0 --threads 1");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(CheckStrictBvh(ReadFileToString(track + "/motion.bvh")), "");
  const MarkerTrack from_bvh = MarkersOfBvh(track + "/motion.bvh");
  const MarkerTrack csv = ReadMarkerCsv(track + "/markers.csv");
  ASSERT_EQ(from_bvh.size(), csv.size());
  double worst = 0;
  for (int i = 0; i < csv.size(); ++i) worst = std::max(worst, (from_bvh.positions[i] - csv.positions[i]).cwiseAbs().maxCoeff());
  EXPECT_LT(worst, 2e-5);  // 0.02 mm (6 decimals in the file)
  fs::remove_all(take);
  fs::remove_all(track);
}

TEST(BvhExport, BuiltinTakeAndTrackOutputAreStrict) {
  ExpectTakeAndTrackBvhsAreStrict("--motion builtin:walk --duration-s 0.2", "builtin");
}

TEST(BvhExport, AsfAmcAndBvhTakesAndTrackOutputAreStrict) {
  SWARMCAP_REQUIRE_SHARED_MOCAP(dir);
  ExpectTakeAndTrackBvhsAreStrict("--motion " + dir + "/cmu_s02_walk_t01.amc --skeleton " + dir +
                                      "/cmu_s02.asf --frames 0:3",
                                  "amc");
  ExpectTakeAndTrackBvhsAreStrict("--motion " + dir + "/accad_female1_run_C03.bvh --frames 0:3", "bvh");
}

}  // namespace
}  // namespace swarmcap
