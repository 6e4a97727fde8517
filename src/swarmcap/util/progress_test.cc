#include "swarmcap/util/progress.h"

#include <gtest/gtest.h>

namespace swarmcap {
namespace {

TEST(Progress, DurationText) {
  EXPECT_EQ(DurationText(0.2), "0 s");
  EXPECT_EQ(DurationText(45.4), "45 s");
  EXPECT_EQ(DurationText(88), "1 min 28 s");
  EXPECT_EQ(DurationText(3600 * 2 + 5 * 60 + 9), "2 h 05 min");
  EXPECT_EQ(DurationText(-3), "0 s");
}

TEST(Progress, LineHasCountsShareAndTimeLeft) {
  EXPECT_EQ(ProgressText("track", 120, 1000, 12.0, false), "track: 120/1000 frames (12 %), 12 s, about 1 min 28 s left");
  EXPECT_EQ(ProgressText("track", 0, 1000, 0.4, false), "track: 0/1000 frames (0 %), 0 s");
  EXPECT_EQ(ProgressText("fit", 50, 50, 7.0, false), "fit: 50/50 frames (100 %), 7 s, done");
}

TEST(Progress, BarIsFilledInProportion) {
  const std::string half = ProgressText("track", 50, 100, 10.0, true);
  EXPECT_EQ(half, "track [" + std::string(15, '#') + std::string(15, ' ') + "] 50/100 frames, 10 s, about 10 s left");
  EXPECT_EQ(ProgressText("track", 100, 100, 20.0, true),
            "track [" + std::string(30, '#') + "] 100/100 frames, 20 s, done");
}

TEST(Progress, PrinterWithoutTerminalPrintsShortWorkOnlyAtTheEnd) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  ProgressPrinter p("track", false, f, 3600.0);  // no interval passes in this test
  for (int i = 1; i <= 10; ++i) p.Update(i, 10);
  std::rewind(f);
  char buf[256] = {};
  const size_t n = std::fread(buf, 1, sizeof(buf) - 1, f);
  std::fclose(f);
  const std::string text(buf, n);
  EXPECT_EQ(text.find("track: 10/10 frames (100 %)"), 0u) << text;
  EXPECT_EQ(text.find('\n'), text.size() - 1) << text;  // one line
}

}  // namespace
}  // namespace swarmcap
