// Labelling unlabelled 3-D points with a calibrated subject (issue 11,
// 3-D point input): in every frame, which recorded point is which of the
// subject's markers, and which points are ghosts.
//
// Start (first frame, and after the track is lost): the subject standing at
// the points' centre, turned to `yaw_hypotheses` headings, each refined by
// iterated closest points (ICP: assignment, then a pose fit); the cheapest
// hypothesis wins.
//
// Tracking, every next frame:
//  1. Each marker's position is predicted twice: from its own trajectory
//     (constant velocity from its last two labelled positions; with one, its
//     last position moved by the model's predicted motion) and from the body
//     model (the pose at constant velocity from the last two fitted poses,
//     plus the marker's smoothed residual from the model: soft tissue, a
//     trunk that bends where the model has no spine). The two predictions are
//     fused by the inverse of each one's running squared innovation (per
//     marker), and the gate is 3.5 x the fused innovation's RMS, at least
//     `min_gate_m` and the noise floor, at most `gate_m`.
//  2. One globally optimal one-to-one assignment (Hungarian) of markers to
//     points on squared distance over the marker's squared gate, 'none' at
//     1 (so a marker whose gate has grown over a gap does not outbid a
//     tight one for its point), every point free to stay a ghost.
//  3. The pose is fitted to the assigned points (Gauss-Newton, Huber, held to
//     the prediction); a marker whose point lies beyond its gate from the
//     refitted model (the segment's other markers disagree: a ghost breaking
//     the segment's rigidity) loses it, and the pose is refitted.
//  4. Every marker is assigned again, from the refitted pose (a marker the
//     prediction put on a ghost beside its point is set right, and the
//     markers without a point re-acquire theirs after a gap).
//  5. Residuals, innovations and the noise estimate (robust, from the
//     second differences of the labelled trajectories) are updated.
//  6. Noisy points (noise estimate above 1 mm, options.fps given): every
//     frame is labelled again, twice, from the whole take's smoothed fits
//     (RelabelFromSmoothedFits in the .cc).
// The subject's extra points (Subject::extra_markers: unlabelled points
// that ride a segment) are labelled as markers throughout and given no
// label at the end: a ghost that rides beside a marker is then taken by
// its own model, not by the marker.
// Lost (fewer than a third of the markers labelled for 10 frames): start
// again. Last, over the whole take: a marker whose label leaves its point's
// track for a younger duplicate beside it is given back the older track
// (KeepOlderTracks).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "swarmcap/subject/subject.h"

namespace swarmcap {

struct PointLabelOptions {
  double gate_m = 0.08;       // largest gate: a marker takes no point farther than this from its prediction
  double min_gate_m = 0.012;  // smallest gate (clean data: the predictions are within a few mm)
  int icp_rounds = 6;         // per start hypothesis
  int yaw_hypotheses = 12;    // start
  int start_candidates = 8;   // frames of the first 2 s tried as the start (the best fit starts)
  double prior_rad = 0.1;     // each frame's pose held to its prediction with this sd (0: not)
  double fps = 0.0;           // the points' rate: noisy points are relabelled from the smoothed poses (0: not)
  bool IsValid(std::string* error) const;
};

struct PointLabelling {
  // labels[f][p]: the subject marker of point p of frame f, -1 = ghost / not taken.
  std::vector<std::vector<int>> labels;
  std::vector<Eigen::VectorXd> poses;  // the pose of every frame
  std::vector<double> rms_mm;          // fit residual of the taken points, per frame (NaN: none)
  std::vector<char> started;           // 1: the frame was a (re)start
  double noise_mm = 0.0;               // the final noise estimate (per axis)
  int extra_markers = 0;               // the subject's extra points the labeller modelled (never a label)
  int starts = 0;
  double start_seconds = 0.0;          // time spent in starts (the rest is tracking)
};

// points[f]: the frame's points (world, model axes, metres), any order.
PointLabelling LabelPoints(const Subject& subject, const std::vector<std::vector<Eigen::Vector3d>>& points,
                           const PointLabelOptions& options = {});

// Its labels are scored by eval/label_score.h (ScoreLabels).

// The paper's degradations applied to 3-D points, for measuring a labeller:
// each truly labelled point kept with probability `detection_rate`,
// Poisson(false_positives_pct / 100 x num_markers) ghost points per frame
// uniformly in the frame's box of the labelled points grown by 0.1 m, and
// every kept point moved by an isotropic Gaussian of `noise_mm` per axis.
// Each frame draws from its own stream (seed, frame); the points are
// shuffled. Ghosts already present stay (and get the noise).
struct PointPerturbation {
  double detection_rate = 1.0;
  double false_positives_pct = 0.0;
  double noise_mm = 0.0;
  uint64_t seed = 1;
  bool IsValid(std::string* error) const;
  bool active() const { return detection_rate < 1.0 || false_positives_pct > 0.0 || noise_mm > 0.0; }
};
// points and truth (-1 = ghost) of every frame, changed in place; *source
// (when given, same layout) follows each point: the index of the input
// point it came from, -1 for an added ghost.
void PerturbPoints(const PointPerturbation& options, int num_markers, std::vector<std::vector<Eigen::Vector3d>>* points,
                   std::vector<std::vector<int>>* truth, std::vector<std::vector<int>>* source = nullptr);

// A marker's point seen twice: the systems sometimes reconstruct one
// marker as two points a few mm apart (the Plug-in Gait walk's right heel:
// a second point appears at frame 19 and follows it within 1-23 mm, as
// rigid with the foot's other markers as the labelled one: 2.3 mm sd of
// the distance to RTOE against 2.4), and which of the two a frame's
// assignment takes is a coin toss. The points are linked into tracks
// (mutual nearest neighbours of the constant-velocity predictions, frame
// to frame, within `link_m`); where a marker's label leaves a track that
// goes on, unlabelled, for a track born later within `duplicate_m` of it,
// the label stays on the older track (frame by frame, so for as long as
// both go on). labels[f][p] as PointLabelling::labels. LabelPoints runs it
// (15 mm, 30 mm) when its noise estimate is small enough for the links
// (4 sqrt(3) sigma < 7.5 mm).
void KeepOlderTracks(const std::vector<std::vector<Eigen::Vector3d>>& points, double link_m, double duplicate_m,
                     std::vector<std::vector<int>>* labels);

// Taps of a Gaussian low-pass at cutoff_hz for samples at fps: sd = fps /
// (2 pi cutoff_hz) samples (its gain at cutoff_hz is e^-1/2 = 0.61), taps
// to 3 sd either side, at most max_half (a take's length: taps beyond it
// weigh nothing): w[k + half] for k = -half..half.
std::vector<double> GaussianLowPassTaps(double fps, double cutoff_hz, int max_half);

// Each column of a sequence of 3 x N frames (a NaN column: no sample)
// low-passed over time with `taps` (GaussianLowPassTaps): the weighted mean
// of the column's samples within the window. A frame without a sample
// stays NaN unless fill_gaps, and with it where the window has none.
std::vector<Eigen::Matrix3Xd> LowPassColumns(const std::vector<Eigen::Matrix3Xd>& x, const std::vector<double>& taps,
                                             bool fill_gaps);

// Minimum-cost assignment of each row to a distinct column (rows <= cols),
// cost[r * cols + c]. Returns the column of every row. (Hungarian method
// with potentials, O(rows^2 cols).)
std::vector<int> AssignMinCost(const std::vector<double>& cost, int rows, int cols);

}  // namespace swarmcap
