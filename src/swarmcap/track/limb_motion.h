// Not in the paper (issue 10 part 5): a weak motion term for the limb
// stages, against the legs (and arms) that swap.
//
// A leg's stage can settle on the other leg's detections with full support
// (legs crossing in a run, at 12 fps): every model marker is then explained
// by a detection and every triangulated point by a marker, so neither the
// likelihood nor the point prior tells the swap from the right pose. What
// does tell them apart is the motion: the right pose continues each limb's
// own velocity, the swapped one jumps onto the other limb's path. So each
// frame's limb stages (left_arm, right_arm, left_leg, right_leg) add, for
// the markers their own parameters move,
//   weight * (1/M) sum_m log(1 + |x_m - p_m|^2 / scale^2)
// (M the model's marker count, the likelihood's normalisation, so weight 1
// makes a marker far off its prediction cost about what an unmatched
// marker costs), where p_m = x_m(f-1) + factor (x_m(f-1) - x_m(f-2)) is
// the marker's constant-velocity prediction from the last two estimates:
// a per-marker, hence per-limb, velocity, unlike the search centre's
// velocity in joint angles. Cauchy, so a limb that truly accelerates pays
// little more than one that drifts. The torso and head stages, the final
// cost of a frame (FrameEstimate::fitness), the refinement and the
// recovery's reference never see it. docs/LIKELIHOOD.md, "The motion term".
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "swarmcap/body/body_model.h"

namespace swarmcap {

// The markers of partition `partition` that its own parameters move: its
// markers but the one at the origin of its first joint (which rides on the
// torso). Only the legs have the term: empty for the torso, the arms, the
// head and a name the model lacks (on the arms it cost precision on clean
// takes, the wave and the accad run, for no gain; docs/LIKELIHOOD.md).
std::vector<int> LimbMotionMarkers(const BodyModel& model, const std::string& partition);

// previous + factor (previous - before), marker by marker (same shapes).
Eigen::Matrix3Xd PredictMarkers(const Eigen::Matrix3Xd& previous, const Eigen::Matrix3Xd& before, double factor);

class LimbMotionPrior {
 public:
  // Predicted markers (3 x M, world, metres), the kernel scale (> 0) and
  // the weight (<= 0: off).
  void Set(const Eigen::Matrix3Xd& predicted, double scale_m, double weight);
  void Clear() { weight_ = 0.0; }
  bool active() const { return weight_ > 0.0; }
  // The term for the markers `limb` of `markers` (3 x M); 0 when off.
  double Cost(const Eigen::Ref<const Eigen::Matrix3Xd>& markers, const std::vector<int>& limb) const;
  // The mean distance (m) of the markers `limb` of `markers` from their
  // prediction; 0 when off or `limb` is empty.
  double MeanDistance(const Eigen::Ref<const Eigen::Matrix3Xd>& markers, const std::vector<int>& limb) const;
  double scale_m() const { return inv_scale2_ > 0.0 ? 1.0 / std::sqrt(inv_scale2_) : 0.0; }

 private:
  Eigen::Matrix3Xd predicted_;
  double inv_scale2_ = 0.0;
  double weight_ = 0.0;
};

}  // namespace swarmcap
