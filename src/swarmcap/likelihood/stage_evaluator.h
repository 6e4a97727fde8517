// Stage-local evaluation of poses: the per-thread workspace an optimizer
// uses to score candidate poses during one stage of the partitioned search.
//
// SetBase(q) runs a full forward pass of the stage's starting pose and
// caches every marker's score. Evaluate(q) then assumes q differs from the
// base only in the stage's parameters: it copies the base kinematics,
// recomputes only the joints those parameters move (partial FK) and the
// scores of only the markers they move; the other markers' scores come from
// the cache. Without the root in the stage the result equals a full
// evaluation exactly (a test checks; with it, see below):
// the partial FK repeats the full pass's arithmetic for the moved joints,
// and the model's scores are always summed in marker order.
//
// In fact nothing is copied per evaluation: the workspace keeps the base
// pose's kinematics for every joint outside the stage, and each Evaluate
// overwrites only the stage's joints and markers. Evaluate allocates
// nothing. A stage that includes the root (stage 1, and the root
// refinement of stages 2-6: root's 6 + a partition's 9) moves every
// marker, but a root change is a rigid motion: Evaluate then runs FK only
// for the root and the partition's chain and moves the other markers with
// the root from their base positions in the root's frame
// (ForwardKinematicsRigidRoot). Those scores equal a full evaluation's up
// to rounding (markers within ~1e-16 m), not bit for bit; a stage without
// the root stays exact. Evaluate leaves last_data().joint_axes (for
// Jacobians) at the base's, and with the root the frames of joints off the
// chain too.
//
// One StageEvaluator per thread (it holds the workspace); the model, the
// likelihood and the observations are shared read-only.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "swarmcap/body/body_model.h"
#include "swarmcap/body/kinematics.h"
#include "swarmcap/likelihood/likelihood.h"

namespace swarmcap {

class StageEvaluator {
 public:
  StageEvaluator(const BodyModel& model, const Likelihood& likelihood, const FrameObservations& obs);

  // The parameters the next evaluations may change (indices into q). The
  // markers they move are derived from the model.
  void SetStage(std::span<const int> params);
  // Full FK of q and every marker's score. Not counted in evaluations().
  void SetBase(const Eigen::VectorXd& q);
  // Cost (1/M) sum_m s_m of q (differs from the base only in the stage's
  // parameters; checked in debug builds). Needs SetStage and SetBase first.
  double Evaluate(const Eigen::VectorXd& q);
  // Cost of q by a full evaluation (no cache), for checks and for callers
  // that change everything.
  double EvaluateFull(const Eigen::VectorXd& q);

  const std::vector<int>& moved_markers() const { return moved_markers_; }
  // The markers Evaluate moves other than rigidly with the root: the
  // chain's with the root in the stage, else every moved marker. The rest
  // keep their base positions or move with the root (PointPriorStage).
  const std::vector<int>& free_markers() const { return free_markers_; }
  long evaluations() const { return evaluations_; }
  const BodyData& last_data() const { return work_; }
  // Per-marker scores of the last Evaluate / EvaluateFull (SetBase: the base's).
  // (model.num_markers() entries.)
  const std::vector<double>& last_scores() const { return scores_; }

 private:
  const BodyModel& model_;
  const Likelihood& likelihood_;
  const FrameObservations& obs_;
  std::vector<int> stage_params_;
  std::vector<int> moved_markers_;
  std::vector<int> free_markers_;
  std::span<const int> all_markers_;  // 0 .. model.num_markers() - 1
  BodyData base_;
  BodyData work_;
  std::vector<double> base_scores_;  // model.num_markers() each, sized once
  std::vector<double> scores_;
  long evaluations_ = 0;
  uint32_t moved_joint_mask_ = 0;
  // A stage with root parameters: its chain (the other parameters' joints
  // and descendants) by FK, the rest moved rigidly with the root.
  bool rigid_root_ = false;
  uint32_t chain_mask_ = 0;
  RigidRoot rigid_;
  bool has_base_ = false;
  // False when work_/scores_ may differ from the base outside the stage
  // (after EvaluateFull or SetStage): the next Evaluate restores them.
  bool work_matches_base_ = false;
  // For the debug-build check that Evaluate's q differs from the base only
  // in the stage's parameters (kept in every build: one layout for all).
  Eigen::VectorXd base_q_;
  std::array<bool, kNumBodyParams> in_stage_{};
};

}  // namespace swarmcap
