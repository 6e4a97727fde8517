// `swarmcap synth --markers FILE.c3d`: a take from a real marker recording
// (issue 11 part 3; docs/FORMATS.md "Takes of recorded markers").
//
// The recorded points (the labelled skin markers and the file's unlabelled
// reconstructions; model outputs and segment axes are not recorded points)
// are placed in a rig's world and projected into its views, labels dropped:
//  - a recorded gap (a missing sample) is a missed detection in every view;
//  - an unlabelled recorded point is real clutter (labelled empty in
//    detection_labels.csv and point_labels.csv, like a false positive);
//  - the paper's DR, FP and noise come on top with the semantics of the clip
//    path (synthesize.h), FP counted in percent of the labelled markers;
//    each (frame, view) draws from the stream (seed, frame, view).
// Resampling (fps other than the file's): every trajectory is interpolated
// linearly between the two recorded samples around the output time; when
// either is missing the output sample is missing (a gap is never filled).
//
// Placement (place = "auto"): the recording (in metres) is rotated by whole
// axes so that its up axis (head markers above leg markers,
// body/up_axis.h) is the rig's up axis (pear16: +Y; a calibration: where
// the cameras' image up points), then translated so that the trial's centre
// (the middle of the bounding box of every labelled-marker sample used)
// is the volume's centre: for a calibration the point nearest (least
// squares) to every camera's optical axis (camera/calibration_check.h),
// where the cameras look; for pear16 (0, 1, 0), the ring then being fitted
// around the placed markers as for clips. place = "none" keeps the file's
// axes and origin (metres).
//
// A camera sees the subject when at least half of the labelled-marker
// samples project into its image in front of it; those that do not are
// listed in the summary and take.json.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "swarmcap/body/marker_set.h"
#include "swarmcap/body/up_axis.h"
#include "swarmcap/io/c3d.h"
#include "swarmcap/io/marker_take.h"

namespace swarmcap {

struct MarkerSynthOptions {
  std::string c3d_path;              // the recording (informative: take.json, messages)
  double fps = 0.0;                  // 0: the recording's rate, (0, kMaxSynthFps] otherwise
  std::string rig = "pear16";        // pear16, or a calibration file/folder `swarmcap info` reads
  std::vector<int> views;            // empty: pear16 0,4,8,12; a calibration: every camera
  std::string place = "auto";        // auto | none
  double detection_rate = 1.0;       // [0, 1]
  double false_positives_pct = 0.0;  // percent of the labelled markers, per view and frame (Poisson mean)
  std::string clutter = "uniform";   // uniform | body
  double clutter_sigma_px = 40.0;
  double noise_mm = 0.0;
  double noise_px = 0.0;
  int frame_begin = 0;  // output frames [frame_begin, frame_end) at fps
  int frame_end = -1;
  uint64_t seed = 1;
  double margin_px = 16.0;            // pear16 fitting margin
  double min_visible_fraction = 0.5;  // a camera sees the subject at or above this fraction
  // points.csv gets DR (each point kept with this probability), noise_mm
  // (3-D) and FP (Poisson(FP/100 x markers) false points uniform in the box
  // of the frame's labelled markers grown by 0.5 m) too, from the stream
  // (seed, frame, 2^32 + 1); false: every recorded point exactly.
  bool perturb_points = false;
  MarkerSet marker_set;               // for the up axis; empty markers: the best built-in set
  bool IsValid(std::string* error) const;
};

struct MarkerSynthSummary {
  int frames = 0, views = 0, markers = 0, unlabelled_points = 0;
  double source_rate_hz = 0.0;
  double gap_pct = 0.0;        // missing labelled-marker samples of the frames used, percent
  long marker_detections = 0;  // detections of labelled markers
  long ghost_detections = 0;   // detections of recorded unlabelled points
  long false_detections = 0;   // added by FP
  long missed = 0;             // dropped by DR
  long gap_misses = 0;         // (sample, view) pairs missing because the sample is a recorded gap
  long outside_image = 0;      // not visible (outside the image or behind)
  long points = 0;             // rows of points.csv
  long false_points = 0;       // of those, added by FP (perturb_points)
  std::vector<long> detections_per_view;
  std::vector<double> visible_fraction;  // per view: labelled samples in its image
  std::vector<int> views_not_seeing;     // below min_visible_fraction
  // Median distance of a visible labelled marker's clean projection to its
  // nearest neighbour (the same view and frame).
  double median_nn_px = 0.0;
  double within_3px_pct = 0.0;  // percent of those within 3 px
  UpAxis lab_up, rig_up;
  std::vector<std::string> rig_warnings;  // from reading the calibration
};

// Builds the take from a recording read with ReadC3d. Throws InputError
// (the recording has no labelled marker, the calibration is bad) and
// UsageError (options, frames outside the take).
MarkerTake SynthesizeFromMarkers(const C3dData& data, const MarkerSynthOptions& options,
                                 MarkerSynthSummary* summary = nullptr);

// The recorded trajectories of `data` at `fps` (see above; fps = rate:
// unchanged): xyz in file units, NaN for a missing sample. points[p] is
// 3 x frames for point p.
struct ResampledPoints {
  int num_frames = 0;
  std::vector<Eigen::Matrix3Xd> points;
};
ResampledPoints ResampleC3dPoints(const C3dData& data, const std::vector<int>& point_ids, double fps);

// The rig's up axis from its cameras' image up directions (-y_cam summed).
UpAxis RigUpAxis(const Rig& rig);

}  // namespace swarmcap
