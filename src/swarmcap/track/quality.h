// Per-frame quality of a tracked pose, from the detections alone (no
// truth): what `swarmcap track` writes to frames.csv (support, reproj_px,
// status, unsupported) so that a user can see where the tracker is unsure.
//
//  - A model marker is *matched* in a view when a detection lies within
//    match_px of its projection (undistorted pixels), *supported* when it
//    is matched in at least 2 views (it could be triangulated there).
//  - support = the share of the 19 markers that are supported.
//  - reproj_px = RMS distance of the matched (marker, view) pairs: robust,
//    since a pair farther than match_px is not a match; NaN without one.
//  - A limb (every partition but the torso: left_arm, right_arm, left_leg,
//    right_leg, head, with the markers its joints carry) is unsupported
//    when fewer than limb_support of its markers are supported, or when
//    one of its markers and a marker of another limb match the same
//    detection in >= 2 views (two limbs on the same detections: a leg on
//    the other leg's markers, which support alone cannot see).
//  - Status: `lost` when support < lost_support (every view empty, or most
//    markers unmatched); else `uncertain` when a limb is unsupported; else
//    `tracked`. The tracker marks `recovered` the frame on which a lost
//    body is supported again (after its re-initialisation, tracker.h).
// The thresholds were calibrated on synthetic takes (docs/RESULTS.md): on
// clean takes and on DR 0.9 / FP 20 % / 10-20 mm of noise a correctly
// tracked frame has support >= 0.9 and every limb supported.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "swarmcap/body/body_model.h"
#include "swarmcap/likelihood/likelihood.h"

namespace swarmcap {

struct QualityOptions {
  double match_px = 12.0;     // match radius (px); > 0
  // On a frame of 3-D points (FrameObservations::SetPoints): a marker is
  // matched, and supported, when a point lies within match_m of it; limbs
  // share when markers of two limbs match the same point; reproj_px is then
  // the RMS 3-D distance of the matched pairs in mm. 40 mm: 4 sigma of the
  // experiments' 10 mm noise (per axis), half the squat set's typical
  // nearest-marker distance.
  double match_m = 0.04;      // > 0
  double lost_support = 0.5;  // body lost below this support; in [0, 1]
  double limb_support = 0.5;  // a limb is unsupported below this share of its markers; in [0, 1]
  bool IsValid(std::string* error) const;
};

struct FrameQuality {
  double support = 0.0;
  double reproj_px = 0.0;  // NaN when no marker is matched
  int detections = 0;      // over all views
  std::vector<std::string> unsupported;  // limb (partition) names
  bool lost = false;
};

// The quality of the pose whose markers are `markers` (3 x model.num_markers(),
// world) on the frame `obs` holds.
FrameQuality AssessFrame(const BodyModel& model, const FrameObservations& obs, const Eigen::Matrix3Xd& markers,
                         const QualityOptions& options);

// The status above of a frame of quality `q`: "lost", else "recovered"
// when the frame before was lost (`after_lost`), else "uncertain" with an
// unsupported limb, else "tracked".
const char* FrameStatus(const FrameQuality& q, bool after_lost);

}  // namespace swarmcap
