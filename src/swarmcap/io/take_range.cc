#include "swarmcap/io/take_range.h"

#include <fmt/core.h>

#include "swarmcap/util/error.h"

namespace swarmcap {

FrameRange ResolveFrameRange(const FrameRange& range, int num_frames) {
  FrameRange r = range;
  if (r.end < 0) r.end = num_frames;
  if (r.begin < 0 || r.begin >= num_frames || r.end <= r.begin || r.end > num_frames) {
    throw UsageError(fmt::format("--frames {}:{} is outside the take: it has {} frames, 0..{} (A:B needs "
                                 "0 <= A < B <= {}, B exclusive)",
                                 range.begin, range.end < 0 ? std::string() : std::to_string(range.end), num_frames,
                                 num_frames - 1, num_frames));
  }
  return r;
}

Take SliceTake(const Take& take, const FrameRange& range) {
  SWARMCAP_CHECK(range.begin >= 0 && range.begin < range.end && range.end <= take.info.num_frames);
  Take out;
  out.info = take.info;
  out.info.num_frames = range.end - range.begin;
  out.rig = take.rig;
  out.subject = take.subject;
  out.warnings = take.warnings;
  const int views = take.detections.num_views();
  out.detections = Detections(out.info.num_frames, views);
  for (int f = range.begin; f < range.end; ++f) {
    for (int v = 0; v < views; ++v) out.detections.Mutable(f - range.begin, v) = take.detections.At(f, v);
  }
  if (take.truth) {
    MarkerTrack truth;
    truth.names = take.truth->names;
    for (int i = 0; i < take.truth->size(); ++i) {
      const int f = take.truth->frames[i];
      if (f < range.begin || f >= range.end) continue;
      truth.frames.push_back(f - range.begin);
      truth.positions.push_back(take.truth->positions[i]);
    }
    out.truth = std::move(truth);
  }
  if (!take.points.empty()) {
    SWARMCAP_CHECK(static_cast<int>(take.points.size()) == take.info.num_frames);
    out.points.assign(take.points.begin() + range.begin, take.points.begin() + range.end);
  }
  if (take.detection_labels) {
    DetectionLabels labels = *take.detection_labels;
    const size_t per_frame = static_cast<size_t>(labels.num_views);
    labels.labels.assign(take.detection_labels->labels.begin() + range.begin * per_frame,
                         take.detection_labels->labels.begin() + range.end * per_frame);
    out.detection_labels = std::move(labels);
  }
  return out;
}

}  // namespace swarmcap
