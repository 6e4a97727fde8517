// A range of a take's frames, as `swarmcap track --frames A:B` selects it:
// 0-based frame numbers of the take, B exclusive.
#pragma once

#include "swarmcap/io/take.h"

namespace swarmcap {

struct FrameRange {
  int begin = 0;
  int end = -1;  // exclusive; -1: to the end of the take
};

// The range made concrete for a take of `num_frames` frames (end -1 becomes
// num_frames). UsageError unless 0 <= begin < end <= num_frames.
FrameRange ResolveFrameRange(const FrameRange& range, int num_frames);

// Frames [range.begin, range.end) of `take` (a resolved range) as a take of
// their own, renumbered from 0: the detections, the truth of those frames
// and the detection labels; cameras, subject, fps and the warnings are the
// take's. The caller adds range.begin back to what it computes on it.
Take SliceTake(const Take& take, const FrameRange& range);

}  // namespace swarmcap
