// Every input the fuzzers found (tests/data/fuzz/<reader>/), replayed
// through its reader: it must be read, or refused with InputError /
// UsageError, and nothing else (fuzz/fuzz_targets.h; scripts/fuzz.sh).
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "fuzz/fuzz_targets.h"
#include "swarmcap/util/text.h"
#include "tests/testing.h"

namespace swarmcap {
namespace {
namespace fs = std::filesystem;

TEST(FuzzRegression, EveryKeptInputIsReadOrRefusedCleanly) {
  int replayed = 0;
  for (const fuzz::Target& target : fuzz::Targets()) {
    const fs::path dir = testing::TestData(std::string("fuzz/") + target.name);
    // Small inputs every reader must survive, found or not.
    for (const std::string& bytes : {std::string(), std::string("\0", 1), std::string("\xef\xbb\xbf"),
                                     std::string(1000, '{'), std::string(1000, '[')}) {
      EXPECT_NO_THROW(fuzz::RunOne(target, reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()))
          << target.name;
    }
    if (!fs::is_directory(dir)) continue;
    for (const auto& entry : fs::directory_iterator(dir)) {
      SCOPED_TRACE(entry.path().string());
      const std::string bytes = ReadFileToString(entry.path().string());
      EXPECT_NO_THROW(fuzz::RunOne(target, reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()));
      ++replayed;
    }
  }
  RecordProperty("replayed", replayed);
}

TEST(FuzzRegression, EveryFolderNamesAReader) {
  const fs::path root = testing::TestData("fuzz");
  if (!fs::is_directory(root)) GTEST_SKIP() << "no kept fuzz inputs";
  for (const auto& entry : fs::directory_iterator(root)) {
    bool known = false;
    for (const fuzz::Target& t : fuzz::Targets()) known |= entry.path().filename() == t.name;
    EXPECT_TRUE(known) << entry.path() << " is not a reader of fuzz/fuzz_targets.h";
  }
}

}  // namespace
}  // namespace swarmcap
