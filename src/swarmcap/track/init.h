// Initialisation of the tracker at the first frame.
//
//  - truth: the paper's protocol (section IV): the ground-truth pose, i.e.
//    the oracle fit (track/oracle_fit.h) of the truth markers of frame 0.
//  - auto: no ground truth.
//    1. Triangulation: the detections of frame 0 are undistorted, every pair
//       of views is matched by the symmetric epipolar distance, each match
//       is triangulated by DLT and kept when it reprojects onto a detection
//       in at least min_views views; a candidate that explains fewer than
//       two detections not already explained by a better one is a ghost.
//    2. Root: at the points' median (horizontally) and at the subject's
//       rest pelvis height above the lowest point, upright, every joint at
//       its rest angle.
//    3. Global search over yaw_hypotheses headings (evenly spaced about the
//       vertical). Each is refined by `rounds` sweeps of the six stages
//       with sigma scaled from start_sigma_scale down to 1, under
//       anatomical joint limits (else a body facing the other way with its
//       knees bent backwards explains the detections as well), a robust
//       gate widened to wide_gate_px (a wide basin for limbs far from their
//       detections) and a term asking every triangulated point to be
//       explained by a model marker (the likelihoods only ask each model
//       marker to be explained, so two limbs can share detections). Then
//       articulated ICP on the triangulated points (one-to-one matches,
//       Levenberg-Marquardt) and one more sweep; the ICP result is kept
//       when it costs less. The heading of lowest cost wins.
//    4. final_rounds sweeps with the tracking likelihood and sigma; the
//       result starts the tracking (frame 0 is then tracked from it).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "swarmcap/body/body_model.h"
#include "swarmcap/camera/rig.h"
#include "swarmcap/io/take.h"
#include "swarmcap/io/take_files.h"
#include "swarmcap/likelihood/frame_points.h"

namespace swarmcap {

class Tracker;
struct TrackerOptions;

// Articulated ICP against unlabelled 3-D points (3 x P, world): every
// model marker is matched one-to-one to a point (greedily, nearest pairs
// first, pairs farther than max_pair_m left out), the pose is fitted to the
// matches by Levenberg-Marquardt (optim/marker_fit.h), and again until the
// matches stop changing (at most `iterations` rounds; fewer than 4 matches
// end it). The one-to-one matching keeps two limbs off the same points.
// Returns the fitted pose (q itself when nothing matched); not clamped into
// the joint limits.
Eigen::VectorXd FitPoseToPoints(const BodyModel& model, const Eigen::Matrix3Xd& points, Eigen::VectorXd q,
                                int iterations, double max_pair_m);

struct AutoInitOptions {
  TriangulationOptions triangulation;
  // Label the triangulated points by the model's geometry (LabelPoints) and
  // start from the fits of the label_candidates best labellings; the
  // heading search below runs only when no labelling is found.
  bool label_points = true;
  double label_tolerance_m = 0.03;  // > 0 (2.5 x for the pelvis and shoulders: the spine bends)
  int label_candidates = 6;         // >= 1
  int yaw_hypotheses = 8;          // headings 360 / N degrees apart; >= 1
  int rounds = 4;                  // sweeps per hypothesis; >= 1
  double start_sigma_scale = 5.0;  // sigma multiplier of the first round (then geometric down to 1); >= 1
  int final_rounds = 2;            // sweeps of the best hypothesis with the tracking settings; >= 0
  double wide_gate_px = 150.0;     // robust likelihood gate during the hypothesis search (<= 0: unchanged)
  // During the hypothesis search every triangulated point must be explained
  // by a model marker (Tracker::SetPointPrior): weight (0: off) and scale.
  double point_prior_weight = 1.0;     // >= 0
  double point_prior_scale_m = 0.02;   // > 0
  // The hypothesis search respects the anatomical joint limits
  // (body/joint_limits.h), so that a knee cannot bend backwards and a body
  // facing the other way cannot mimic the right one.
  bool anatomical_limits = true;
  // After its sweeps every hypothesis is fitted to the triangulated points
  // by articulated ICP (one-to-one matches, Levenberg-Marquardt), then swept
  // once more; the ICP result is kept when it costs less.
  int icp_iterations = 10;              // >= 0 (0: off)
  double icp_max_pair_m = 0.3;          // > 0
  // InitResult's confidence: hypotheses farther apart than distinct_mm
  // (mean marker distance) are distinct labellings; the labelling is
  // ambiguous when the best costs at least ambiguity_ratio x the best
  // distinct other one.
  double distinct_mm = 50.0;       // > 0
  double ambiguity_ratio = 0.9;    // in (0, 1]
  bool IsValid(std::string* error) const;
};

struct InitResult {
  std::string mode;          // "truth", "auto" or "pose" (TrackerOptions::init_pose)
  Eigen::VectorXd q;         // the starting pose of the tracking
  double cost = 0.0;         // its cost on frame 0 (the tracking likelihood)
  long evaluations = 0;      // likelihood evaluations spent (auto)
  double ms = 0.0;           // wall time
  // truth
  double fit_rms_mm = -1.0;  // the oracle fit's RMS marker residual at frame 0
  // auto
  int triangulated_points = 0;
  int labellings = 0;  // hypotheses from labelled points (0: the heading search ran)
  Eigen::Vector3d root_guess = Eigen::Vector3d::Zero();
  std::vector<double> hypothesis_yaw_rad;
  std::vector<double> hypothesis_cost;
  int best_hypothesis = -1;
  // How sure the labelling is: the lowest cost of any hypothesis whose pose
  // differs from the chosen one's (mean marker distance > distinct_mm: e.g.
  // the legs swapped), and chosen cost / that cost (-1 when every
  // hypothesis ended at the same pose; > 1 when the feet-forward rule chose
  // a labelling over a cheaper one). ambiguous: ratio >= ambiguity_ratio.
  double second_cost = -1.0;
  double second_distance_mm = -1.0;
  double cost_ratio = -1.0;  // -1: no distinct second hypothesis
  bool ambiguous = false;
  // A re-initialisation during tracking: its frame, and whether its pose won.
  int frame = 0;
  bool used = true;

  nlohmann::json ToJson() const;
};

// The oracle fit of the take's truth markers of frame 0. Throws InputError
// when the take has no truth (or none for frame 0).
InitResult InitializeFromTruth(const Take& take, const BodyModel& model);

// The automatic initialisation above, on frame `frame` of `detections`,
// with `tracker`'s settings (its seed, threads, budgets, likelihood).
// Never throws on the outcome: with no triangulated point the root guess is
// the rest pose's position.
InitResult InitializeAuto(Tracker& tracker, const Detections& detections, int frame);
// The same on a frame of 3-D points (TrackInput::kPoints): the points are
// the triangulated points, the searches score them with the 3-D likelihood
// (its gate widened to 0.3 m during the hypothesis search when
// wide_gate_px > 0).
InitResult InitializeAuto(Tracker& tracker, const Eigen::Matrix3Xd& points, int frame);

}  // namespace swarmcap
