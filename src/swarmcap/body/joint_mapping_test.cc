#include "swarmcap/body/joint_mapping.h"

#include <gtest/gtest.h>

#include "swarmcap/body/body_test_util.h"
#include "swarmcap/body/builtin_skeleton.h"
#include "swarmcap/util/error.h"
#include "tests/testing.h"

namespace swarmcap {
namespace {

using testing::Renamed;

const std::map<std::string, std::string>& CmuTable() { return MappingTable("cmu"); }

TEST(JointMapping, BuiltinSkeletonUsesTheCmuTable) {
  const JointMapping m = MapSkeleton(BuiltinSkeleton());
  EXPECT_EQ(m.method, "table:cmu");
  EXPECT_EQ(m.source, CmuTable());
  EXPECT_EQ(m.source.size(), static_cast<size_t>(kNumMappingKeys));
  EXPECT_EQ(m.source.at("l_hand_end"), "LeftHandIndex1");
  EXPECT_EQ(m.source.at("r_toe_end"), "RightToeBase");
}

TEST(JointMapping, HeuristicAgreesWithEveryTable) {
  struct Case {
    Skeleton skeleton;
    std::string family;
  };
  const Case cases[] = {{BuiltinSkeleton(), "cmu"},
                        {testing::AsfLikeSkeleton(), "cmu-asf"},
                        {testing::AccadLikeSkeleton(), "accad"},
                        {testing::MrlLikeSkeleton(), "cmumrl"}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.family);
    const JointMapping table = MapSkeleton(c.skeleton);
    EXPECT_EQ(table.method, "table:" + c.family);
    EXPECT_EQ(table.source, MappingTable(c.family));
    const JointMapping h = HeuristicMapping(c.skeleton);
    EXPECT_EQ(h.source, MappingTable(c.family));
    EXPECT_TRUE(MappingProblems(c.skeleton, h).empty());
  }
}

TEST(JointMapping, MrlNeckIsTheHeadOriginAndAccadHandIsTheHandEnd) {
  EXPECT_EQ(MappingTable("cmumrl").at("neck"), "head");
  EXPECT_EQ(MappingTable("cmumrl").at("l_wrist"), "lhand");
  EXPECT_EQ(MappingTable("cmumrl").at("l_hand_end"), "lhand");
  EXPECT_EQ(MappingTable("accad").at("r_hand_end"), "RightHand");
  EXPECT_EQ(MappingTable("cmu-asf").at("neck"), "lowerneck");
  EXPECT_EQ(MappingTable("cmu-asf").at("r_hand_end"), "rfingers");
}

// Expected result: the cmu table with every name passed through `rename`.
std::map<std::string, std::string> RenamedTable(
    const std::function<std::string(const std::string&)>& rename) {
  std::map<std::string, std::string> out;
  for (const auto& [k, v] : CmuTable()) out[k] = rename(v);
  return out;
}

TEST(JointMapping, HeuristicHandlesMixamoPrefixes) {
  auto rename = [](const std::string& n) { return "mixamorig:" + n; };
  const Skeleton s = Renamed(BuiltinSkeleton(), rename);
  const JointMapping m = MapSkeleton(s);
  EXPECT_EQ(m.method, "heuristic");
  EXPECT_EQ(m.source, RenamedTable(rename));
}

TEST(JointMapping, HeuristicHandlesSideSuffixesAndOtherWords) {
  // UpperArm_L / LowerLeg_R style.
  const std::map<std::string, std::string> suffix = {
      {"Hips", "Pelvis"},          {"LHipJoint", "HipJoint_L"},   {"LeftUpLeg", "UpperLeg_L"},
      {"LeftLeg", "LowerLeg_L"},   {"LeftFoot", "Foot_L"},        {"LeftToeBase", "Toe_L"},
      {"RHipJoint", "HipJoint_R"}, {"RightUpLeg", "UpperLeg_R"},  {"RightLeg", "LowerLeg_R"},
      {"RightFoot", "Foot_R"},     {"RightToeBase", "Toe_R"},     {"Spine1", "Chest"},
      {"Neck1", "Neck2"},          {"LeftShoulder", "Clavicle_L"}, {"LeftArm", "UpperArm_L"},
      {"LeftForeArm", "LowerArm_L"}, {"LeftHand", "Hand_L"},      {"LeftFingerBase", "Palm_L"},
      {"LeftHandIndex1", "Index1_L"}, {"LThumb", "Thumb_L"},      {"RightShoulder", "Clavicle_R"},
      {"RightArm", "UpperArm_R"},  {"RightForeArm", "LowerArm_R"}, {"RightHand", "Hand_R"},
      {"RightFingerBase", "Palm_R"}, {"RightHandIndex1", "Index1_R"}, {"RThumb", "Thumb_R"}};
  // Blender (rigify-like) style: thigh.L, shin.L, upper_arm.L, shoulder.L = clavicle.
  const std::map<std::string, std::string> blender = {
      {"Hips", "hips"},             {"LeftUpLeg", "thigh.L"},      {"LeftLeg", "shin.L"},
      {"LeftFoot", "foot.L"},       {"LeftToeBase", "toe.L"},      {"RightUpLeg", "thigh.R"},
      {"RightLeg", "shin.R"},       {"RightFoot", "foot.R"},       {"RightToeBase", "toe.R"},
      {"LeftShoulder", "shoulder.L"}, {"LeftArm", "upper_arm.L"},  {"LeftForeArm", "forearm.L"},
      {"LeftHand", "hand.L"},       {"LeftHandIndex1", "index.01.L"},
      {"RightShoulder", "shoulder.R"}, {"RightArm", "upper_arm.R"}, {"RightForeArm", "forearm.R"},
      {"RightHand", "hand.R"},      {"RightHandIndex1", "index.01.R"},
      {"Neck", "neck"},             {"Head", "head"}};
  // 3ds Max biped: "Bip01 L Thigh".
  const std::map<std::string, std::string> biped = {
      {"Hips", "Bip01 Pelvis"},       {"LeftUpLeg", "Bip01 L Thigh"},  {"LeftLeg", "Bip01 L Calf"},
      {"LeftFoot", "Bip01 L Foot"},   {"LeftToeBase", "Bip01 L Toe0"}, {"RightUpLeg", "Bip01 R Thigh"},
      {"RightLeg", "Bip01 R Calf"},   {"RightFoot", "Bip01 R Foot"},   {"RightToeBase", "Bip01 R Toe0"},
      {"LeftShoulder", "Bip01 L Clavicle"}, {"LeftArm", "Bip01 L UpperArm"},
      {"LeftForeArm", "Bip01 L Forearm"}, {"LeftHand", "Bip01 L Hand"},
      {"LeftFingerBase", "Bip01 L Palm"}, {"LeftHandIndex1", "Bip01 L Finger1"},
      {"RightShoulder", "Bip01 R Clavicle"}, {"RightArm", "Bip01 R UpperArm"},
      {"RightForeArm", "Bip01 R Forearm"}, {"RightHand", "Bip01 R Hand"},
      {"RightFingerBase", "Bip01 R Palm"}, {"RightHandIndex1", "Bip01 R Finger1"},
      {"Neck", "Bip01 Neck"},         {"Neck1", "Bip01 Neck1"},        {"Head", "Bip01 Head"}};
  for (const auto* names : {&suffix, &blender, &biped}) {
    auto rename = [names](const std::string& n) {
      auto it = names->find(n);
      return it == names->end() ? n : it->second;
    };
    const Skeleton s = Renamed(BuiltinSkeleton(), rename);
    SCOPED_TRACE(s.joints[0].name + " / " + s.joints[s.FindJoint(rename("LeftArm"))].name);
    const JointMapping m = MapSkeleton(s);
    EXPECT_EQ(m.method, "heuristic");
    EXPECT_EQ(m.source, RenamedTable(rename));
  }
}

TEST(JointMapping, HeuristicIsCaseInsensitive) {
  auto upper = [](const std::string& n) {
    std::string out = n;
    for (char& c : out) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    return out;
  };
  // All caps loses the CamelCase word boundaries: LEFTUPLEG still parses.
  for (const Skeleton& base : {BuiltinSkeleton(), testing::AsfLikeSkeleton()}) {
    const Skeleton s = Renamed(base, upper);
    const JointMapping m = MapSkeleton(s);
    EXPECT_EQ(m.method, "heuristic");
    std::map<std::string, std::string> want;
    const std::string family = base.name == "builtin" ? "cmu" : "cmu-asf";
    for (const auto& [k, v] : MappingTable(family)) want[k] = upper(v);
    EXPECT_EQ(m.source, want) << family;
  }
}

TEST(JointMapping, MissingJointsErrorNamesAllKeysAndTheJoints) {
  const Skeleton s = Renamed(BuiltinSkeleton(), std::map<std::string, std::string>{
                                                    {"LeftForeArm", "Xyz1"},
                                                    {"RightForeArm", "Xyz2"},
                                                    {"Head", "Skull"}});
  try {
    MapSkeleton(s);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string what = e.what();
    for (const char* key : {"l_elbow", "l_wrist", "l_hand_end", "r_elbow", "r_wrist",
                            "r_hand_end", "head_end"}) {
      EXPECT_NE(what.find(key), std::string::npos) << key << " in " << what;
    }
    EXPECT_EQ(what.find("r_toe_end"), std::string::npos) << what;
    for (const char* joint : {"Hips", "Xyz1", "Xyz2", "Skull", "LeftHandIndex1"}) {
      EXPECT_NE(what.find(joint), std::string::npos) << joint << " in " << what;
    }
    EXPECT_EQ(e.where().field, "joint mapping");
  }
}

TEST(JointMapping, FileOverridesKeysAndAnchorsTheHeuristic) {
  const std::string file = swarmcap::testing::TestData("body/mapping_elbows.json");
  const Skeleton s = Renamed(BuiltinSkeleton(), std::map<std::string, std::string>{
                                                    {"LeftForeArm", "Xyz1"},
                                                    {"RightForeArm", "Xyz2"}});
  const JointMapping m = MapSkeleton(s, file);
  EXPECT_EQ(m.method, "file:" + file);
  std::map<std::string, std::string> want = CmuTable();
  want["l_elbow"] = "Xyz1";
  want["r_elbow"] = "Xyz2";
  EXPECT_EQ(m.source, want);
}

TEST(JointMapping, FileOverridesATable) {
  const std::string file = swarmcap::testing::TestData("body/mapping_hand_ends.json");
  const JointMapping m = MapSkeleton(BuiltinSkeleton(), file);
  EXPECT_EQ(m.method, "file:" + file);
  EXPECT_EQ(m.source.at("l_hand_end"), "LeftFingerBase");
  EXPECT_EQ(m.source.at("r_hand_end"), "RightFingerBase");
  EXPECT_EQ(m.source.at("l_elbow"), "LeftForeArm");
}

TEST(JointMapping, BadFilesNameFileLineAndKey) {
  struct Case {
    const char* file;
    int line;
    const char* field;
    const char* text;
  };
  const Case cases[] = {
      {"body/mapping_unknown_key.json", 3, "l_fingers", "unknown mapping key"},
      {"body/mapping_unknown_joint.json", 4, "r_knee", "no joint 'RightKnee'"},
      {"body/mapping_not_string.json", 2, "pelvis", "expected a joint name"},
      {"body/mapping_syntax.json", 3, "", "invalid JSON"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.file);
    const std::string path = swarmcap::testing::TestData(c.file);
    try {
      MapSkeleton(BuiltinSkeleton(), path);
      ADD_FAILURE() << "expected InputError";
    } catch (const InputError& e) {
      EXPECT_EQ(e.where().file, path);
      EXPECT_EQ(e.where().line, c.line) << e.what();
      EXPECT_EQ(e.where().field, c.field);
      EXPECT_NE(std::string(e.what()).find(c.text), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(MapSkeleton(BuiltinSkeleton(), "tests/data/body/no_such_file.json"), InputError);
}

TEST(JointMapping, ProblemsReportABrokenTree) {
  JointMapping m{CmuTable(), "test"};
  EXPECT_TRUE(MappingProblems(BuiltinSkeleton(), m).empty());
  m.source["l_elbow"] = "RightForeArm";  // below r_shoulder, and r_elbow's joint too
  auto problems = MappingProblems(BuiltinSkeleton(), m);
  ASSERT_FALSE(problems.empty());
  EXPECT_NE(problems[0].find("both name joint 'RightForeArm'"), std::string::npos) << problems[0];

  m = JointMapping{CmuTable(), "test"};
  m.source["l_wrist"] = "LeftFingerBase";  // then LeftHand lies between elbow and wrist: fine,
  EXPECT_TRUE(MappingProblems(BuiltinSkeleton(), m).empty());  // it is locked
  m.source["l_hand_end"] = "LThumb";  // beside the wrist: carried by the elbow
  problems = MappingProblems(BuiltinSkeleton(), m);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].find("l_hand_end"), std::string::npos) << problems[0];

  m = JointMapping{CmuTable(), "test"};
  m.source["neck"] = "LeftShoulder";  // then the left arm hangs below the neck
  problems = MappingProblems(BuiltinSkeleton(), m);
  ASSERT_FALSE(problems.empty());
  EXPECT_NE(problems[0].find("l_shoulder"), std::string::npos) << problems[0];

  m = JointMapping{CmuTable(), "test"};
  m.source["head_end"] = "Spine1";  // several children, no End Site
  problems = MappingProblems(BuiltinSkeleton(), m);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].find("no end point"), std::string::npos) << problems[0];
}

}  // namespace
}  // namespace swarmcap
