// Optional per-parameter box limits of the 45-parameter body model.
//
// The default is no limit (every bound infinite). The anatomical preset
// (AnatomicalLimits) is deliberately generous; it exists mainly to make the
// knees and elbows bend one way and to keep every joint's twist (the middle
// Euler angle, see body_model.h) away from the +-90 degree gimbal lock. In
// degrees, per model joint (flex = the non-twist axis that moves the child
// joint most along the subject's forward direction; side = the other
// non-twist axis; twist = the middle axis, about the bone):
//
//   joint       flex            side         twist
//   shoulder    +-180           +-180        +-85
//   elbow       [-10, 160]      +-45         +-85   flexion moves the wrist forward
//   wrist       +-90            +-90         +-85
//   hip         +-130           +-130        +-85
//   knee        [-10, 160]      +-30         +-60   flexion moves the ankle backward
//   ankle       +-70            +-70         +-60
//   neck        +-90            +-90         +-85
//   root        unbounded (translation and rotation)
//
// "Forward" is the horizontal direction from the ankles to the toes in the
// model's rest pose (+Z when that is degenerate); the sign of each
// flexion parameter is found from the rest pose, so the table holds for
// any source skeleton's axis conventions.
//
// JSON file (ReadJointLimits):
//   {
//     "preset": "none" | "anatomical",   // optional: replaces the base limits
//     "units": "deg" | "rad",            // optional, default "rad"
//     "limits": {"l_knee_rx": [-0.1, 2.6], "neck_q1": [null, 0.5], ...}
//   }
// A limit key is a parameter name (BodyModel::param_names(), which depend
// on each joint's axis order) or JOINT_qK with K = 0, 1, 2 the Euler factor
// (root_q0..root_q5 for the root's six). null leaves that side unbounded.
// "units" applies to rotations; root translation bounds are in metres.
#pragma once

#include <limits>
#include <string>

#include <Eigen/Core>

namespace swarmcap {

inline constexpr int kNumBodyParams = 45;

class BodyModel;

struct JointLimits {
  using Vector = Eigen::Matrix<double, kNumBodyParams, 1>;
  // Radians (metres for root translation). -inf / +inf = unbounded.
  Vector lower = Vector::Constant(-std::numeric_limits<double>::infinity());
  Vector upper = Vector::Constant(std::numeric_limits<double>::infinity());

  // True when no bound is finite.
  bool IsUnbounded() const;
  // lower <= q <= upper for every parameter (q of length kNumBodyParams).
  bool Contains(const Eigen::Ref<const Eigen::VectorXd>& q) const;
  // Clamps every parameter into [lower, upper].
  void Clamp(Eigen::Ref<Eigen::VectorXd> q) const;
};

// The anatomical preset (table above) for a model.
JointLimits AnatomicalLimits(const BodyModel& model);

// `base` with the file's limits applied (see the format above). Throws
// InputError naming file, line and key on a bad file.
JointLimits ReadJointLimits(const std::string& path, const BodyModel& model,
                            const JointLimits& base);

}  // namespace swarmcap
