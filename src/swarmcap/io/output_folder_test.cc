#include "swarmcap/io/output_folder.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "swarmcap/util/error.h"

namespace swarmcap {
namespace {
namespace fs = std::filesystem;

class OutputFolderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = (fs::temp_directory_path() / ("swarmcap_outfolder_" + std::to_string(::getpid()) + "_" +
                                          ::testing::UnitTest::GetInstance()->current_test_info()->name()))
                .string();
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }

  static void Put(const std::string& path, const std::string& text) {
    fs::create_directories(fs::path(path).parent_path());
    std::ofstream(path) << text;
  }
  static std::string Get(const std::string& path) {
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  // One run of a verb writing `files` (name -> contents).
  static void Run(const std::string& dir, const OutputRule& rule,
                  const std::vector<std::pair<std::string, std::string>>& files) {
    OutputFolder out(dir, rule);
    for (const auto& [name, text] : files) Put(out.Path(name), text);
    out.Commit();
  }
  int Entries() const {
    int n = 0;
    for (auto it = fs::directory_iterator(root_); it != fs::directory_iterator(); ++it) ++n;
    return n;
  }

  std::string root_;
};

TEST_F(OutputFolderTest, NewFolderGetsTheFilesAndAMarker) {
  const std::string dir = root_ + "/a/b/out";  // missing parents too
  Run(dir, {"track"}, {{"summary.json", "{}"}, {"plots/x.png", "png"}});
  EXPECT_EQ(Get(dir + "/summary.json"), "{}");
  EXPECT_EQ(Get(dir + "/plots/x.png"), "png");
  const std::string marker = Get(dir + "/" + kOutputMarkerFile);
  EXPECT_NE(marker.find("\"verb\": \"track\""), std::string::npos) << marker;
  EXPECT_NE(marker.find("plots/x.png"), std::string::npos) << marker;
  EXPECT_EQ(ReadOutputFolderState(dir, {"track"}).marker_verb, "track");
}

TEST_F(OutputFolderTest, AFailedRunLeavesNothingBehind) {
  const std::string dir = root_ + "/new/out";
  {
    OutputFolder out(dir, {"fit"});
    Put(out.Path("poses.csv"), "half");
    // no Commit: the work failed
  }
  EXPECT_FALSE(fs::exists(root_ + "/new"));  // the staging folder and the parent made for it are gone
  EXPECT_EQ(Entries(), 0);
  // Into an existing empty folder: it stays empty.
  fs::create_directories(dir);
  { OutputFolder out(dir, {"fit"}); }
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST_F(OutputFolderTest, RefusesAForeignFolderBeforeAnyWork) {
  const std::string dir = root_ + "/out";
  Put(dir + "/summary.json", "old run");
  Put(dir + "/NOTES.txt", "mine");
  Put(dir + "/figures/f.png", "mine too");
  try {
    OutputFolder out(dir, {"track"});
    ADD_FAILURE() << "not refused";
  } catch (const UsageError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(dir), std::string::npos) << m;
    EXPECT_NE(m.find("--force"), std::string::npos) << m;
  }
  EXPECT_EQ(Get(dir + "/summary.json"), "old run");
  // With force: the verb's files replace theirs, nothing else is touched.
  Run(dir, {"track", true}, {{"summary.json", "new run"}, {"poses.csv", "q"}});
  EXPECT_EQ(Get(dir + "/summary.json"), "new run");
  EXPECT_EQ(Get(dir + "/NOTES.txt"), "mine");
  EXPECT_EQ(Get(dir + "/figures/f.png"), "mine too");
  // Now it is track's folder: another track run needs no force, and
  // removes only the files the earlier run wrote and this one does not.
  Run(dir, {"track"}, {{"summary.json", "third"}});
  EXPECT_FALSE(fs::exists(dir + "/poses.csv"));
  EXPECT_EQ(Get(dir + "/NOTES.txt"), "mine");
  EXPECT_TRUE(fs::exists(dir + "/figures/f.png"));
  // Another verb is refused: a fit does not write into a track folder.
  EXPECT_THROW(OutputFolder(dir, {"fit"}), UsageError);
  for (const auto& e : fs::directory_iterator(dir)) {
    EXPECT_EQ(e.path().filename().string().find(".swarmcap.staging"), std::string::npos);
  }
}

TEST_F(OutputFolderTest, AMarkerNeverMakesItRemoveFilesOutsideTheFolder) {
  const std::string dir = root_ + "/out";
  Put(root_ + "/precious.txt", "keep");
  Put(dir + "/" + kOutputMarkerFile,
      R"({"format": "swarmcap-output", "version": 1, "verb": "fit",
          "files": ["../precious.txt", "/etc/hostname", "a/../../precious.txt", "ok.csv"]})");
  Put(dir + "/ok.csv", "old");
  const OutputFolderState s = ReadOutputFolderState(dir, {"fit"});
  EXPECT_EQ(s.files, std::vector<std::string>{"ok.csv"});
  Run(dir, {"fit"}, {{"new.csv", "n"}});
  EXPECT_EQ(Get(root_ + "/precious.txt"), "keep");
  EXPECT_FALSE(fs::exists(dir + "/ok.csv"));
}

TEST_F(OutputFolderTest, RefusesAnOutputThatIsInsideOrHoldsAnInput) {
  const std::string take = root_ + "/take";
  Put(take + "/subject.bvh", "x");
  EXPECT_THROW(CheckOutputFolder(take, {"synth", true, {take + "/subject.bvh"}}), UsageError);
  EXPECT_THROW(CheckOutputFolder(take, {"track", true, {take}}), UsageError);
  EXPECT_THROW(CheckOutputFolder(take + "/out", {"track", true, {take}}), UsageError);
  EXPECT_THROW(CheckOutputFolder(root_ + "/./take/", {"track", true, {take}}), UsageError);
  EXPECT_NO_THROW(CheckOutputFolder(root_ + "/elsewhere", {"track", false, {take}}));
}

TEST_F(OutputFolderTest, RefusesAFileOrAnUnwritablePlace) {
  Put(root_ + "/file", "x");
  EXPECT_THROW(CheckOutputFolder(root_ + "/file", {"fit", true}), UsageError);
  EXPECT_THROW(CheckOutputFolder(root_ + "/file/sub", {"fit", true}), UsageError);  // under a file
  EXPECT_THROW(CheckOutputFolder("/proc/swarmcap_cannot_write_here", {"fit", true}), UsageError);
}

TEST_F(OutputFolderTest, AFolderWhereAFileGoesIsNotReplaced) {
  const std::string dir = root_ + "/out";
  fs::create_directories(dir + "/summary.json");
  EXPECT_THROW(Run(dir, {"fit", true}, {{"summary.json", "s"}}), InputError);
  EXPECT_TRUE(fs::is_directory(dir + "/summary.json"));
}

bool NeverOurs(const std::string&) { return false; }
bool AlwaysOurs(const std::string&) { return true; }

TEST_F(OutputFolderTest, CheckOutputFileProtectsOtherFiles) {
  const std::string f = root_ + "/per_frame.csv";
  EXPECT_NO_THROW(CheckOutputFile(f, {}, false, &NeverOurs, "--per-frame"));  // new
  Put(f, "user data");
  EXPECT_THROW(CheckOutputFile(f, {}, false, &NeverOurs, "--per-frame"), UsageError);
  EXPECT_NO_THROW(CheckOutputFile(f, {}, false, &AlwaysOurs, "--per-frame"));
  EXPECT_NO_THROW(CheckOutputFile(f, {}, true, &NeverOurs, "--per-frame"));
  EXPECT_THROW(CheckOutputFile(f, {f}, true, &AlwaysOurs, "--per-frame"), UsageError);  // an input
  EXPECT_THROW(CheckOutputFile(root_, {}, true, &AlwaysOurs, "--per-frame"), UsageError);  // a folder
  EXPECT_THROW(CheckOutputFile("/dev/null", {}, true, &AlwaysOurs, "--per-frame"), UsageError);
  EXPECT_THROW(CheckOutputFile(root_ + "/no/such/dir/f.csv", {}, false, &NeverOurs, "--per-frame"), UsageError);
}

}  // namespace
}  // namespace swarmcap
