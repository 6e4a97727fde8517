// The up axis of a recording or of a rig, and the whole-axis rotation that
// takes it to the body model's +Y.
//
// A recording's up axis is where its head markers sit above its leg markers
// (the direction of mean head - mean legs, summed over frames, its dominant
// axis with its sign); a rig's (synth/marker_synth.h) is where its cameras'
// image "up" points. Both are whole axes (+x, -x, +y, ..., -z): labs and calibration tools use those.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace swarmcap {

struct UpAxis {
  int axis = 1;           // 0 x, 1 y, 2 z
  bool negative = false;  // -axis is up
  bool found = false;     // false: nothing decided it, +y assumed
  std::string Name() const { return std::string(negative ? "-" : "+") + "xyz"[axis]; }
  // A proper whole-axis rotation taking this axis to +Y (columns: where the
  // lab's x, y, z go): identity for +y; +z up: (x, y, z) -> (x, z, -y).
  Eigen::Matrix3d YUpFromLab() const;
};

// The axis named "+x", "-x", "+y", "-y", "+z" or "-z" (found = true);
// false, and *out untouched, for any other text.
bool ParseUpAxis(const std::string& name, UpAxis* out);

// The dominant axis of `up` with its sign; +y (found = false) for a zero or
// non-finite vector.
UpAxis DominantAxis(const Eigen::Vector3d& up);

// One frame's head-above-legs vector: the mean of the markers on the head
// (model joint kNeckJoint) minus the mean of those on the legs (knee and
// ankle joints). `joints[i]` is the model joint of column i of `x`
// (-1 = none); non-finite columns are skipped. Zero when the frame lacks
// head or leg markers. Sum it over frames and give it to DominantAxis.
Eigen::Vector3d HeadAboveLegs(const Eigen::Matrix3Xd& x, const std::vector<int>& joints);

}  // namespace swarmcap
