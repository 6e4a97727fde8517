// Progress of long work (track, fit, experiment) for people watching it:
// a bar redrawn in place on a terminal, and a plain line every few seconds
// otherwise (a log file, a batch job), both with the time left.
#pragma once

#include <chrono>
#include <cstdio>
#include <string>

namespace swarmcap {

// "track [#####     ] 120/1000 frames, 12 s, about 1 min 28 s left" (bar)
// or "track: 120/1000 frames (12 %), 12 s, about 1 min 28 s left" (line).
// The time left is elapsed * (total - done) / done; none before the first
// unit is done.
std::string ProgressText(const std::string& what, int done, int total, double elapsed_s, bool bar);

// "45 s", "1 min 28 s", "2 h 05 min".
std::string DurationText(double seconds);

// Writes ProgressText to `out`: on a terminal (`bar`) at every call,
// redrawing one line; otherwise at most once per `interval_s` and at the
// end. Not thread-safe (the tracker reports from its frame loop).
class ProgressPrinter {
 public:
  ProgressPrinter(std::string what, bool bar, std::FILE* out = stderr, double interval_s = 5.0);
  void Update(int done, int total);

 private:
  std::string what_;
  bool bar_;
  std::FILE* out_;
  double interval_s_;
  std::chrono::steady_clock::time_point start_;
  double last_print_s_ = -1.0;
};

}  // namespace swarmcap
