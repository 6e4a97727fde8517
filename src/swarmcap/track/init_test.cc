#include "swarmcap/track/init.h"

#include <memory>

#include <gtest/gtest.h>

#include "swarmcap/body/kinematics.h"
#include "swarmcap/eval/metrics.h"
#include "swarmcap/geometry/rotation.h"
#include "swarmcap/synth/synthesize.h"
#include "swarmcap/track/oracle_fit.h"
#include "swarmcap/track/tracker.h"
#include "swarmcap/util/error.h"

namespace swarmcap {
namespace {

Take MakeTake(const std::string& motion, double duration_s, double fp_pct = 0.0, double dr = 1.0) {
  SynthOptions o;
  o.motion = motion;
  o.builtin_duration_s = duration_s;
  o.truth = "model";
  o.false_positives_pct = fp_pct;
  o.detection_rate = dr;
  return Synthesize(o);
}

// The distance from p to the nearest truth marker of frame 0.
double NearestMarkerM(const Take& take, const Eigen::Vector3d& p) {
  return (take.truth->positions[0].colwise() - p).colwise().norm().minCoeff();
}

TEST(TriangulateDetections, FindsEveryMarkerOfACleanFrame) {
  const Take take = MakeTake("builtin:walk", 0.1);
  const std::vector<TriangulatedPoint> pts = TriangulateDetections(take.rig, take.detections, 0);
  EXPECT_EQ(pts.size(), static_cast<size_t>(kNumMarkers));
  for (const TriangulatedPoint& p : pts) {
    EXPECT_LT(NearestMarkerM(take, p.position), 1e-6);
    EXPECT_GE(p.views, 3);
    EXPECT_LT(p.rms_px, 1e-3);
  }
}

TEST(TriangulateDetections, IgnoresClutterAndSurvivesMisses) {
  const Take take = MakeTake("builtin:walk", 0.1, 40.0, 0.9);
  const std::vector<TriangulatedPoint> pts = TriangulateDetections(take.rig, take.detections, 0);
  EXPECT_GE(pts.size(), 12u);
  int far = 0;
  for (const TriangulatedPoint& p : pts) far += NearestMarkerM(take, p.position) > 0.01;
  EXPECT_LE(far, 1);
}

TEST(TriangulateDetections, OnTheTrackersObservationsGivesTheSamePoints) {
  // The tracker's FrameObservations answer the support queries from their
  // gated grid (a likelihood's gate); the points must be those of a plain one.
  const Take take = MakeTake("builtin:walk", 0.1, 40.0, 0.9);
  FrameObservations obs;
  obs.SetRig(take.rig);
  obs.set_gate_px(25.0);
  for (int f = 0; f < take.detections.num_frames(); ++f) {
    obs.SetFrame(take.detections, f);
    const std::vector<TriangulatedPoint> a = TriangulateDetections(obs);
    const std::vector<TriangulatedPoint> b = TriangulateDetections(take.rig, take.detections, f);
    ASSERT_EQ(a.size(), b.size()) << f;
    for (size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i].position, b[i].position) << f;
      EXPECT_EQ(a[i].views, b[i].views) << f;
    }
  }
}

TEST(TriangulateDetections, NoDetectionsNoPoints) {
  Take take = MakeTake("builtin:walk", 0.1);
  for (int v = 0; v < take.detections.num_views(); ++v) take.detections.Mutable(0, v).resize(2, 0);
  EXPECT_TRUE(TriangulateDetections(take.rig, take.detections, 0).empty());
}

TEST(LabelPoints, LabelsACleanFrameExactlyAmongItsCandidates) {
  for (const char* motion : {"builtin:walk", "builtin:jump", "builtin:wave"}) {
    const Take take = MakeTake(motion, 0.1);
    const BodyModel model = BuildTakeBodyModel(take);
    // The truth markers, shuffled: the labelling must not depend on order.
    const Eigen::Matrix3Xd& truth = take.truth->positions[0];
    Eigen::Matrix3Xd pts(3, kNumMarkers);
    for (int m = 0; m < kNumMarkers; ++m) pts.col(m) = truth.col((m * 7 + 3) % kNumMarkers);
    const std::vector<Eigen::Matrix3Xd> labelled = LabelPoints(model, pts, 0.03, 6);
    ASSERT_FALSE(labelled.empty()) << motion;
    bool exact = false;
    for (const Eigen::Matrix3Xd& l : labelled) {
      ASSERT_EQ(l.cols(), kNumMarkers);
      exact = exact || (l.allFinite() && (l - truth).cwiseAbs().maxCoeff() < 1e-12);
    }
    EXPECT_TRUE(exact) << motion;
  }
}

TEST(LabelPoints, TooFewPointsGiveNothing) {
  const Take take = MakeTake("builtin:walk", 0.1);
  const BodyModel model = BuildTakeBodyModel(take);
  EXPECT_TRUE(LabelPoints(model, Eigen::Matrix3Xd(3, 2), 0.03, 6).empty());
  EXPECT_TRUE(LabelPoints(model, take.truth->positions[0], 0.03, 0).empty());
}

TEST(InitializeFromTruth, IsTheOracleFitOfFrameZero) {
  const Take take = MakeTake("builtin:wave", 0.1);
  const BodyModel model = BuildTakeBodyModel(take);
  const InitResult r = InitializeFromTruth(take, model);
  const OracleFitResult fit = FitTakeToTruth(take, model);
  EXPECT_EQ(r.mode, "truth");
  EXPECT_TRUE(r.q.isApprox(fit.poses.q[0], 1e-12));
  EXPECT_NEAR(r.fit_rms_mm, fit.rms_mm[0], 1e-9);
  Take no_truth = take;
  no_truth.truth.reset();
  EXPECT_THROW(InitializeFromTruth(no_truth, model), InputError);
}

TEST(InitializeAuto, WithoutALabellingTheHeadingSearchRuns) {
  const Take take = MakeTake("builtin:walk", 0.1);
  const BodyModel model = BuildTakeBodyModel(take);
  TrackerOptions o;
  o.init = "auto";
  o.auto_init.label_points = false;
  o.auto_init.yaw_hypotheses = 2;
  o.auto_init.rounds = 1;
  o.auto_init.final_rounds = 0;
  Tracker tracker(model, take.rig, take.info.fps, o);
  const InitResult r = InitializeAuto(tracker, take.detections, 0);
  EXPECT_EQ(r.labellings, 0);
  ASSERT_EQ(r.hypothesis_cost.size(), 2u);
  EXPECT_NEAR(r.hypothesis_yaw_rad[1], kPi, 1e-12);
  EXPECT_GT(r.evaluations, 2 * 4300);
  EXPECT_TRUE(r.q.allFinite());
}

TEST(InitializeAuto, FindsTheSubjectWithoutGroundTruth) {
  const Take take = MakeTake("builtin:walk", 0.3);
  const BodyModel model = BuildTakeBodyModel(take);
  TrackerOptions o;
  o.init = "auto";
  Tracker tracker(model, take.rig, take.info.fps, o);
  const InitResult r = InitializeAuto(tracker, take.detections, 0);
  EXPECT_EQ(r.mode, "auto");
  EXPECT_EQ(r.triangulated_points, kNumMarkers);
  EXPECT_GE(r.labellings, 1);
  EXPECT_EQ(static_cast<int>(r.hypothesis_cost.size()), r.labellings);
  EXPECT_GE(r.best_hypothesis, 0);
  EXPECT_GT(r.evaluations, 0);
  // The root guess is near the true pelvis.
  EXPECT_LT((r.root_guess - take.truth->positions[0].col(kPelvis)).norm(), 0.15);
  // The labelled fit is the truth pose.
  BodyData data(model);
  ForwardKinematics(model, r.q, &data);
  EXPECT_LT((data.markers - take.truth->positions[0]).colwise().norm().maxCoeff(), 0.01);
  // And the whole take tracks from it.
  const TrackResult t = TrackTake(take, model, o);
  const EvalResult e = Evaluate(*take.truth, t.markers);
  EXPECT_GE(e.mmta_pct, 95.0);
  EXPECT_LT(e.mean_mm, 20.0);
}

}  // namespace
}  // namespace swarmcap
