// Reads a take folder, tracks it with swarmcap's default tracker (from the
// oracle fit of frame 0 when the take has truth, else the automatic
// initialisation) and prints the mean marker error against the truth (mu, mm).
#include <cstdio>
#include <exception>

#include "swarmcap/eval/metrics.h"
#include "swarmcap/io/take.h"
#include "swarmcap/track/oracle_fit.h"
#include "swarmcap/track/tracker.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s TAKE_DIR\n", argv[0]);
    return 2;
  }
  try {
    const swarmcap::Take take = swarmcap::ReadTake(argv[1]);
    const swarmcap::BodyModel model = swarmcap::BuildTakeBodyModel(take);
    swarmcap::TrackerOptions options;
    options.init = take.truth ? "truth" : "auto";
    const swarmcap::TrackResult result = swarmcap::TrackTake(take, model, options);
    std::printf("frames %zu\n", result.frames.size());
    if (take.truth) {
      const swarmcap::EvalResult eval = swarmcap::Evaluate(*take.truth, result.markers);
      std::printf("mu_mm %.3f\n", eval.mean_mm);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "track_take: %s\n", e.what());
    return 3;
  }
  return 0;
}
