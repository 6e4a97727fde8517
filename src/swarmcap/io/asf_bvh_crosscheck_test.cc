// Cross-check of the ASF/AMC reader against the BVH reader on the same CMU
// trial (02_01), as described in ../shared/data/mocap/SOURCES.md section 5:
// cmu_s02_walk_t01.amc + cmu_s02.asf against the cgspeed conversion
// cmu_s02_walk_t01.bvh. The BVH's frame 0 is a T-pose; AMC frame k is BVH
// frame k + 1. The cgspeed skeleton zeroes the thorax, lwrist and rwrist
// bones; with those lengths set to 0 in the ASF the two readers must give
// the same world joint positions.
#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "swarmcap/io/asf_amc.h"
#include "swarmcap/io/bvh.h"
#include "swarmcap/util/text.h"
#include "tests/testing.h"

namespace swarmcap {
namespace {

// ASF bone (its start) and the BVH joint whose origin sits there.
struct Pair {
  const char* asf;
  const char* bvh;
};

// Pelvis, legs and spine up to the thorax start: unaffected by the zeroed bones.
const std::vector<Pair> kLowerBody = {
    {"root", "Hips"},           {"lhipjoint", "LHipJoint"}, {"lfemur", "LeftUpLeg"},
    {"ltibia", "LeftLeg"},      {"lfoot", "LeftFoot"},      {"ltoes", "LeftToeBase"},
    {"rhipjoint", "RHipJoint"}, {"rfemur", "RightUpLeg"},   {"rtibia", "RightLeg"},
    {"rfoot", "RightFoot"},     {"rtoes", "RightToeBase"},  {"lowerback", "LowerBack"},
    {"upperback", "Spine"},     {"thorax", "Spine1"},
};
// Everything after the thorax (shifted by the thorax bone when it is kept).
const std::vector<Pair> kUpperBody = {
    {"lowerneck", "Neck"},        {"upperneck", "Neck1"},       {"head", "Head"},
    {"lclavicle", "LeftShoulder"}, {"lhumerus", "LeftArm"},      {"lradius", "LeftForeArm"},
    {"lwrist", "LeftHand"},       {"rclavicle", "RightShoulder"}, {"rhumerus", "RightArm"},
    {"rradius", "RightForeArm"},  {"rwrist", "RightHand"},
};
// After the wrists (shifted by the thorax and the wrist bones when kept).
const std::vector<Pair> kHands = {
    {"lhand", "LeftFingerBase"},  {"lfingers", "LeftHandIndex1"},  {"lthumb", "LThumb"},
    {"rhand", "RightFingerBase"}, {"rfingers", "RightHandIndex1"}, {"rthumb", "RThumb"},
};
// Bone ends against End Sites.
const std::vector<Pair> kEnds = {
    {"ltoes", "LeftToeBase"}, {"rtoes", "RightToeBase"},   {"head", "Head"},
    {"lfingers", "LeftHandIndex1"}, {"rfingers", "RightHandIndex1"},
    {"lthumb", "LThumb"},     {"rthumb", "RThumb"},
};

// Sets `length` of bone `bone` to 0 in ASF text.
std::string ZeroBoneLength(std::string text, const std::string& bone) {
  size_t at = text.find("name " + bone + "\n");
  if (at == std::string::npos) at = text.find("name " + bone + "\r");
  EXPECT_NE(at, std::string::npos) << bone;
  if (at == std::string::npos) return text;
  size_t len = text.find("length", at);
  size_t value = text.find_first_not_of(" \t", len + 6);
  size_t value_end = text.find_first_of(" \t\r\n", value);
  text.replace(value, value_end - value, "0");
  return text;
}

struct Stats {
  double mean_mm = 0.0;
  double max_mm = 0.0;
  double min_mm = 1e300;
};

class AsfBvhCrossCheck : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::SharedMocapDir();
    if (dir_.empty()) GTEST_SKIP() << "../shared/data/mocap not found (set SWARMCAP_MOCAP_DIR)";
    MotionReadOptions bvh_options;
    bvh_options.units = "cmu";
    bvh_ = ReadBvh(dir_ + "/cmu_s02_walk_t01.bvh", bvh_options);
    asf_text_ = ReadFileToString(dir_ + "/cmu_s02.asf");
    amc_text_ = ReadFileToString(dir_ + "/cmu_s02_walk_t01.amc");
  }

  // The AMC read with `asf_text` (the file's own units, 0.0254 / 0.45 m).
  MotionClip ReadAmcWith(const std::string& asf_text) {
    MotionClip clip;
    AsfInfo info;
    clip.skeleton = ParseAsf(asf_text, dir_ + "/cmu_s02.asf", {}, &info);
    clip.motion = ParseAmc(amc_text_, dir_ + "/cmu_s02_walk_t01.amc", clip.skeleton, info);
    return clip;
  }

  // Distances (mm) between ASF bone starts (or ends) and BVH joint origins (or
  // End Sites), AMC frame k against BVH frame k + 1, over every frame.
  Stats Compare(const MotionClip& amc, const std::vector<Pair>& pairs, bool ends) {
    Stats s;
    EXPECT_EQ(amc.motion.num_frames() + 1, bvh_.motion.num_frames());
    const int frames = std::min(amc.motion.num_frames(), bvh_.motion.num_frames() - 1);
    std::vector<Eigen::Isometry3d> wa, wb;
    long count = 0;
    for (int k = 0; k < frames; ++k) {
      SkeletonForwardKinematics(amc.skeleton, amc.motion.values.row(k).transpose(), &wa);
      SkeletonForwardKinematics(bvh_.skeleton, bvh_.motion.values.row(k + 1).transpose(), &wb);
      for (const Pair& p : pairs) {
        const int ja = amc.skeleton.FindJoint(p.asf), jb = bvh_.skeleton.FindJoint(p.bvh);
        EXPECT_GE(ja, 0) << p.asf;
        EXPECT_GE(jb, 0) << p.bvh;
        if (ja < 0 || jb < 0) return s;
        Eigen::Vector3d a = wa[ja].translation(), b = wb[jb].translation();
        if (ends) {
          const auto& ea = amc.skeleton.joints[ja].end_site;
          const auto& eb = bvh_.skeleton.joints[jb].end_site;
          EXPECT_TRUE(ea.has_value() && eb.has_value()) << p.asf << " / " << p.bvh;
          if (!ea || !eb) return s;
          a = wa[ja] * *ea;
          b = wb[jb] * *eb;
        }
        const double d_mm = (a - b).norm() * 1000.0;
        s.mean_mm += d_mm;
        s.max_mm = std::max(s.max_mm, d_mm);
        s.min_mm = std::min(s.min_mm, d_mm);
        ++count;
      }
    }
    if (count > 0) s.mean_mm /= static_cast<double>(count);
    return s;
  }

  std::string dir_;
  MotionClip bvh_;
  std::string asf_text_, amc_text_;
};

std::string ZeroedAsf(const std::string& text) {
  return ZeroBoneLength(ZeroBoneLength(ZeroBoneLength(text, "thorax"), "lwrist"), "rwrist");
}

TEST_F(AsfBvhCrossCheck, RestPosesLineUpWithTheZeroedBones) {
  MotionClip amc = ReadAmcWith(ZeroedAsf(asf_text_));
  Motion rest_a, rest_b;
  rest_a.values = Eigen::MatrixXd::Zero(1, amc.skeleton.num_channels);
  rest_b.values = Eigen::MatrixXd::Zero(1, bvh_.skeleton.num_channels);
  auto pa = SkeletonJointPositions(amc.skeleton, rest_a);
  auto pb = SkeletonJointPositions(bvh_.skeleton, rest_b);
  int compared = 0;
  for (const std::vector<Pair>* group : {&kLowerBody, &kUpperBody, &kHands}) {
    for (const Pair& p : *group) {
      const int ja = amc.skeleton.FindJoint(p.asf), jb = bvh_.skeleton.FindJoint(p.bvh);
      ASSERT_GE(ja, 0) << p.asf;
      ASSERT_GE(jb, 0) << p.bvh;
      const double d_mm = (pa[0].col(ja) - pb[0].col(jb)).norm() * 1000.0;
      EXPECT_LT(d_mm, 0.01) << p.asf << " / " << p.bvh;
      ++compared;
    }
  }
  EXPECT_EQ(compared, 31);
}

TEST_F(AsfBvhCrossCheck, WorldPositionsAgreeWithTheZeroedBones) {
  MotionClip amc = ReadAmcWith(ZeroedAsf(asf_text_));
  ASSERT_EQ(amc.motion.num_frames(), 343);
  ASSERT_EQ(bvh_.motion.num_frames(), 344);
  const Stats lower = Compare(amc, kLowerBody, false), upper = Compare(amc, kUpperBody, false),
              hands = Compare(amc, kHands, false), ends = Compare(amc, kEnds, true);
  const double n_lower = static_cast<double>(kLowerBody.size()),
               n_upper = static_cast<double>(kUpperBody.size()),
               n_hands = static_cast<double>(kHands.size()),
               n_ends = static_cast<double>(kEnds.size());
  const double mean_mm = (lower.mean_mm * n_lower + upper.mean_mm * n_upper +
                          hands.mean_mm * n_hands + ends.mean_mm * n_ends) /
                         (n_lower + n_upper + n_hands + n_ends);
  const double max_mm = std::max({lower.max_mm, upper.max_mm, hands.max_mm, ends.max_mm});
  RecordProperty("mean_mm", std::to_string(mean_mm));
  RecordProperty("max_mm", std::to_string(max_mm));
  EXPECT_LT(mean_mm, 0.1) << "max " << max_mm << " mm";
  EXPECT_LT(max_mm, 0.5) << "mean " << mean_mm << " mm";
  std::printf("zeroed ASF vs BVH: mean %.5f mm, max %.5f mm\n", mean_mm, max_mm);
}

TEST_F(AsfBvhCrossCheck, UnmodifiedAsfDiffersOnlyAboveTheThorax) {
  MotionClip amc = ReadAmcWith(asf_text_);
  const Stats lower = Compare(amc, kLowerBody, false);
  EXPECT_LT(lower.max_mm, 0.1) << "mean " << lower.mean_mm;
  // The thorax bone (2.06807 units = 116.7 mm) is missing from the BVH, so
  // every joint above it is shifted by that vector on every frame.
  const Stats upper = Compare(amc, kUpperBody, false);
  EXPECT_GT(upper.min_mm, 80.0);
  EXPECT_LT(upper.max_mm, 150.0);
  EXPECT_NEAR(upper.mean_mm, 116.7, 1.0);
  // The hands are also missing the wrist bones: about 65 mm (SOURCES.md).
  const Stats hands = Compare(amc, kHands, false);
  EXPECT_NEAR(hands.mean_mm, 65.0, 15.0);
  std::printf("unmodified ASF vs BVH: lower max %.5f mm, upper %.2f..%.2f mm (mean %.2f), "
              "hands mean %.2f mm\n",
              lower.max_mm, upper.min_mm, upper.max_mm, upper.mean_mm, hands.mean_mm);
}

}  // namespace
}  // namespace swarmcap
