// Which marker every observation is (issue 11: labels.csv of `track
// --subject`, and the labelling floor of `fit --subject`), given the 3-D
// markers of a track or a fit: a 2-D detection (LabelDetections) or a 3-D
// point (LabelFramePoints).
//
// Nearest first, one to one (NearestFirstAssignment): of the (marker,
// observation) pairs within the match radius, the closest is taken, then
// the closest of those whose marker and observation are both still free,
// and so on (ties: the lower marker, then the lower observation); an
// observation left over is a ghost (-1).
//
// Projection labelling: per frame and view, the pairs of projected markers
// and detections at most match_px apart (undistorted pixels).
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

#include <Eigen/Core>

#include "swarmcap/camera/rig.h"
#include "swarmcap/io/take_files.h"

namespace swarmcap {

// The nearest-first, one-to-one assignment above, with its buffers kept
// between calls.
class NearestFirstAssignment {
 public:
  void Clear() { pairs_.clear(); }
  // A candidate pair (squared distance d2, within the caller's gate).
  void Add(double d2, int marker, int observation) { pairs_.push_back({d2, marker, observation}); }
  // (*labels)[k] = the marker observation k was given, -1 for none; labels
  // holds every observation (the pairs' observations index it), markers
  // are 0 .. num_markers - 1.
  void Assign(int num_markers, std::vector<int>* labels);

 private:
  struct Pair {
    double d2;
    int marker, observation;
  };
  std::vector<Pair> pairs_;
  std::vector<char> marker_used_, observation_used_;
};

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

// labels[frame][k]: the marker of point k of points[frame] (3 x K_f, the
// markers' world), pairs at most match_m apart (metres, > 0) assigned as
// above, -1 for a ghost; frames the track does not hold stay -1.
std::vector<std::vector<int>> LabelFramePoints(const std::vector<Eigen::Matrix3Xd>& points,
                                               const MarkerTrack& markers, double match_m);

}  // namespace swarmcap
