#include "swarmcap/util/text.h"

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

namespace swarmcap {
namespace {

TEST(Text, SplitLinesHandlesCrlfAndLf) {
  auto lines = SplitLines("a\r\nb\nc");
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0], "a");
  EXPECT_EQ(lines[1], "b");
  EXPECT_EQ(lines[2], "c");
}

TEST(Text, SplitWhitespaceHandlesTabs) {
  auto t = SplitWhitespace("  OFFSET\t1.0  2.0\t\t3 ");
  ASSERT_EQ(t.size(), 4u);
  EXPECT_EQ(t[0], "OFFSET");
  EXPECT_EQ(t[3], "3");
}

TEST(Text, ParseDoubleRejectsGarbageAndNan) {
  SourceLocation where{"f.bvh", 7, "OFFSET"};
  EXPECT_DOUBLE_EQ(ParseDouble("1.5e1", where), 15.0);
  try {
    ParseDouble("abc", where);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.where().line, 7);
    EXPECT_NE(std::string(e.what()).find("f.bvh:7"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("OFFSET"), std::string::npos);
  }
  EXPECT_THROW(ParseDouble("nan", where), InputError);
  EXPECT_THROW(ParseDouble("1.0x", where), InputError);
  EXPECT_THROW(ParseInt("3.5", where), InputError);
}

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("swarmcap_text_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

void Write(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

TEST(QuoteInput, CutsAt60CharactersAndEscapesBytes) {
  EXPECT_EQ(QuoteInput("abc"), "'abc'");
  const std::string big(10 << 20, 'x');
  const std::string q = QuoteInput(big);
  EXPECT_EQ(q, "'" + std::string(60, 'x') + "'... (10485760 bytes)");
  EXPECT_EQ(QuoteInput(std::string("a\x01\x1b[2Jb\n", 8)), "'a\\x01\\x1b[2Jb\\n'");
  // Valid UTF-8 passes whole; a stray byte is escaped.
  EXPECT_EQ(QuoteInput("caf\xc3\xa9"), "'caf\xc3\xa9'");
  EXPECT_EQ(QuoteInput("H\xe9" "ad"), "'H\\xe9ad'");
  for (unsigned char c : QuoteInput(std::string("\0\x7f\xff\x80", 4))) EXPECT_TRUE(c >= 0x20 && c < 0x7f);
}

TEST(InputErrorMessage, NeverCarriesRawBytesOrHugeText) {
  const InputError e(std::string("f\x01.csv"), 3, "x", std::string(100000, 'y') + "\x02");
  const std::string what = e.what();
  EXPECT_LT(what.size(), 2200u);
  for (unsigned char c : what) EXPECT_GE(c, 0x20);
  EXPECT_EQ(what.find("<input>"), std::string::npos);
  EXPECT_EQ(InputError("", 0, "views", "bad").what(), std::string("field 'views': bad"));
}

TEST(ReadFileToString, RefusesFoldersDevicesAndFifosWithoutBlocking) {
  const std::string dir = TempPath("dir");
  std::filesystem::create_directories(dir);
  try {
    ReadFileToString(dir);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("is a folder, not a file"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
  try {
    ReadFileToString("/dev/zero");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not a regular file"), std::string::npos) << e.what();
  }
  const std::string fifo = TempPath("fifo");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_THROW(ReadFileToString(fifo), InputError);  // would block forever if it opened the FIFO
  std::filesystem::remove(fifo);
  EXPECT_THROW(ReadFileToString(TempPath("missing")), InputError);
}

TEST(ReadFileToString, LimitsSizeAndLineLength) {
  const std::string p = TempPath("limits");
  Write(p, "short\n" + std::string(200, 'z') + "\nend\n");
  EXPECT_NO_THROW(ReadFileToString(p, ReadLimits{1000, 300}));
  try {
    ReadFileToString(p, ReadLimits{1000, 100});
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.where().line, 2);
    EXPECT_NE(e.message().find("longer than the limit"), std::string::npos);
  }
  EXPECT_THROW(ReadFileToString(p, ReadLimits{100, 1000}), InputError);
  std::filesystem::remove(p);
}

TEST(ReadFileToString, DropsAUtf8BomAndNamesAUtf16One) {
  const std::string p = TempPath("bom");
  Write(p, "\xEF\xBB\xBF" "frame,view,u,v\n");
  EXPECT_EQ(ReadFileToString(p), "frame,view,u,v\n");
  Write(p, std::string("\xFF\xFE" "f\0r\0", 6));
  try {
    ReadFileToString(p);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(e.message().find("UTF-16"), std::string::npos) << e.what();
  }
  std::filesystem::remove(p);
}

}  // namespace
}  // namespace swarmcap

namespace swarmcap {
namespace {

TEST(SplitFrameRangeArg, SidesAreIntegersOrEmpty) {
  FrameRangeArg r = SplitFrameRangeArg("3:10");
  EXPECT_EQ(r.begin, 3);
  EXPECT_EQ(r.end, 10);
  r = SplitFrameRangeArg(":7");
  EXPECT_FALSE(r.begin);
  EXPECT_EQ(r.end, 7);
  r = SplitFrameRangeArg("-2:");
  EXPECT_EQ(r.begin, -2);
  EXPECT_FALSE(r.end);
  EXPECT_THROW(SplitFrameRangeArg("5"), UsageError);
  try {
    SplitFrameRangeArg("1:x");
    FAIL();
  } catch (const UsageError& e) {
    EXPECT_EQ(std::string(e.what()), "--frames: expected a frame number, got 'x'");
  }
}

}  // namespace
}  // namespace swarmcap
