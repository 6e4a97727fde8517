#include "swarmcap/io/motion_io.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "swarmcap/util/error.h"
#include "tests/testing.h"

namespace swarmcap {
namespace {

using testing::TestData;

TEST(MotionIo, MetresPerUnitKnowsEveryUnit) {
  EXPECT_DOUBLE_EQ(MetresPerUnit("m"), 1.0);
  EXPECT_DOUBLE_EQ(MetresPerUnit("cm"), 0.01);
  EXPECT_DOUBLE_EQ(MetresPerUnit("mm"), 0.001);
  EXPECT_DOUBLE_EQ(MetresPerUnit("inch"), 0.0254);
  EXPECT_NEAR(MetresPerUnit("cmu"), 0.05644, 1e-5);
  EXPECT_DOUBLE_EQ(MetresPerUnit("cmu"), 0.0254 / 0.45);
  EXPECT_DOUBLE_EQ(MetresPerUnit("CM"), 0.01);
}

TEST(MotionIo, MetresPerUnitRejectsUnknownUnitsListingValidOnes) {
  try {
    MetresPerUnit("feet");
    FAIL();
  } catch (const UsageError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("'feet'"), std::string::npos) << what;
    for (const char* u : {"m", "cm", "mm", "inch", "cmu"}) {
      EXPECT_NE(what.find(u), std::string::npos) << what;
    }
  }
  EXPECT_THROW(MetresPerUnit(""), UsageError);
}

TEST(MotionIo, ReadMotionDispatchesBvh) {
  MotionClip clip = ReadMotion(TestData("bvh/simple.bvh"));
  EXPECT_EQ(clip.info.format, "bvh");
  EXPECT_EQ(clip.motion.num_frames(), 3);
  // Upper-case extension too.
  const std::string upper =
      (std::filesystem::temp_directory_path() / "swarmcap_motion_io_test_SIMPLE.BVH").string();
  std::filesystem::copy_file(TestData("bvh/simple.bvh"), upper,
                             std::filesystem::copy_options::overwrite_existing);
  EXPECT_EQ(ReadMotion(upper).info.format, "bvh");
  std::filesystem::remove(upper);
}

TEST(MotionIo, AmcWithoutSkeletonIsAnInputError) {
  try {
    ReadMotion("some/walk.amc");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.where().file, "some/walk.amc");
    EXPECT_EQ(e.where().field, "--skeleton");
    EXPECT_NE(e.message().find("--skeleton"), std::string::npos) << e.what();
  }
}

TEST(MotionIo, UnknownExtensionIsAnInputError) {
  try {
    ReadMotion("take.c3d");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.where().file, "take.c3d");
    EXPECT_NE(e.message().find(".c3d"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ReadMotion("no_extension"), InputError);
}

TEST(MotionIo, ReadMotionDispatchesAsfAndAmc) {
  SWARMCAP_REQUIRE_SHARED_MOCAP(dir);
  MotionReadOptions options;
  options.skeleton_path = dir + "/cmu_s02.asf";
  MotionClip amc = ReadMotion(dir + "/cmu_s02_walk_t01.amc", options);
  EXPECT_EQ(amc.info.format, "asf/amc");
  EXPECT_EQ(amc.motion.num_frames(), 343);
  MotionClip asf = ReadMotion(dir + "/cmu_s02.asf");
  EXPECT_EQ(asf.motion.num_frames(), 1);
  EXPECT_EQ(asf.skeleton.joints.size(), amc.skeleton.joints.size());
}

}  // namespace
}  // namespace swarmcap
