#include "swarmcap/track/limb_hypotheses.h"

#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "swarmcap/body/kinematics.h"
#include "swarmcap/optim/marker_fit.h"
#include "swarmcap/synth/synthesize.h"
#include "swarmcap/track/limb_motion.h"
#include "swarmcap/track/oracle_fit.h"

namespace swarmcap {
namespace {

constexpr int kLeftLeg[] = {12, 13, 14};   // l_knee, l_ankle, l_toe (markers.h)
constexpr int kRightLeg[] = {16, 17, 18};  // r_knee, r_ankle, r_toe

Eigen::Matrix3Xd MarkersOf(const BodyModel& model, const Eigen::VectorXd& q) {
  BodyData data(model);
  ForwardKinematics(model, q, &data);
  return data.markers;
}

// Mean distance (mm) of the six leg markers of q from `truth`.
double LegErrorMm(const BodyModel& model, const Eigen::VectorXd& q, const Eigen::Matrix3Xd& truth) {
  const Eigen::Matrix3Xd m = MarkersOf(model, q);
  double sum = 0.0;
  for (int k = 0; k < 3; ++k) {
    sum += (m.col(kLeftLeg[k]) - truth.col(kLeftLeg[k])).norm() + (m.col(kRightLeg[k]) - truth.col(kRightLeg[k])).norm();
  }
  return 1000.0 * sum / 6.0;
}

// A built-in jog whose legs, at frame `frame`, are fitted onto each other's
// markers: the swap that every marker and every detection explains.
struct SwapCase {
  Take take;
  std::unique_ptr<BodyModel> model;
  std::vector<Eigen::VectorXd> truth_q;
  std::vector<Eigen::Matrix3Xd> truth_markers;
  int frame = 0;
  Eigen::VectorXd swapped;
};

std::unique_ptr<SwapCase> MakeSwapCase() {
  auto c = std::make_unique<SwapCase>();
  SynthOptions o;
  o.motion = "builtin:jog";
  o.builtin_duration_s = 1.0;
  o.fps = 25.0;
  o.truth = "model";
  c->take = Synthesize(o);
  c->model = std::make_unique<BodyModel>(BuildTakeBodyModel(c->take));
  const OracleFitResult fit = FitTakeToTruth(c->take, *c->model);
  c->truth_q = fit.poses.q;
  c->truth_markers = fit.markers.positions;
  // The frame where the legs' markers are closest but still apart (>= 0.1 m
  // on average): where legs cross, and swap.
  double best = 1e9;
  for (int f = 3; f < static_cast<int>(c->truth_q.size()); ++f) {
    const Eigen::Matrix3Xd& m = c->truth_markers[f];
    double d = 0.0;
    for (int k = 0; k < 3; ++k) d += (m.col(kLeftLeg[k]) - m.col(kRightLeg[k])).norm() / 3.0;
    if (d >= 0.1 && d < best) {
      best = d;
      c->frame = f;
    }
  }
  Eigen::Matrix3Xd target = c->truth_markers[c->frame];
  for (int k = 0; k < 3; ++k) target.col(kLeftLeg[k]).swap(target.col(kRightLeg[k]));
  c->swapped = c->truth_q[c->frame];
  BodyData data(*c->model);
  FitPoseToMarkers(*c->model, target, MarkerFitOptions{}, &c->swapped, &data);
  return c;
}

TEST(LimbMotion, MarkersAreTheOnesTheLimbMoves) {
  const std::unique_ptr<SwapCase> c = MakeSwapCase();
  EXPECT_EQ(LimbMotionMarkers(*c->model, "left_leg"), (std::vector<int>{12, 13, 14}));  // not l_hip (11)
  EXPECT_EQ(LimbMotionMarkers(*c->model, "right_leg"), (std::vector<int>{16, 17, 18}));  // not r_hip (15)
  EXPECT_TRUE(LimbMotionMarkers(*c->model, "right_arm").empty());  // the legs only
  EXPECT_TRUE(LimbMotionMarkers(*c->model, "torso").empty());
  EXPECT_TRUE(LimbMotionMarkers(*c->model, "head").empty());
  EXPECT_TRUE(LimbMotionMarkers(*c->model, "tail").empty());
}

TEST(LimbMotion, CostIsCauchyInTheDistanceFromTheConstantVelocityPrediction) {
  Eigen::Matrix3Xd before = Eigen::Matrix3Xd::Zero(3, 4), previous = Eigen::Matrix3Xd::Zero(3, 4);
  previous(0, 1) = 0.1;
  const Eigen::Matrix3Xd predicted = PredictMarkers(previous, before, 1.0);
  EXPECT_DOUBLE_EQ(predicted(0, 1), 0.2);
  EXPECT_DOUBLE_EQ(PredictMarkers(previous, before, 0.5)(0, 1), 0.15);
  LimbMotionPrior prior;
  EXPECT_FALSE(prior.active());
  prior.Set(predicted, 0.1, 2.0);
  EXPECT_TRUE(prior.active());
  EXPECT_DOUBLE_EQ(prior.scale_m(), 0.1);
  const std::vector<int> limb = {1, 2};
  EXPECT_DOUBLE_EQ(prior.Cost(predicted, limb), 0.0);
  Eigen::Matrix3Xd x = predicted;
  x(1, 1) += 0.1;  // one scale off: log(2), weight 2, over 4 markers
  EXPECT_NEAR(prior.Cost(x, limb), 2.0 * std::log(2.0) / 4.0, 1e-12);
  EXPECT_NEAR(prior.MeanDistance(x, limb), 0.05, 1e-12);
  EXPECT_DOUBLE_EQ(prior.Cost(x, {0, 3}), 0.0);  // the other markers are where predicted
  prior.Clear();
  EXPECT_DOUBLE_EQ(prior.Cost(x, limb), 0.0);
}

TEST(LimbHypotheses, OffByDefaultAndForThePaperAndChecked) {
  TrackerOptions o;
  EXPECT_EQ(o.motion_prior_weight, 0.0);
  EXPECT_FALSE(o.limb_hypotheses);
  o.motion_prior_weight = 1.0;
  o.limb_hypotheses = true;
  std::string error;
  EXPECT_TRUE(o.IsValid(&error)) << error;
  const TrackerOptions paper = TrackerOptions::Paper();
  EXPECT_EQ(paper.motion_prior_weight, 0.0);
  EXPECT_FALSE(paper.limb_hypotheses);
  o.motion_prior_weight = -1.0;
  EXPECT_FALSE(o.IsValid(&error));
  o.motion_prior_weight = 1.0;
  o.motion_prior_scale_m = 0.0;
  EXPECT_FALSE(o.IsValid(&error));
  o.motion_prior_scale_m = 11.0;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("--motion-prior-scale-m"), std::string::npos) << error;
  o.motion_prior_scale_m = 0.1;
  o.motion_velocity_factor = 1.5;
  EXPECT_FALSE(o.IsValid(&error));
}

TEST(LimbHypotheses, TheSwappedLegsAreFlaggedOnlyWithTheMotionTerm) {
  const std::unique_ptr<SwapCase> c = MakeSwapCase();
  const int f = c->frame;
  TrackerOptions options;
  options.motion_prior_weight = 1.0;
  options.limb_hypotheses = true;
  Tracker tracker(*c->model, c->take.rig, c->take.info.fps, options);
  tracker.SetFrame(c->take.detections, f);
  EXPECT_TRUE(SuspectLimbStages(tracker, c->truth_q[f]).empty());
  SetLimbMotionFromHistory(tracker, c->truth_q[f - 1], c->truth_q[f - 2]);
  EXPECT_TRUE(SuspectLimbStages(tracker, c->truth_q[f]).empty());
  EXPECT_EQ(SuspectLimbStages(tracker, c->swapped), (std::vector<int>{3, 4}));
  // The truth continues the legs' motion, the swap does not.
  EXPECT_LT(CostWithMotion(tracker, c->truth_q[f]), CostWithMotion(tracker, c->swapped));
}

TEST(LimbHypotheses, ATwoLegSwapKeptByTheSearchIsUndone) {
  const std::unique_ptr<SwapCase> c = MakeSwapCase();
  const int f = c->frame;
  ASSERT_GT(LegErrorMm(*c->model, c->swapped, c->truth_markers[f]), 100.0);
  TrackerOptions options;
  options.seed = 3;
  options.motion_prior_weight = 1.0;
  options.limb_hypotheses = true;
  Tracker tracker(*c->model, c->take.rig, c->take.info.fps, options);
  // Without the motion term and the alternatives (the old tracker) the
  // search from the swapped pose keeps the legs on each other's markers.
  const FrameEstimate old = tracker.TrackFrame(c->take.detections, f, c->swapped);
  EXPECT_GT(LegErrorMm(*c->model, old.q, c->truth_markers[f]), 100.0);
  SetLimbMotionFromHistory(tracker, c->truth_q[f - 1], c->truth_q[f - 2]);
  FrameEstimate est = tracker.TrackFrame(c->take.detections, f, c->swapped);
  TryLimbHypotheses(tracker, c->truth_q[f - 1], c->truth_q[f - 2], &est);
  EXPECT_EQ(est.limb_hypotheses, 2);
  EXPECT_TRUE(est.limb_hypothesis_won);
  EXPECT_LT(LegErrorMm(*c->model, est.q, c->truth_markers[f]), 10.0);
  EXPECT_DOUBLE_EQ(est.fitness, tracker.Cost(est.q));
  // Off: nothing tried.
  TrackerOptions off = options;
  off.limb_hypotheses = false;
  Tracker plain(*c->model, c->take.rig, c->take.info.fps, off);
  FrameEstimate kept = plain.TrackFrame(c->take.detections, f, c->swapped);
  TryLimbHypotheses(plain, c->truth_q[f - 1], c->truth_q[f - 2], &kept);
  EXPECT_EQ(kept.limb_hypotheses, 0);
}

}  // namespace
}  // namespace swarmcap
