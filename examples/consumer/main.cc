// Reads a take folder, tracks it as `swarmcap track` does by default (from
// the oracle fit of frame 0 when the take has truth, else the automatic
// initialisation; then the offline smoother) and prints the mean marker
// error against the truth (mu, mm).
#include <cstdio>
#include <exception>

#include "swarmcap/eval/metrics.h"
#include "swarmcap/io/take.h"
#include "swarmcap/track/track_output.h"
#include "swarmcap/track/tracker.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s TAKE_DIR\n", argv[0]);
    return 2;
  }
  try {
    const swarmcap::Take take = swarmcap::ReadTake(argv[1]);
    swarmcap::TrackerOptions options;
    options.init = take.truth ? "truth" : "auto";
    const swarmcap::TrackReport report =
        swarmcap::TrackLoadedTake(take, argv[1], options, "", {}, swarmcap::TrackSmootherOptions(options));
    std::printf("frames %zu\n", report.result.frames.size());
    if (report.eval) std::printf("mu_mm %.3f\n", report.eval->mean_mm);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "track_take: %s\n", e.what());
    return 3;
  }
  return 0;
}
