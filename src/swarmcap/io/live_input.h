// Detections arriving frame by frame, for `swarmcap live`: the rows of
// detections.csv (`frame,view,u,v`, docs/FORMATS.md) read from a stream
// (stdin, a pipe, a TCP connection) as they come.
//
// Protocol (docs/FORMATS.md, "Live input"):
//   - a row `frame,view,u,v` adds one detection (pixels, raw image
//     coordinates as in detections.csv) to frame `frame`;
//   - a frame is closed by the first row of a later frame, by an empty
//     line, or by the end of the input; a line holding a frame number alone
//     (`F` or `F,`) is frame F with no detection, closed at once;
//   - frame numbers never go back and a closed frame is never reopened; a
//     frame number skipped (e.g. 7 after 5) is a frame with no detection;
//   - the header line `frame,view,u,v` may come first; CRLF line ends are
//     accepted.
// A line that breaks a rule throws InputError naming the stream, the line
// and the field. Lines are limited to kMaxLiveLineBytes, frames to
// kMaxLiveDetectionsPerFrame detections and a jump in the frame numbers to
// kMaxLiveFrameGap frames, so nothing a sender writes makes it allocate
// without bound.
#pragma once

#include <chrono>
#include <deque>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace swarmcap {

inline constexpr int kMaxLiveLineBytes = 4096;
inline constexpr long kMaxLiveDetectionsPerFrame = 100000;
inline constexpr long long kMaxLiveFrameGap = 100000;

struct LiveFrame {
  long long frame = -1;                          // the sender's frame number
  std::vector<std::vector<Eigen::Vector2d>> views;  // the detections of each view
  int line = 0;                                  // the line that closed it (0: end of input)
  // When the frame was closed (its last line read): the start of its latency.
  std::chrono::steady_clock::time_point closed;
  long Count() const;
};

class LiveDetectionsReader {
 public:
  // Reads from file descriptor `fd` (not owned; blocking reads). `name`
  // names the stream in messages ("stdin", "tcp 127.0.0.1:5000").
  LiveDetectionsReader(int fd, std::string name, int num_views);

  // The next frame, in the sender's order; a skipped frame number comes as
  // a frame with no detection (closed when the later frame arrived). False
  // at the end of the input.
  bool Next(LiveFrame* frame);
  const std::string& name() const { return name_; }
  long long lines() const { return line_; }

 private:
  // The next line (without '\n' and a trailing '\r'); false at the end.
  bool ReadLine(std::string* line);
  void Close(LiveFrame* frame, int line);

  int fd_;
  std::string name_;
  int num_views_;
  std::vector<char> buffer_;
  size_t pos_ = 0, end_ = 0;
  bool eof_ = false;
  int line_ = 0;
  long long last_frame_ = -1;  // the last frame handed out (or closed)
  // The frame being filled (frame < 0: none) and a frame made ready by the
  // line that closed it.
  LiveFrame open_;
  std::deque<LiveFrame> ready_;  // oldest first
};

}  // namespace swarmcap
