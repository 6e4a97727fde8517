// Reading and writing camera calibrations.
//
// Every reader returns cameras in swarmcap's convention (camera.h): metres,
// x_cam = R x_world + t, OpenCV pixel coordinates and distortion. The world
// frame is the file's own (e.g. Z up for Qualisys). Bad files throw
// InputError naming the file, the line where known (0 otherwise), the field
// and what was expected. Every camera is validated (Camera::IsValid) and
// names must be unique.
//
// Formats:
//  a. swarmcap's cameras.json:
//       {"format": "swarmcap-cameras", "version": 1, "units": "metres",
//        "cameras": [{"name": "cam00", "width": 704, "height": 576,
//                     "K": [9 numbers, row-major], "dist": [k1, k2, p1, p2, k3],
//                     "R": [9 numbers, row-major], "t": [3 numbers, metres]}]}
//     with x_cam = R x_world + t. "units" is optional ("metres" or
//     "meters"). JSON carries no line numbers for fields: errors name the
//     JSON path, e.g. field 'cameras[2].K' (syntax errors do name the line).
//  b. EasyMocap's OpenCV FileStorage YAML pair intri.yml + extri.yml:
//       intri: names (a '-' block list or a [ "a", "b" ] flow list),
//              K_<name> (3x3 !!opencv-matrix), dist_<name> (4 or 5 values,
//              any shape; more only when the extra ones are 0);
//       extri: R_<name> (3x1 Rodrigues vector, world->camera), Rot_<name>
//              (3x3), T_<name> (3x1, metres).
//     R_ is used when present (Rot_ must then agree with it to 1e-4), else
//     Rot_ (orthonormal to 1e-4, then projected onto the nearest rotation).
//     The files store no image size; it is taken, in this order, from
//     W_<name> and H_<name> scalars, an image_size_<name> or a global
//     image_size ([w, h], a flow list or a 2-element matrix) in intri.yml,
//     else estimated as round(2 cx) x round(2 cy) (which may be one pixel
//     off the real size).
//  c. Pose2Sim / anipose TOML: one table per camera (in file order), e.g.
//       [cam_1]
//       name = "cam_1"              (optional; the table's key otherwise)
//       size = [ 1920.0, 1080.0]    (width, height)
//       matrix = [ [ fx, 0, cx], [ 0, fy, cy], [ 0, 0, 1]]
//       distortions = [ k1, k2, p1, p2]   (or 5 with k3)
//       rotation = [ rx, ry, rz]    (Rodrigues, world->camera)
//       translation = [ tx, ty, tz] (metres)
//       fisheye = false             (true is rejected: not supported)
//     A [metadata] table is skipped, as are top-level non-table keys.
//  d. Qualisys QCA (XML, *.qca.txt) as exported by QTM and used by Pose2Sim:
//     per <camera serial="..."> a <fov_video left top right bottom> (image
//     size right - left + 1 by bottom - top + 1), an <intrinsic> in sensor
//     units of 1/64 pixel (fx = focalLengthU / 64, cx = centerPointU / 64 -
//     left, likewise V; skew / 64), OpenCV-style distortion coefficients
//     (k1..k3 = radialDistortion1..3, p1, p2 = tangentalDistortion1, 2) and
//     a <transform> with the camera centre x, y, z in millimetres and
//     r11..r33. The rows of r (as read, r11 r12 r13 first) are the axes of
//     the QTM camera frame in the world; that frame looks along its -z axis
//     with y up in the image, so
//        R = diag(1, -1, -1) r,   t = -R c,   c = (x, y, z) / 1000.
//     (This is Pose2Sim's conversion: transpose, invert, rotate by pi about
//     x. Checked on the 4-camera Pose2Sim demo: the optical axes meet within
//     ~0.1 m, 3.3-3.8 m in front of every camera, and image rows come out
//     upright.) Cameras with viewrotation != 0 are rejected (unsupported).
//
// Written files are always format a.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "swarmcap/camera/rig.h"

namespace swarmcap {

enum class CalibrationFormat { kSwarmcapJson, kEasyMocapYaml, kPose2SimToml, kQualisysQca };
const char* CalibrationFormatName(CalibrationFormat format);

// Reads any of the formats above. `path` may be:
//  - a file: *.json (a), an EasyMocap YAML whose name contains "intri" or
//    "extri" (b: intri.yml, foo_intri.yaml, ...; the partner is the same
//    name with intri <-> extri, beside it), *.toml (c), *.qca, *.qca.txt,
//    *.xml (d), or any other name whose content starts like one of them
//    ('{', '[' or a TOML key, '<');
//  - a folder holding exactly one calibration: cameras.json, an intri/extri
//    pair, one *.toml or one *.qca(.txt). Several candidates are an error
//    that lists them (name the file instead).
// `format` (optional) receives the format that was read. No unit or scale
// check; ReadCalibrationChecked below adds them.
Rig ReadCalibration(const std::string& path, CalibrationFormat* format = nullptr);

struct CalibrationReadOptions {
  // Unit of the camera positions / translations in the file: "" = the
  // format's own (metres for a, b, c; millimetres for d), where a TOML or
  // YAML (b, c: anipose and EasyMocap write the unit of the calibration
  // board, often mm) whose scene is implausible in metres but plausible in
  // millimetres is read as millimetres, and one plausible in neither is
  // refused (InputError, field 'units', naming --calibration-units).
  // "m" or "mm" forces the unit (the command line's --calibration-units).
  std::string units;
  // The EasyMocap pair by explicit names (both or neither; --intri/--extri);
  // then the path given to ReadCalibrationChecked may be empty.
  std::string intri_path, extri_path;
  bool IsValid(std::string* error) const;
};

struct CalibrationReport {
  CalibrationFormat format = CalibrationFormat::kSwarmcapJson;
  std::string file;          // what was read (the intri file for a pair)
  double metres_per_unit = 1.0;
  std::string units_source;  // "format", "flag", "guessed: ..."
  double scale_m = 0.0;      // median camera-to-volume (or camera-to-camera) distance, metres
  bool has_volume = false;   // the optical axes meet (see calibration_check.h)
  Eigen::Vector3d volume_center_m = Eigen::Vector3d::Zero();
  // Suspicious but readable: an implausible scale in a format whose unit is
  // fixed, cameras that cannot see the volume.
  std::vector<std::string> warnings;
};

// ReadCalibration with options.units applied and the scene checked
// (calibration_check.h): the scale decides the unit as documented above,
// and every camera that cannot see the capture volume gets a warning.
// Throws UsageError for invalid options.
Rig ReadCalibrationChecked(const std::string& path, const CalibrationReadOptions& options,
                           CalibrationReport* report = nullptr);

// Format a. `file` is only used in error messages.
Rig ReadCamerasJson(const std::string& path);
Rig ParseCamerasJson(const std::string& text, const std::string& file);

// Format b.
Rig ReadEasyMocapCalibration(const std::string& intri_path, const std::string& extri_path);
Rig ParseEasyMocapCalibration(const std::string& intri_text, const std::string& intri_file,
                              const std::string& extri_text, const std::string& extri_file);

// Format c.
Rig ReadPose2SimToml(const std::string& path);
Rig ParsePose2SimToml(const std::string& text, const std::string& file);

// Format d.
Rig ReadQualisysQca(const std::string& path);
Rig ParseQualisysQca(const std::string& text, const std::string& file);

// Format a, pretty-printed, every number written so that it reads back
// bit-identical. Throws InputError (field 'cameras[i].F') when a camera is
// invalid or names repeat.
std::string CamerasJsonToString(const Rig& rig);
// Writes CamerasJsonToString(rig) atomically (WriteFileAtomically).
void WriteCamerasJson(const Rig& rig, const std::string& path);

// Rodrigues vector (axis * angle, radians) <-> rotation matrix, as
// cv::Rodrigues.
Eigen::Matrix3d RodriguesToMatrix(const Eigen::Vector3d& rvec);
Eigen::Vector3d MatrixToRodrigues(const Eigen::Matrix3d& rotation);

}  // namespace swarmcap
