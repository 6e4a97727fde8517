// Subject calibration: a body model sized to one person and the offset of
// each of their skin markers in the segment it rides on, from labelled
// frames of a recording (issue 11 part 2; docs/FORMATS.md "subject.json").
//
// The body is the built-in skeleton's 45-parameter model (body_model.h)
// with one length scale per model bone: bone k (k >= 1, from its model
// parent to joint k) is the built-in offset times scale[k]. A marker rides
// on one model joint's frame at a fixed offset. Calibration solves, as one
// sparse robust least-squares problem (Ceres), for the bone scales, every
// marker's offset and the pose of every frame used, so that the model's
// markers meet the recorded ones; weak priors keep the offsets near the
// marker set's starting values and the scales near 1, which fixes the
// directions the data leaves free (a marker's slide along a bone it sits
// on, for example).
//
// Recordings come in the lab's axes: the calibration rotates them into the
// model's (Y up) by a whole-axis rotation found from the markers (head
// above feet), and records it in the subject (`world_from_lab`).
//
// Offsets are stored as the marker sets give them: metres, in the
// body-aligned frame of the standing rest pose (x to the subject's left,
// y up, z forward) from the segment's joint.
#pragma once

#include <array>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "swarmcap/body/body_model.h"
#include "swarmcap/body/marker_set.h"
#include "swarmcap/body/skeleton.h"
#include "swarmcap/io/c3d.h"

namespace swarmcap {

inline constexpr const char* kSubjectFormat = "swarmcap-subject";
inline constexpr int kSubjectVersion = 1;

struct SubjectCalibrationOptions {
  // The frames to calibrate from, in the file's own frame numbers, end
  // exclusive; frame_begin < 0: the file's first frame; frame_end < 0: the
  // first 2 s from frame_begin.
  int frame_begin = -1;
  int frame_end = -1;
  int max_frames = 60;            // at most this many frames, evenly spaced, go into the solve
  double offset_prior_m = 0.05;   // sd of a marker's offset about its starting value
  double scale_prior = 0.25;      // sd of a bone scale about 1
  double robust_m = 0.01;         // Huber scale of the marker residuals
  int max_iterations = 200;
  // Extra points (Subject::extra_markers): an unlabelled trajectory recorded
  // in at least this share of the frames used that keeps to one segment
  // within extra_rms_m (RMS); extra_rms_m = 0: none are looked for.
  double extra_rms_m = 0.015;
  double extra_min_share = 0.5;
  bool IsValid(std::string* error) const;
};

struct SubjectMarker {
  std::string label;    // without subject prefix
  int joint = -1;       // the model joint whose frame carries it
  Eigen::Vector3d offset_m = Eigen::Vector3d::Zero();  // body-aligned rest frame, from the joint
  double rms_mm = 0.0;  // RMS distance model - recording over the frames used (0 when imported)
  double max_mm = 0.0;
  int samples = 0;      // frames in which the marker was recorded
};

struct Subject {
  std::string name;       // the recording's subject prefix, else the file stem
  std::string source;     // the recording (or VSK) it came from
  std::string marker_set; // the marker set the labels were matched against
  std::string method;     // "calibrated" (from a recording) or "imported" (a VSK)
  int frame_begin = 0, frame_end = 0;  // the file's frame numbers used, end exclusive
  int frames_used = 0;
  Eigen::Matrix3d world_from_lab = Eigen::Matrix3d::Identity();  // lab axes -> model axes (Y up)
  std::string lab_up_axis = "+y";
  std::array<double, kNumModelJoints> bone_scale{};  // [0] unused (1); |bone_offset| / built-in bone
  // Bone k (k >= 1) from its model parent's joint, metres, in the parent's
  // Euler frame (for the bones from the root, the hips, shoulders and neck,
  // that is the body-aligned rest frame). The bones from the root are free
  // 3-D offsets (where the hip and shoulder centres sit); the others are
  // the built-in bone times bone_scale.
  std::array<Eigen::Vector3d, kNumModelJoints> bone_offset{};
  std::vector<SubjectMarker> markers;
  // Points that ride the subject beside its markers: unlabelled
  // trajectories of the calibration frames that keep to one segment (a
  // second marker set, cluster or medial markers the marker set does not
  // name, a marker the system reconstructs twice). They are never a label:
  // the labeller (label_points.h) models them so that it does not take them
  // for the markers beside them. label = the trajectory's label in the file.
  std::vector<SubjectMarker> extra_markers;
  std::vector<std::string> unmatched_labels;  // labelled trajectories the marker set does not name
  double rms_mm = 0.0;                        // over every marker sample used
  int iterations = 0;
  std::string solver_report;                  // Ceres' brief report

  int FindMarker(const std::string& label) const;
  // Length of bone k (k >= 1) in metres: scale x the built-in bone.
  double BoneLength(int joint) const;
};

// The built-in skeleton with every bone scaled as the subject's (the
// OFFSETs of the source joints from a model joint's parent down to it), in
// metres; its rest pose is the calibrated standing pose.
Skeleton SubjectSkeleton(const Subject& subject);
// The subject's body model (built from SubjectSkeleton, locks at rest).
BodyModel SubjectBodyModel(const Subject& subject);
// The same model carrying the subject's markers instead of the 19
// (BodyModel::WithMarkers; names = the labels, in subject.markers' order):
// its forward kinematics give SubjectMarkerPositions. What `swarmcap fit`
// and `track --subject` track with. Throws InputError (naming the subject)
// for a subject without markers or with more than kMaxMarkers.
BodyModel SubjectMarkerModel(const Subject& subject);

// Chooses the built-in marker set that names the most of the recording's
// labelled trajectories (ties: the first in BuiltinMarkerSetNames()).
MarkerSet BestBuiltinMarkerSet(const C3dData& data);

// Calibrates a subject from a labelled recording. Throws UsageError for
// frames outside the file and InputError when too few labels match the
// marker set (naming the file).
// With `poses`, also the solved pose of every frame used: (the file's frame
// number, q).
Subject CalibrateSubject(const C3dData& data, const MarkerSet& markers, const SubjectCalibrationOptions& options,
                         std::vector<std::pair<int, Eigen::VectorXd>>* poses = nullptr);

// A subject straight from a marker set (e.g. a Vicon VSK): the template's
// offsets, built-in bone lengths.
Subject SubjectFromMarkerSet(const MarkerSet& markers, const std::string& name);

// The model's marker positions (world, metres) for pose q of the subject's
// model: one column per subject marker, in subject.markers' order.
Eigen::Matrix3Xd SubjectMarkerPositions(const Subject& subject, const BodyModel& model, const Eigen::VectorXd& q);

// Fits one frame's pose to recorded marker positions (world, metres; one
// column per subject marker, NaN = not recorded) from the start *q (robust
// least squares, the subject fixed). Returns the RMS residual in mm (NaN
// with no marker recorded). With prior_rad > 0 every pose value is also
// pulled towards its start (sd prior_rad for angles, prior_rad x 1 m for
// the root's position; one sd weighs as a 1 cm marker residual): a tracker's
// prediction, which holds a segment whose markers are missing.
double FitSubjectPose(const Subject& subject, const Eigen::Matrix3Xd& measured, Eigen::VectorXd* q,
                      double prior_rad = 0.0);

std::string SubjectToJson(const Subject& subject);
Subject ParseSubjectJson(const std::string& text, const std::string& file_name);
Subject ReadSubjectJson(const std::string& path);

}  // namespace swarmcap
