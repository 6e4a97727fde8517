// A rig is a set of calibrated cameras. Synthetic rigs follow PEAR's
// 16-view ring at 704x576.
//
// Geometry of Pear16Rig (world Y up, metres, right-handed):
//  - num_cameras (16) cameras on a horizontal ring of radius radius_m (4.5 m)
//    around volume_center (default (0, 1, 0): the middle of a 2 m tall
//    capture volume standing on the floor y = 0).
//  - Camera k sits at ring angle theta_k = first_angle_deg + k * 360 / N
//    degrees (k * 22.5 degrees for 16), measured in the XZ plane from +X
//    towards +Z:  C_k = volume_center + (radius cos theta_k, 0, radius sin theta_k),
//    with its height replaced: C_k.y = camera_height_m (2.0 m).
//  - Every camera looks at volume_center, so the default rig tilts down by
//    atan((2.0 - 1.0) / 4.5) = 12.5 degrees, without roll (image rows are
//    horizontal, image down is world down).
//  - Intrinsics: width_px x height_px (704 x 576), square pixels, principal
//    point at the image centre (width/2, height/2), focal length from the
//    horizontal field of view: f = (width/2) / tan(hfov/2); the default
//    hfov of 60 degrees gives f = 609.68 px and a vertical fov of 50.6 deg.
//  - Distortion `dist` (default none), the same for every camera.
//  - Camera names "cam00" ... "cam15": the view id survives SelectViews.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "swarmcap/camera/camera.h"

namespace swarmcap {

struct Rig {
  std::vector<Camera> cameras;

  int num_cameras() const { return static_cast<int>(cameras.size()); }
  // -1 when absent.
  int FindCamera(const std::string& name) const;
  // Every camera valid (Camera::IsValid) and names unique; *error names the
  // camera.
  bool IsValid(std::string* error) const;
};

struct RigPreset {
  int num_cameras = 16;
  int width_px = 704;
  int height_px = 576;
  double horizontal_fov_deg = 60.0;  // (0, 180)
  double radius_m = 4.5;             // > 0, horizontal distance to volume_center
  double camera_height_m = 2.0;      // world Y of every camera centre
  Eigen::Vector3d volume_center = Eigen::Vector3d(0.0, 1.0, 0.0);  // the look-at point
  double first_angle_deg = 0.0;      // ring angle of camera 0
  Distortion dist = Distortion::Zero();

  // Rejects values outside the ranges above (and non-finite ones), and a
  // camera straight above or below the centre (radius 0 is not allowed).
  bool IsValid(std::string* error) const;
};

// The ring rig described at the top of this file. Throws UsageError when
// the preset is invalid.
Rig Pear16Rig(const RigPreset& options = RigPreset());

// The cameras at the given indices, in the given order. Throws
// InputError(field "views") on an out-of-range or repeated index.
Rig SelectViews(const Rig& rig, const std::vector<int>& views);

// Parses a view list such as "0,4,8,12" (spaces allowed, ranges "0-3"
// expand to 0,1,2,3). Throws UsageError on garbage, negative numbers, an
// empty list or repeated views.
std::vector<int> ParseViewList(std::string_view text);

// Places the ring of `options` around a point cloud (e.g. a subject's
// markers over a whole trajectory, 3 x N, metres):
//  - volume_center = (mean x, (min y + max y) / 2, mean z) of the points,
//  - camera_height_m = (min y + max y) / 2 (the cameras look horizontally),
//  - radius_m = a radius for which every point lies in front of every
//    camera and projects inside every image at least margin_px from the
//    border, found by growing the radius geometrically (x1.25) from the
//    points' largest horizontal distance to the centre until all points fit,
//    then bisecting down to within 1 mm of the smallest such radius.
// The preset's radius_m, camera_height_m and volume_center are ignored; the
// rest (count, size, fov, angles, distortion) is used. Throws InputError
// (field "points") for an empty or non-finite cloud, InputError (field
// "margin_px") for a margin < 0 or >= half the smaller image side, and
// UsageError for an invalid preset.
Rig FitRigToPoints(const RigPreset& options, const Eigen::Matrix3Xd& points_world,
                   double margin_px);

// As FitRigToPoints, returning the fitted preset (Pear16Rig(preset) gives
// the same rig).
RigPreset FitRigPresetToPoints(const RigPreset& options, const Eigen::Matrix3Xd& points_world,
                               double margin_px);

}  // namespace swarmcap
