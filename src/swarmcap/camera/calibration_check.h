// Sanity of a calibration read from a file: the scene's scale (camera
// distances to each other and to the capture volume), its length unit, and
// whether every camera sees the volume.
//
// The capture volume is not stored in calibration files; its centre is
// estimated as the point nearest (least squares) to every camera's optical
// axis, which for a mocap rig is where the cameras look. With fewer than two
// cameras, or axes that are (nearly) parallel, there is no such point and
// only the camera-to-camera distances are used.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "swarmcap/camera/rig.h"

namespace swarmcap {

struct RigScale {
  int num_cameras = 0;
  // Median distance between two camera centres (0 with one camera), file units.
  double median_camera_distance = 0.0;
  // Whether the optical axes meet near a point (the volume centre).
  bool has_volume = false;
  Eigen::Vector3d volume_center = Eigen::Vector3d::Zero();
  // Median distance from a camera centre to the volume centre (has_volume).
  double median_volume_distance = 0.0;
  // The scale the unit checks use: median_volume_distance when has_volume,
  // else median_camera_distance; 0 when neither is defined (one camera).
  double Scale() const { return has_volume ? median_volume_distance : median_camera_distance; }
};

RigScale MeasureRigScale(const Rig& rig);

// A mocap scene in metres: cameras 0.1 m .. 50 m from the volume (or from
// each other).
inline constexpr double kMinSceneScaleM = 0.1;
inline constexpr double kMaxSceneScaleM = 50.0;
inline bool PlausibleSceneScaleM(double scale_m) {
  return scale_m >= kMinSceneScaleM && scale_m <= kMaxSceneScaleM;
}

// Multiplies every camera's position by `factor` (t = -R c scales with c).
void ScaleRig(Rig* rig, double factor);

// One warning line per camera that cannot see the volume centre: the centre
// is behind it, or projects outside its image. Empty without a volume.
std::vector<std::string> VolumeVisibilityWarnings(const Rig& rig, const RigScale& scale);

}  // namespace swarmcap
