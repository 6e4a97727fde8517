// The live input protocol (live_input.h): frames closed by a later frame,
// an empty line, a frame number alone or the end; gaps; the errors.
#include "swarmcap/io/live_input.h"

#include <fcntl.h>
#include <unistd.h>

#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "swarmcap/util/error.h"

namespace swarmcap {
namespace {

// Reads every frame of `text` (fed through a pipe by a thread).
std::vector<LiveFrame> ReadAll(const std::string& text, int views = 2) {
  int fds[2];
  EXPECT_EQ(::pipe(fds), 0);
  std::thread writer([&] {
    size_t done = 0;
    while (done < text.size()) {
      const ssize_t n = ::write(fds[1], text.data() + done, text.size() - done);
      if (n <= 0) break;
      done += static_cast<size_t>(n);
    }
    ::close(fds[1]);
  });
  std::vector<LiveFrame> frames;
  try {
    LiveDetectionsReader reader(fds[0], "stdin", views);
    LiveFrame f;
    while (reader.Next(&f)) frames.push_back(f);
  } catch (...) {
    writer.join();
    ::close(fds[0]);
    throw;
  }
  writer.join();
  ::close(fds[0]);
  return frames;
}

std::string Error(const std::string& text) {
  try {
    ReadAll(text);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(LiveInput, FramesCloseOnALaterFrameAnEmptyLineOrTheEnd) {
  const std::vector<LiveFrame> f =
      ReadAll("frame,view,u,v\r\n10,0,1.5,2\n10,1,3,4\n11,1,5,6\n\n12,0,7,8\n");
  ASSERT_EQ(f.size(), 3u);
  EXPECT_EQ(f[0].frame, 10);
  ASSERT_EQ(f[0].views.size(), 2u);
  ASSERT_EQ(f[0].views[0].size(), 1u);
  EXPECT_EQ(f[0].views[0][0], Eigen::Vector2d(1.5, 2));
  EXPECT_EQ(f[0].views[1][0], Eigen::Vector2d(3, 4));
  EXPECT_EQ(f[0].line, 4);  // closed by frame 11's row
  EXPECT_EQ(f[1].frame, 11);
  EXPECT_EQ(f[1].line, 5);  // closed by the empty line
  EXPECT_EQ(f[1].Count(), 1);
  EXPECT_EQ(f[2].frame, 12);
  EXPECT_EQ(f[2].line, 0);  // closed by the end of the input
}

TEST(LiveInput, AFrameNumberAloneIsAnEmptyFrameAndSkippedNumbersAreEmptyFrames) {
  const std::vector<LiveFrame> f = ReadAll("3,0,1,1\n4\n5,\n8,1,2,2");
  ASSERT_EQ(f.size(), 6u);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(f[i].frame, 3 + i);
  EXPECT_EQ(f[0].Count(), 1);
  for (int i = 1; i < 5; ++i) EXPECT_EQ(f[i].Count(), 0) << i;
  EXPECT_EQ(f[5].Count(), 1);
}

TEST(LiveInput, EmptyInputHasNoFrame) {
  EXPECT_TRUE(ReadAll("").empty());
  EXPECT_TRUE(ReadAll("frame,view,u,v\n\n\n").empty());
}

TEST(LiveInput, BrokenLinesNameTheStreamLineAndField) {
  EXPECT_EQ(Error("1,0,1,1\n0,0,1,1\n"), "stdin:2: field 'frame': frame 0 comes after frame 1 (frames never go back)");
  EXPECT_EQ(Error("1,0,1,1\n\n1,0,2,2\n"), "stdin:3: field 'frame': frame 1 comes after frame 1 was closed (frames never go back)");
  EXPECT_NE(Error("1,2,1,1\n").find("stdin:1: field 'view': view 2 is not one of the 2 cameras"), std::string::npos);
  EXPECT_NE(Error("1,0,nan,1\n").find("stdin:1: field 'u'"), std::string::npos);
  EXPECT_NE(Error("1,0,1\n").find("stdin:1: field 'frame': expected 'frame,view,u,v'"), std::string::npos);
  EXPECT_NE(Error("-1,0,1,1\n").find("stdin:1: field 'frame'"), std::string::npos);
  EXPECT_NE(Error("1,0,1,1\n999999999,0,1,1\n").find("more than 100000 frames skipped"), std::string::npos);
  EXPECT_NE(Error(std::string(10000, 'x')).find("stdin:1: field 'line': longer than 4096 bytes"), std::string::npos);
}

}  // namespace
}  // namespace swarmcap
