#include "swarmcap/track/limb_hypotheses.h"

#include <array>
#include <chrono>
#include <string>

#include "swarmcap/body/kinematics.h"
#include "swarmcap/track/limb_motion.h"
#include "swarmcap/track/quality.h"

namespace swarmcap {
namespace {

// The limb stages: left_arm, right_arm, left_leg, right_leg.
constexpr int kFirstLimbStage = 1;
constexpr int kLastLimbStage = 4;

// A limb whose markers lie farther than this many motion-term scales from
// their prediction (on average) jumped: it gets an alternative too.
constexpr double kJumpScales = 2.0;

// Streams of the alternatives' stage searches: above the recovery's (2^48).
uint64_t HypothesisStream(int frame, size_t start) {
  return (uint64_t{1} << 50) + static_cast<uint64_t>(frame) * 4 + start;
}

// The starts tried for the suspect limbs: previous + factor x (previous -
// before) in joint angles; the frame's own search started at
// velocity_factor (0.5).
constexpr std::array<double, 2> kStartFactors = {1.0, 0.0};

// An alternative wins only when its cost (without the motion term) is at
// most this multiple of the estimate's: a swap costs about what the right
// pose costs, and on clean detections the motion term must not trade
// reprojection precision for smoothness.
constexpr double kMaxCostRatio = 1.25;

Eigen::Matrix3Xd MarkersOf(const BodyModel& model, const Eigen::VectorXd& q) {
  BodyData data(model);
  ForwardKinematics(model, q, &data);
  return data.markers;
}

bool Flagged(const FrameQuality& quality, int stage) {
  for (const std::string& name : quality.unsupported) {
    if (name == kStageNames[stage]) return true;
  }
  return false;
}

Eigen::VectorXd SearchLimbsFrom(Tracker& tracker, const Eigen::VectorXd& start, const std::vector<int>& limbs,
                                uint64_t stream, long* evaluations) {
  Eigen::VectorXd q = start;
  for (int s : limbs) tracker.SearchStage(s, 1.0, stream, &q, evaluations);
  double cost = tracker.Cost(q);
  ++*evaluations;
  if (tracker.options().refine) {
    tracker.Refine(&q, &cost);
    ++*evaluations;
  }
  return q;
}

}  // namespace

void SetLimbMotionFromHistory(Tracker& tracker, const Eigen::VectorXd& previous, const Eigen::VectorXd& before) {
  if (tracker.options().motion_prior_weight <= 0.0 || before.size() != previous.size()) {
    tracker.ClearMotionPrior();
    return;
  }
  const BodyModel& model = tracker.model();
  tracker.SetMotionPrior(PredictMarkers(MarkersOf(model, previous), MarkersOf(model, before),
                                        tracker.options().motion_velocity_factor));
}

std::vector<int> SuspectLimbStages(Tracker& tracker, const Eigen::VectorXd& q) {
  const Eigen::Matrix3Xd markers = MarkersOf(tracker.model(), q);
  const FrameQuality quality = AssessFrame(tracker.model(), tracker.observations(), markers, tracker.options().quality);
  const LimbMotionPrior& motion = tracker.motion_prior();
  std::vector<int> stages;
  for (int s = kFirstLimbStage; s <= kLastLimbStage; ++s) {
    const bool jumped = motion.MeanDistance(markers, tracker.motion_markers(s)) > kJumpScales * motion.scale_m();
    if (tracker.motion_markers(s).empty()) continue;  // a limb without the term (the arms)
    if (jumped || Flagged(quality, s)) stages.push_back(s);
  }
  return stages;
}

double CostWithMotion(Tracker& tracker, const Eigen::VectorXd& q) {
  return tracker.Cost(q) + tracker.MotionCost(MarkersOf(tracker.model(), q));
}

void TryLimbHypotheses(Tracker& tracker, const Eigen::VectorXd& previous, const Eigen::VectorXd& before,
                       FrameEstimate* est) {
  if (!tracker.options().limb_hypotheses || tracker.num_stages() != kNumPartitions) return;
  if (before.size() != previous.size()) return;
  const std::vector<int> suspect = SuspectLimbStages(tracker, est->q);
  if (suspect.empty()) return;
  const auto t0 = std::chrono::steady_clock::now();
  const BodyModel& model = tracker.model();
  double best = CostWithMotion(tracker, est->q);
  const double max_cost = kMaxCostRatio * tracker.Cost(est->q);
  est->evaluations += 2;
  for (size_t k = 0; k < kStartFactors.size(); ++k) {
    // The suspect limbs where their own velocity takes them (or kept still).
    Eigen::VectorXd start = est->q;
    for (int s : suspect) {
      for (int i : model.partitions()[model.PartitionIndex(kStageNames[s])].params) {
        start[i] = previous[i] + kStartFactors[k] * (previous[i] - before[i]);
      }
    }
    model.ClampToLimits(&start);
    Eigen::VectorXd q = SearchLimbsFrom(tracker, start, suspect, HypothesisStream(est->frame, k), &est->evaluations);
    const double c = CostWithMotion(tracker, q);
    ++est->evaluations;
    if (c < best && tracker.Cost(q) <= max_cost) {
      best = c;
      est->q = std::move(q);
      est->fitness = tracker.Cost(est->q);
      est->limb_hypothesis_won = true;
    }
  }
  est->limb_hypotheses = static_cast<int>(suspect.size());
  est->ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace swarmcap
