// Least-squares fit of the 45-parameter body model to 3D marker positions:
// the oracle floor of `swarmcap fit` and, later, the gradient refinement.
//
// Levenberg-Marquardt on the 57 residuals (19 markers x 3, metres) with the
// analytic Jacobian of body/kinematics.h, written here rather than with
// Ceres: the problem is tiny and dense (57 x 45), the Jacobian already
// exists in closed form, a 45 x 45 Cholesky solve costs microseconds, and
// the core keeps no heavy dependency. A weak prior pulls every parameter
// towards its starting value, so that directions the markers do not observe
// (the twist of a wrist about the hand marker, say) stay put instead of
// drifting.
#pragma once

#include <string>

#include <Eigen/Core>

#include "swarmcap/body/body_model.h"

namespace swarmcap {

struct MarkerFitOptions {
  int max_iterations = 100;         // >= 1
  double initial_lambda = 1e-3;     // LM damping, relative to diag(J^T J); > 0
  double function_tolerance = 1e-12;  // stop when the cost falls by less (relative); >= 0
  double prior_weight = 1e-3;       // metres of residual per radian (or metre) away from the start; >= 0
  bool IsValid(std::string* error) const;
};

struct MarkerFitSummary {
  int iterations = 0;
  int markers_used = 0;
  double initial_rms_m = 0.0;  // marker residual only
  double final_rms_m = 0.0;
  bool converged = false;
  std::string message;
};

// Fits q (in: the starting pose, out: the fit) to `target` (3 x model.num_markers(),
// metres; a column with a non-finite value is ignored). `data` is the
// caller's workspace and holds the fitted pose's kinematics on return.
MarkerFitSummary FitPoseToMarkers(const BodyModel& model, const Eigen::Matrix3Xd& target,
                                  const MarkerFitOptions& options, Eigen::VectorXd* q,
                                  BodyData* data);

// A starting pose with no previous frame: the rest pose moved and turned so
// that its torso markers (pelvis, neck, shoulders, hips; for a subject's
// markers those on the pelvis) best match the target's (Kabsch), every
// joint at rest.
Eigen::VectorXd InitialPoseFromMarkers(const BodyModel& model, const Eigen::Matrix3Xd& target);

}  // namespace swarmcap
