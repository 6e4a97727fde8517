#include "swarmcap/io/motion_io.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <unistd.h>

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
    ReadMotion("no/such/folder/walk.amc");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.where().file, "no/such/folder/walk.amc");
    EXPECT_EQ(e.where().field, "--skeleton");
    EXPECT_NE(e.message().find("--skeleton"), std::string::npos) << e.what();
  }
}

TEST(MotionIo, AmcFindsItsSubjectAsfBesideIt) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("swarmcap_find_asf_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  auto touch = [&](const char* name) { std::ofstream(dir / name) << "x"; };
  touch("cmu_s02_walk_t01.amc");
  // The only .asf of the folder, whatever its name.
  touch("subject.asf");
  EXPECT_EQ(FindSubjectAsf((dir / "cmu_s02_walk_t01.amc").string()), (dir / "subject.asf").string());
  // A name that starts the AMC's wins; the longest of those.
  touch("cmu_s02.asf");
  touch("cmu.asf");
  touch("cmu_s0.asf");  // not followed by '_' in the AMC's name: no match
  EXPECT_EQ(FindSubjectAsf((dir / "cmu_s02_walk_t01.amc").string()), (dir / "cmu_s02.asf").string());
  // CMU's own names: 02.asf for 02_01.amc.
  touch("02.asf");
  EXPECT_EQ(FindSubjectAsf((dir / "02_01.amc").string()), (dir / "02.asf").string());
  // Several .asf and none fits: an error listing nothing silently.
  try {
    FindSubjectAsf((dir / "walk.amc").string());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.where().field, "--skeleton");
  }
  // Two that fit equally: an error naming both.
  touch("03.ASF");
  fs::remove(dir / "02.asf");
  touch("03.asf");
  try {
    FindSubjectAsf((dir / "03_01.amc").string());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(e.message().find("03.ASF"), std::string::npos) << e.what();
    EXPECT_NE(e.message().find("03.asf"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(MotionIo, AmcReadsWithTheAsfBesideIt) {
  SWARMCAP_REQUIRE_SHARED_MOCAP(dir);
  MotionReadOptions options;
  options.skeleton_path = dir + "/cmu_s02.asf";
  const MotionClip given = ReadMotion(dir + "/cmu_s02_walk_t01.amc", options);
  const MotionClip found = ReadMotion(dir + "/cmu_s02_walk_t01.amc");
  EXPECT_EQ(found.motion.values, given.motion.values);
  EXPECT_EQ(found.skeleton.joints.size(), given.skeleton.joints.size());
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
