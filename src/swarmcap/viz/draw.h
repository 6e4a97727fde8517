// Pictures of a tracking result, like the paper's Figs 1 and 2, drawn with
// OpenCV (imgproc): per camera view the 2-D detections and the projections
// of the truth and the estimated skeleton, and a 3-D view of both skeletons
// from an oblique virtual camera above a ground grid.
//
// A skeleton is the 19 markers of body/markers.h (a 3 x kNumMarkers matrix,
// world metres, an absent marker a NaN column) joined by kSkeletonBones.
// Skeletons are projected through the view's full camera model, distortion
// included, because detections are distorted pixels as the camera saw them.
//
// Drawing order (so that nothing hides the truth): background, detections
// (hollow circles) or the ground grid (3-D), estimate (thick lines and joint
// dots), truth (thin lines on top, joint dots drawn without anti-aliasing, so
// the pixel at a projected truth marker is exactly the truth colour), legend
// (top-left corner).
#pragma once

#include <array>
#include <limits>
#include <string>
#include <utility>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "swarmcap/body/markers.h"
#include "swarmcap/camera/camera.h"

namespace swarmcap::viz {

// The stick figure is kSkeletonBones of body/markers.h.

// Colours are OpenCV BGR.
struct DrawStyle {
  // Camera views (the paper's Fig. 1: truth white, estimate red).
  cv::Scalar view_background{48, 48, 48};
  cv::Scalar view_truth{255, 255, 255};
  cv::Scalar view_estimate{0, 0, 255};
  cv::Scalar view_detection{0, 220, 0};
  cv::Scalar view_text{255, 255, 255};
  // The 3-D view (the paper's Fig. 2: truth black, estimate red).
  cv::Scalar scene_background{255, 255, 255};
  cv::Scalar scene_truth{0, 0, 0};
  cv::Scalar scene_estimate{0, 0, 255};
  cv::Scalar scene_grid{200, 200, 200};
  cv::Scalar scene_text{0, 0, 0};

  int truth_thickness_px = 1;     // >= 1
  int estimate_thickness_px = 3;  // >= 1
  int joint_radius_px = 2;        // >= 0 (0: no joint dots)
  int detection_radius_px = 4;    // >= 1, hollow circle
  double font_scale = 0.5;        // > 0

  bool IsValid(std::string* error) const;
};

// The caption of a picture: "frame F  view V (NAME)" and the error line.
struct Caption {
  int frame = 0;
  int view = -1;              // -1: not a camera view (the 3-D view)
  std::string view_name;      // the camera's name
  double mean_error_mm = std::numeric_limits<double>::quiet_NaN();  // NaN: "E = n/a"
};

// One camera view: camera.width x camera.height, 8-bit BGR. Either skeleton
// may be null (not drawn, left out of the legend). Bones with an absent or
// non-projecting (behind the camera) end are skipped; OpenCV clips the rest
// to the image.
cv::Mat DrawCameraView(const Camera& camera, const Eigen::Matrix2Xd& detections,
                       const Eigen::Matrix3Xd* truth, const Eigen::Matrix3Xd* estimate,
                       const Caption& caption, const DrawStyle& style = {});

// The oblique virtual camera of the 3-D view: a pinhole (no distortion)
// looking at `target` from the direction given by azimuth (about world +Y,
// from +Z towards +X) and elevation (above the horizon), at `distance_m`.
struct SceneCamera {
  int width = 640;
  int height = 640;
  double vertical_fov_deg = 45.0;  // (0, 180)
  double azimuth_deg = 35.0;
  double elevation_deg = 20.0;     // (-90, 90)
  double distance_m = 4.2;         // > 0
  double grid_step_m = 0.5;        // > 0
  double grid_half_extent_m = 2.0; // > 0, around the target, on the floor y = 0

  bool IsValid(std::string* error) const;
  // The pinhole camera looking at `target` (world Y up).
  Camera MakeCamera(const Eigen::Vector3d& target) const;
};

// The point the 3-D view looks at: the mean of the present markers of both
// skeletons (either may be null); (0, 1, 0) when none is present.
Eigen::Vector3d SceneTarget(const Eigen::Matrix3Xd* truth, const Eigen::Matrix3Xd* estimate);

// The 3-D view of both skeletons over the floor grid, looking at
// SceneTarget(truth, estimate): scene.width x scene.height, 8-bit BGR.
cv::Mat DrawScene(const Eigen::Matrix3Xd* truth, const Eigen::Matrix3Xd* estimate,
                  const Caption& caption, const SceneCamera& scene = {}, const DrawStyle& style = {});

// Projects the present markers through `camera` (distortion included):
// column m is NaN when marker m is absent or behind the camera.
Eigen::Matrix2Xd ProjectSkeleton(const Camera& camera, const Eigen::Matrix3Xd& markers);

}  // namespace swarmcap::viz
