// Initialisation of the tracker at the first frame.
//
//  - truth: the paper's protocol (section IV): the ground-truth pose, i.e.
//    the oracle fit (track/oracle_fit.h) of the truth markers of frame 0.
//  - auto: no ground truth. The detections of frame 0 are triangulated
//    (every pair of views is matched by the symmetric epipolar distance of
//    the undistorted detections, each match is triangulated by DLT and
//    kept when it reprojects onto a detection in at least min_views views;
//    duplicates are merged). The root is put at the points' centroid
//    (horizontally) and at the subject's rest pelvis height above the
//    lowest point, standing upright in the model's rest pose. Then a global
//    search: yaw_hypotheses headings (evenly spaced about the vertical),
//    each refined by `rounds` sweeps of the six stages on frame 0 with
//    sigma scaled from start_sigma_scale down to 1 and a likelihood whose
//    gate is widened to wide_gate_px (a wide basin for limbs that start far
//    from their detections); the hypothesis of lowest cost is refined by
//    final_rounds sweeps with the tracking likelihood and sigma, and the
//    result starts the tracking.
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

namespace swarmcap {

class Tracker;
struct TrackerOptions;

struct TriangulationOptions {
  double epipolar_threshold_px = 3.0;      // pair matches: symmetric epipolar distance below this; > 0
  double reprojection_threshold_px = 3.0;  // a view supports a point when a detection is this close; > 0
  int min_views = 3;                       // views that must see a point; >= 2
  double merge_distance_m = 0.02;          // points closer than this are one; >= 0
  bool IsValid(std::string* error) const;
};

struct TriangulatedPoint {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // world, metres
  int views = 0;                                       // views whose detection it explains
  double rms_px = 0.0;                                 // reprojection RMS over those views
};

// The 3-D points that the detections of `frame` agree on (see above),
// most-supported first. Cameras with distortion are handled (detections
// are undistorted first). `detections` must have rig.num_cameras() views
// (checked).
std::vector<TriangulatedPoint> TriangulateDetections(const Rig& rig, const Detections& detections, int frame,
                                                     const TriangulationOptions& options = {});

struct AutoInitOptions {
  TriangulationOptions triangulation;
  int yaw_hypotheses = 8;          // headings 360 / N degrees apart; >= 1
  int rounds = 4;                  // sweeps per hypothesis; >= 1
  double start_sigma_scale = 5.0;  // sigma multiplier of the first round (then geometric down to 1); >= 1
  int final_rounds = 2;            // sweeps of the best hypothesis with the tracking settings; >= 0
  double wide_gate_px = 150.0;     // robust likelihood gate during the hypothesis search (<= 0: unchanged)
  bool IsValid(std::string* error) const;
};

struct InitResult {
  std::string mode;          // "truth" or "auto"
  Eigen::VectorXd q;         // the starting pose of the tracking
  double cost = 0.0;         // its cost on frame 0 (the tracking likelihood)
  long evaluations = 0;      // likelihood evaluations spent (auto)
  double ms = 0.0;           // wall time
  // truth
  double fit_rms_mm = -1.0;  // the oracle fit's RMS marker residual at frame 0
  // auto
  int triangulated_points = 0;
  Eigen::Vector3d root_guess = Eigen::Vector3d::Zero();
  std::vector<double> hypothesis_yaw_rad;
  std::vector<double> hypothesis_cost;
  int best_hypothesis = -1;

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

}  // namespace swarmcap
