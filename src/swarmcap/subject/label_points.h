// Labelling unlabelled 3-D points with a calibrated subject (issue 11,
// 3-D point input): in every frame, which recorded point is which of the
// subject's markers, and which points are ghosts.
//
// The subject is tracked through the frames: the first frame is found by
// trying the subject standing at the points' centroid, turned to
// `yaw_hypotheses` headings, each refined by iterated closest points (ICP);
// every next frame starts from the last pose moved on at constant velocity.
// In each ICP round every model marker takes its nearest free point within
// the gate (the closest pairs first, a point at most once), then the pose is
// fitted to those pairs (FitSubjectPose, robust). The final pairs are the
// labels; a point no marker takes is a ghost.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "swarmcap/subject/subject.h"

namespace swarmcap {

struct PointLabelOptions {
  double gate_m = 0.04;     // a marker takes no point farther than this
  int icp_rounds = 4;       // per frame
  int yaw_hypotheses = 12;  // first frame
  double prior_rad = 0.1;   // each frame's pose held to its prediction with this sd (0: not)
  bool IsValid(std::string* error) const;
};

struct PointLabelling {
  // labels[f][p]: the subject marker of point p of frame f, -1 = ghost / not taken.
  std::vector<std::vector<int>> labels;
  std::vector<Eigen::VectorXd> poses;  // the pose of every frame
  std::vector<double> rms_mm;          // fit residual of the taken points, per frame (NaN: none)
};

// points[f]: the frame's points (world, model axes, metres), any order.
PointLabelling LabelPoints(const Subject& subject, const std::vector<std::vector<Eigen::Vector3d>>& points,
                           const PointLabelOptions& options = {});

// Labelling precision, recall and F1 over points against the true labels
// (same layout; -1 = a ghost): a point given the wrong marker counts as a
// false positive and, if it had a label, a false negative too.
struct LabelScore {
  long true_positives = 0, false_positives = 0, false_negatives = 0;
  double precision() const;
  double recall() const;
  double f1() const;
};
LabelScore ScoreLabels(const std::vector<std::vector<int>>& estimated, const std::vector<std::vector<int>>& truth);

}  // namespace swarmcap
