#include "swarmcap/track/detection_labels.h"

#include <gtest/gtest.h>

#include "swarmcap/eval/label_score.h"
#include "swarmcap/synth/synthesize.h"

namespace swarmcap {
namespace {

// A clean built-in walk (4 views, 19 markers) with its true labels.
Take WalkTake(double false_positives_pct) {
  SynthOptions o;
  o.motion = "builtin:walk";
  o.builtin_duration_s = 1.2;
  o.false_positives_pct = false_positives_pct;
  o.truth = "model";
  o.seed = 3;
  return Synthesize(o);
}

// The truth moved by a fixed offset per marker (what a model's markers do
// on real skin markers: off by a slowly changing amount).
MarkerTrack Shifted(const MarkerTrack& truth, double offset_m) {
  MarkerTrack out = truth;
  for (Eigen::Matrix3Xd& x : out.positions) {
    for (int m = 0; m < x.cols(); ++m) {
      const double a = 0.7 * m;
      x.col(m) += offset_m * Eigen::Vector3d(std::cos(a), 0.5, std::sin(a)).normalized();
    }
  }
  return out;
}

TEST(DetectionLabels, TruthLabelsEveryDetection) {
  const Take take = WalkTake(0.0);
  ASSERT_TRUE(take.detection_labels.has_value());
  const auto labels = LabelDetections(take.rig, take.detections, *take.truth, DetectionLabelOptions{});
  const LabelScore s = ScoreLabels(labels, take.detection_labels->labels);
  EXPECT_GT(s.true_positives, 1000);
  EXPECT_EQ(s.false_positives, 0);
  EXPECT_EQ(s.false_negatives, 0);
}

TEST(DetectionLabels, GhostsStayUnlabelled) {
  const Take take = WalkTake(50.0);
  const auto labels = LabelDetections(take.rig, take.detections, *take.truth, DetectionLabelOptions{});
  const LabelScore s = ScoreLabels(labels, take.detection_labels->labels);
  EXPECT_GT(s.precision(), 0.99);
  EXPECT_GT(s.recall(), 0.99);
}

TEST(DetectionLabels, RefinementFollowsAModelsOffset) {
  // 40 mm off: about 8-14 px in these views, so a 10 px gate misses part
  // of the detections and takes clutter; the passes measure the offsets
  // from the detections labelled and label again.
  const Take take = WalkTake(50.0);
  const MarkerTrack off = Shifted(*take.truth, 0.04);
  DetectionLabelOptions o;
  o.match_px = 10.0;
  const double f1_plain = ScoreLabels(LabelDetections(take.rig, take.detections, off, o),
                                      take.detection_labels->labels).f1();
  o.refine_passes = 2;
  const double f1_refined = ScoreLabels(LabelDetections(take.rig, take.detections, off, o),
                                        take.detection_labels->labels).f1();
  EXPECT_LT(f1_plain, 0.95);
  EXPECT_GT(f1_refined, 0.99);
}

TEST(DetectionLabels, FramesNotTrackedStayUnlabelled) {
  const Take take = WalkTake(0.0);
  MarkerTrack part = *take.truth;
  part.frames.resize(5);
  part.positions.resize(5);
  DetectionLabelOptions o;
  o.refine_passes = 1;
  const auto labels = LabelDetections(take.rig, take.detections, part, o);
  const int nv = take.detections.num_views();
  for (int f = 0; f < take.detections.num_frames(); ++f) {
    for (int v = 0; v < nv; ++v) {
      if (f < 5) continue;
      for (int m : labels[static_cast<size_t>(f) * nv + v]) EXPECT_EQ(m, -1);
    }
  }
  const auto none = LabelDetections(take.rig, take.detections, MarkerTrack{}, o);
  for (const auto& l : none) {
    for (int m : l) EXPECT_EQ(m, -1);
  }
}

TEST(NearestFirstAssignment, ClosestPairsFirstOneToOneTiesToTheLowerMarker) {
  NearestFirstAssignment a;
  std::vector<int> labels(3, 7);  // overwritten: every observation gets a label or -1
  a.Add(4.0, 0, 0);
  a.Add(1.0, 1, 0);  // marker 1 is closer to observation 0 than marker 0 is
  a.Add(9.0, 0, 1);
  a.Add(2.0, 2, 1);  // marker 2 and marker 3 tie for observation 1: the lower takes it
  a.Add(2.0, 3, 1);
  a.Assign(4, &labels);
  EXPECT_EQ(labels, (std::vector<int>{1, 2, -1}));
  a.Clear();
  a.Assign(4, &labels);
  EXPECT_EQ(labels, (std::vector<int>{-1, -1, -1}));
}

TEST(DetectionLabels, PointsAreLabelledByTheNearestMarker) {
  const Take take = WalkTake(0.0);
  const MarkerTrack& truth = *take.truth;
  // Each frame's points: its markers in reverse order, 5 mm off, and a
  // ghost far from all of them.
  std::vector<Eigen::Matrix3Xd> points;
  for (const Eigen::Matrix3Xd& x : truth.positions) {
    Eigen::Matrix3Xd p(3, x.cols() + 1);
    for (int m = 0; m < x.cols(); ++m) p.col(x.cols() - 1 - m) = x.col(m) + Eigen::Vector3d(0.005, 0, 0);
    p.col(x.cols()) = Eigen::Vector3d(10, 10, 10);
    points.push_back(p);
  }
  points.emplace_back(3, 2);  // a frame the track does not hold
  points.back().setZero();
  const auto labels = LabelFramePoints(points, truth, 0.02);
  ASSERT_EQ(labels.size(), points.size());
  for (size_t f = 0; f + 1 < points.size(); ++f) {
    const int n = static_cast<int>(truth.positions[f].cols());
    for (int k = 0; k < n; ++k) EXPECT_EQ(labels[f][k], n - 1 - k) << f;
    EXPECT_EQ(labels[f][n], -1);
  }
  EXPECT_EQ(labels.back(), (std::vector<int>{-1, -1}));
  // A radius under the 5 mm offset matches nothing.
  for (const auto& l : LabelFramePoints(points, truth, 0.004)) {
    for (int m : l) EXPECT_EQ(m, -1);
  }
}

TEST(DetectionLabels, OptionsAreChecked) {
  std::string error;
  DetectionLabelOptions o;
  EXPECT_TRUE(o.IsValid(&error));
  o.match_px = 0.0;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("match_px"), std::string::npos);
  o = DetectionLabelOptions{};
  o.refine_passes = -1;
  EXPECT_FALSE(o.IsValid(&error));
  o = DetectionLabelOptions{};
  o.window_frames = -1;
  EXPECT_FALSE(o.IsValid(&error));
  o = DetectionLabelOptions{};
  o.max_offset_m = 0.0;
  EXPECT_FALSE(o.IsValid(&error));
  o = DetectionLabelOptions{};
  o.measure_scale = 0.5;
  EXPECT_FALSE(o.IsValid(&error));
}

}  // namespace
}  // namespace swarmcap
