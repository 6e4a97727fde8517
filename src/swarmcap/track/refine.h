// Gradient refinement of a pose against one frame's 2D detections: the
// "local refinement stage after optimization" that the paper names as
// future work (section V).
//
// Each marker is associated, in every view, with its nearest detection
// within gate_px of its projection (undistorted pixels); Levenberg-Marquardt
// then minimises the sum over those pairs of a Cauchy kernel of the
// reprojection distance, with the analytic marker Jacobian chained through
// the pinhole projection, and the association is redone after every
// accepted step. A weak prior pulls the parameters towards the starting
// pose, so directions no marker observes stay where the swarm put them.
// It is a local method: it polishes what the swarm found (the swarm's own
// precision is limited by its annealed noise floor, sqrt(0.2) sigma), it
// does not rescue a wrong basin.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "swarmcap/body/body_model.h"
#include "swarmcap/likelihood/likelihood.h"

namespace swarmcap {

struct RefineOptions {
  int max_iterations = 20;      // LM iterations; >= 1
  double gate_px = 20.0;        // association radius; > 0
  double huber_px = 4.0;        // scale of the Cauchy kernel on the reprojection distance (px); > 0
  double prior_weight = 0.5;    // px of residual per radian (or metre) away from the start; >= 0
  int min_views = 2;            // a marker seen (inside the gate) in fewer views is left out
  bool IsValid(std::string* error) const;
};

struct RefineSummary {
  int iterations = 0;
  int pairs = 0;                // (marker, view) pairs used at the end
  double initial_rms_px = 0.0;  // over the pairs, before / after
  double final_rms_px = 0.0;
};

// Refines *q in place; `data` is a workspace for `model` and holds the
// refined pose's kinematics on return.
RefineSummary RefinePose(const BodyModel& model, const FrameObservations& obs,
                         const RefineOptions& options, Eigen::VectorXd* q, BodyData* data);

// One known (marker, view) -> detection association; `detection` in
// undistorted pixels of obs's cameras.
struct RefinePair {
  int marker = 0, view = 0;
  Eigen::Vector2d detection = Eigen::Vector2d::Zero();
};

// The same Levenberg-Marquardt on a fixed association (no gate, no
// re-association; options.gate_px and min_views are unused): the fit of
// `fit --from-detections` to labelled detections. obs supplies the
// cameras only.
RefineSummary RefinePoseToPairs(const BodyModel& model, const FrameObservations& obs, const RefineOptions& options,
                                const std::vector<RefinePair>& pairs, Eigen::VectorXd* q, BodyData* data);

}  // namespace swarmcap
