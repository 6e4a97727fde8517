// Helpers shared by the calibration readers (not part of the public API).
#pragma once

#include <functional>
#include <string>

#include "swarmcap/camera/rig.h"

namespace swarmcap::internal {

// Validates every camera and the uniqueness of names. On failure throws
// InputError(file, line_of(i), field_of(i, camera_field), ...) where
// camera_field is Camera::IsValid's field ("K", "R", ...) or "name".
void ValidateRig(const Rig& rig, const std::string& file,
                 const std::function<std::string(int, const std::string&)>& field_of,
                 const std::function<int(int)>& line_of);

// The nearest rotation (SVD) to a nearly orthonormal matrix.
Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& m);

}  // namespace swarmcap::internal
