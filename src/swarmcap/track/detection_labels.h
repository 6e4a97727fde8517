// Which marker every 2-D detection is (issue 11: labels.csv of `track
// --subject`, and the labelling floor of `fit --subject`), given the 3-D
// markers of a track or a fit.
//
// Projection labelling: per frame and view, the (marker, detection) pairs
// whose undistorted pixel distance is at most match_px are taken nearest
// first, one to one; a detection left over is a ghost (-1).
//
// Refinement (refine_passes > 0): a model's markers sit off the real skin
// markers by what the model cannot follow (soft tissue, a spine it does not
// have: 10-15 mm on real recordings), which in crowded views is enough to
// give a detection to its neighbour. That offset changes slowly, so each
// pass measures it and labels again: every marker's labelled detections
// of a frame (>= 2 views, each reprojecting within match_px; the first
// pass measures from a labelling at measure_scale x match_px) are
// triangulated (DLT) into where the marker really is; the offset from the
// model's marker is smoothed by a running median over +-window_frames
// frames (per axis, frames with an offset of at most max_offset_m); the
// markers moved by their smoothed offsets (none where the window has no
// offset) are projected and labelled as above.
#pragma once

#include <vector>

#include "swarmcap/camera/rig.h"
#include "swarmcap/io/take_files.h"

namespace swarmcap {

struct DetectionLabelOptions {
  double match_px = 12.0;      // match radius (undistorted px), > 0
  int refine_passes = 0;       // >= 0
  int window_frames = 15;      // half width of the offsets' running median, >= 0
  double max_offset_m = 0.1;   // offsets farther than this are not used, > 0
  // The first pass measures from a labelling at measure_scale x match_px
  // (the model's markers may sit farther off than match_px), >= 1.
  double measure_scale = 3.0;

  bool IsValid(std::string* error) const;
};

// labels[frame * views + view][k]: the marker of detection k (index into
// the track's markers), -1 for a ghost or an unused detection; frames the
// track does not hold stay -1. markers: positions in the rig's world
// (NaN columns: a marker not placed in that frame).
std::vector<std::vector<int>> LabelDetections(const Rig& rig, const Detections& detections,
                                              const MarkerTrack& markers, const DetectionLabelOptions& options);

}  // namespace swarmcap
