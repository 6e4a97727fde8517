// The 3-D points of a frame's detections: triangulation of the detections
// that the views agree on, and their labelling as the body model's markers
// from its geometry alone. Below the tracker (track/), which uses them for
// its point prior, its automatic initialisation and its re-initialisation,
// on the frame's FrameObservations (no second undistortion and pairing).
//
// Triangulation: the frame's (undistorted) detections of every pair of
// views are matched by the symmetric epipolar distance, each match is
// triangulated by DLT and re-triangulated from every view with a detection
// where it projects, and kept when at least min_views views support it; a
// candidate that explains fewer than two detections not already explained
// by a better one is a ghost, and one within merge_distance_m of a kept
// point is the same point.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "swarmcap/body/body_model.h"
#include "swarmcap/camera/rig.h"
#include "swarmcap/io/take_files.h"
#include "swarmcap/likelihood/likelihood.h"

namespace swarmcap {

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
  std::vector<std::pair<int, int>> support;            // those (view, detection index), views ascending
};

// The 3-D points that the detections of `frame` agree on (see above),
// most-supported first. Cameras with distortion are handled (detections
// are undistorted first). `detections` must have rig.num_cameras() views
// (checked).
std::vector<TriangulatedPoint> TriangulateDetections(const Rig& rig, const Detections& detections, int frame,
                                                     const TriangulationOptions& options = {});
// The same on a frame that `obs` holds (FrameObservations::SetFrame): its
// undistorted detections, its table of pair epipolar distances and its
// detection grids, so the tracker triangulates without undistorting and
// pairing the detections a second time. The overload above prepares a
// FrameObservations and calls this.
std::vector<TriangulatedPoint> TriangulateDetections(const FrameObservations& obs,
                                                     const TriangulationOptions& options = {});

// The points' positions as the columns of a 3 x P matrix.
Eigen::Matrix3Xd PointPositions(const std::vector<TriangulatedPoint>& points);

// Labels unlabelled 3-D points (3 x P, e.g. TriangulateDetections) as the
// body model's markers, from the model's geometry alone: the six torso
// markers (pelvis, hips, shoulders, neck) are rigid with the root, so
// triples of points whose distances match (l_hip, r_hip, neck) give rigid
// torso placements (Kabsch), each completed by the nearest points to the
// other three; from each torso the limbs (shoulder -> elbow -> wrist ->
// hand, hip -> knee -> ankle -> toe, neck -> head_top) are chains of
// points whose distances match the model's link lengths within
// tolerance_m (a marker may be missing: it costs tolerance_m), and the
// disjoint combination of chains with the least total error wins. Returns
// up to max_candidates targets (3 x kNumMarkers, NaN = unlabelled), the
// best torso fit first. A torso facing the other way (left and right
// swapped) fits nearly as well, which is why several are returned.
std::vector<Eigen::Matrix3Xd> LabelPoints(const BodyModel& model, const Eigen::Matrix3Xd& points,
                                          double tolerance_m, int max_candidates);

}  // namespace swarmcap
