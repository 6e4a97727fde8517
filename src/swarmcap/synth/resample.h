// Resampling a mocap clip to another frame rate.
#pragma once

#include "swarmcap/body/skeleton.h"

namespace swarmcap {

struct ResampleOptions {
  double fps = 25.0;               // target frames per second, > 0
  bool skip_tpose_frame = true;    // drop frame 0 when the clip says it is a T-pose
  bool IsValid(std::string* error) const;
};

// Returns the clip at `options.fps`: output frame k is at time k / fps from
// the first used source frame, up to the last source frame. Joint rotations
// are interpolated by quaternion slerp of each joint's channel rotation (and
// decomposed back into that joint's channels: exact for joints with three
// rotation channels; joints with one or two rotation channels interpolate
// their angles linearly along the shortest way, which is the slerp for one
// channel); position channels are interpolated linearly.
Motion ResampleMotion(const Skeleton& skeleton, const Motion& motion, const ClipInfo& info,
                      const ResampleOptions& options);

}  // namespace swarmcap
