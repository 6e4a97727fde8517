#include "swarmcap/util/text.h"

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

}  // namespace
}  // namespace swarmcap
