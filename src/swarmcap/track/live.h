// Live tracking (`swarmcap live`): detections arrive frame by frame
// (io/live_input.h) and every frame's pose leaves as soon as it is solved.
//
// The frames go through TrackTake's streaming path (tracker.h, TrackStream
// with has_frame), so a live run is the same tracker as `track` on a file:
// --init auto on the first frame, the noise estimate, the quality record,
// recovery and re-initialisation of a lost body. With smoothing lag:N
// (smooth/smoother.h, FixedLagSmoother) frame t leaves once frame t + N is
// tracked; offline smoothing needs the whole take and is refused.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "swarmcap/body/body_model.h"
#include "swarmcap/camera/rig.h"
#include "swarmcap/io/live_input.h"
#include "swarmcap/smooth/smoother.h"
#include "swarmcap/track/tracker.h"

namespace swarmcap {

struct LiveOptions {
  TrackerOptions tracker;  // init must be "auto" (a live take has no truth)
  SmootherOptions smoother;  // kOff or kFixedLag
  double fps = 0.0;          // the sender's frame rate, (0, 10000]
  bool IsValid(std::string* error) const;
};

// One frame as it leaves.
struct LiveResult {
  long long frame = 0;       // the sender's frame number
  FrameEstimate estimate;    // the tracker's (status, quality, ms, ...)
  Eigen::VectorXd q;         // the pose given: smoothed (lag:N) or tracked
  Eigen::Matrix3Xd markers;  // its 19 markers, world, metres
  bool smoothed = false;
  double solve_ms = 0.0;     // tracking (+ the smoother's share) of this frame
  // From the frame's last input line being read to this result: its solve,
  // the frames queued before it and, with lag:N, the N frames after it.
  double latency_ms = 0.0;
};

struct LiveSummary {
  long frames = 0;  // results given
  long lost = 0, uncertain = 0, recovered = 0;
  std::vector<double> latency_ms;  // per frame, in order
  std::vector<double> solve_ms;
  bool stopped = false;  // the consumer stopped taking results (e.g. the client left)
};

// Runs until the input ends or `emit` returns false. `model` and `rig`
// must match the sender (one view per camera). Throws UsageError for
// invalid options, InputError for a broken input line (the results given
// before it stay given).
LiveSummary RunLive(const BodyModel& model, const Rig& rig, const LiveOptions& options,
                    LiveDetectionsReader* input, const std::function<bool(const LiveResult&)>& emit);

// The result as one JSON line (no newline): frame, status, support,
// reproj_px, smoothed, solve_ms, latency_ms, q (the pose parameters, metres
// and radians, in model.param_names() order) and markers (19 x [x, y, z],
// metres, in body/markers.h order); docs/FORMATS.md, "Live output".
std::string LiveResultJson(const LiveResult& result);

}  // namespace swarmcap
