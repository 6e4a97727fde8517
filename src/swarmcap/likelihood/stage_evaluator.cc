#include "swarmcap/likelihood/stage_evaluator.h"

#include "swarmcap/body/kinematics.h"
#include "swarmcap/util/error.h"

namespace swarmcap {
namespace {

constexpr std::array<int, kMaxMarkers> kAllMarkers = [] {
  std::array<int, kMaxMarkers> a{};
  for (int m = 0; m < kMaxMarkers; ++m) a[m] = m;
  return a;
}();

// The cost of the scores, summed in marker order (the same order as
// Likelihood::Cost, so that every path gives the same rounding).
inline double SumCost(const std::vector<double>& scores) {
  const int n = static_cast<int>(scores.size());
  const double* s = scores.data();
  double sum = 0.0;
  for (int m = 0; m < n; ++m) sum += s[m];
  return sum / n;
}

}  // namespace

StageEvaluator::StageEvaluator(const BodyModel& model, const Likelihood& likelihood,
                               const FrameObservations& obs)
    : model_(model), likelihood_(likelihood), obs_(obs), base_(model), work_(model) {
  SWARMCAP_CHECK(model.num_markers() <= kMaxMarkers);
  stage_params_.reserve(kNumBodyParams);
  moved_markers_.reserve(model.num_markers());
  free_markers_.reserve(model.num_markers());
  base_scores_.assign(model.num_markers(), 0.0);
  scores_.assign(model.num_markers(), 0.0);
  all_markers_ = std::span<const int>(kAllMarkers.data(), model.num_markers());
}

void StageEvaluator::SetStage(std::span<const int> params) {
  uint32_t mask = 0;
  uint32_t chain = 0;
  bool root = false;
  in_stage_.fill(false);
  stage_params_.assign(params.begin(), params.end());
  for (const int p : params) {
    SWARMCAP_CHECK_MSG(p >= 0 && p < kNumBodyParams, "SetStage: parameter index out of range");
    const int joint = model_.param_joint(p);
    mask |= model_.subtree_mask(joint);
    if (joint == 0) {
      root = true;
    } else {
      chain |= model_.subtree_mask(joint);
    }
    in_stage_[p] = true;
  }
  moved_joint_mask_ = mask;
  rigid_root_ = root;
  chain_mask_ = chain;
  if (rigid_root_ && has_base_) PrepareRigidRoot(model_, base_, chain_mask_, &rigid_);
  moved_markers_.clear();
  free_markers_.clear();
  for (int m = 0; m < model_.num_markers(); ++m) {
    const uint32_t bit = 1u << model_.marker_joint(m);
    if (mask & bit) moved_markers_.push_back(m);
    if ((rigid_root_ ? chain : mask) & bit) free_markers_.push_back(m);
  }
  work_matches_base_ = false;
}

void StageEvaluator::SetBase(const Eigen::VectorXd& q) {
  SWARMCAP_CHECK(q.size() == kNumBodyParams);
  ForwardKinematics(model_, q, &base_);
  likelihood_.MarkerScores(obs_, base_, all_markers_, base_scores_.data());
  if (rigid_root_) PrepareRigidRoot(model_, base_, chain_mask_, &rigid_);
  work_ = base_;
  scores_ = base_scores_;
  base_q_ = q;
  has_base_ = true;
  work_matches_base_ = true;
}

double StageEvaluator::Evaluate(const Eigen::VectorXd& q) {
  SWARMCAP_CHECK_MSG(has_base_, "StageEvaluator::Evaluate before SetBase");
#ifndef NDEBUG
  for (int p = 0; p < kNumBodyParams; ++p) {
    SWARMCAP_CHECK_MSG(in_stage_[p] || q[p] == base_q_[p],
                       "StageEvaluator::Evaluate: q differs from the base outside the stage");
  }
#endif
  if (!work_matches_base_) {
    work_ = base_;
    scores_ = base_scores_;
    work_matches_base_ = true;
  }
  ++evaluations_;
  if (moved_markers_.empty()) return SumCost(scores_);
  if (rigid_root_) {
    // The root moves everything: FK of the root and the chain, the other
    // markers moved rigidly with the root.
    ForwardKinematicsRigidRoot(model_, q, rigid_, &work_);
  } else {
    // Only the stage's joints (and their descendants) are recomputed; their
    // parents outside the stage still hold the base's kinematics.
    ForwardKinematicsJoints(model_, q, moved_joint_mask_, &work_);
  }
  likelihood_.MarkerScores(obs_, work_, moved_markers_, scores_.data());
  return SumCost(scores_);
}

double StageEvaluator::EvaluateFull(const Eigen::VectorXd& q) {
  SWARMCAP_CHECK(q.size() == kNumBodyParams);
  ForwardKinematics(model_, q, &work_);
  likelihood_.MarkerScores(obs_, work_, all_markers_, scores_.data());
  work_matches_base_ = false;
  ++evaluations_;
  return SumCost(scores_);
}

}  // namespace swarmcap
