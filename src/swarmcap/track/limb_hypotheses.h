// Not in the paper (issue 10 part 5): per frame, the limb motion term
// (limb_motion.h) is set from the last two estimates, and after the frame's
// search explicit alternatives are tried for the limbs the quality record
// (quality.h) flags: the swapped legs that the likelihood cannot see.
//
// The alternative: every suspect limb (left_arm, right_arm, left_leg,
// right_leg that are unsupported, share detections with another limb, or
// jumped away from their predicted markers: a full swap has full support
// and shares nothing, but moves the legs across) is put where its own
// velocity in joint angles takes it (previous + (previous - before)), and
// in a second alternative where it was (previous); from each, the suspect
// limbs' stages are searched (in order, with the motion term) and the
// result refined; the best replaces the frame's estimate when its cost plus
// the motion term of every limb is lower than the estimate's. Two stage
// searches per suspect limb; nothing on a frame without one or without a
// velocity yet.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "swarmcap/track/tracker.h"

namespace swarmcap {

// Sets the tracker's motion term for the current frame from the estimates
// of the last two frames (before empty: no velocity yet, the term is
// cleared). Off when options().motion_prior_weight is 0.
void SetLimbMotionFromHistory(Tracker& tracker, const Eigen::VectorXd& previous, const Eigen::VectorXd& before);

// The limb stages (1-4 of the six) that get an alternative for pose q on
// the tracker's current frame, in stage order: those whose partition
// AssessFrame flags, and those whose markers jumped (lie on average farther
// than 2 motion-term scales from their prediction; only with the term on).
std::vector<int> SuspectLimbStages(Tracker& tracker, const Eigen::VectorXd& q);

// q's cost on the current frame plus the motion term of every limb.
double CostWithMotion(Tracker& tracker, const Eigen::VectorXd& q);

// The alternative above, on the tracker's current frame, when
// options().limb_hypotheses is set and the search is staged; updates *est
// (q, fitness, evaluations, limb_hypotheses) when it wins. previous and
// before: the estimates of the last two frames (before empty: nothing).
void TryLimbHypotheses(Tracker& tracker, const Eigen::VectorXd& previous, const Eigen::VectorXd& before,
                       FrameEstimate* est);

}  // namespace swarmcap
