// Marker sets: for each marker label, the body segment it rides on and a
// starting offset from that segment's joint (docs/FORMATS.md "Marker sets").
//
// Segments are named after the model joint whose rotation carries them
// (ModelJointName: "pelvis" = the root, which also carries the trunk of the
// 45-DOF model, "l_shoulder" = the left upper arm, "l_elbow" = the forearm,
// "l_wrist" = the hand, "l_hip" = the thigh, "l_knee" = the shank,
// "l_ankle" = the foot, "neck" = the head, ...). Offsets are in metres in a
// body-aligned frame at the standing rest pose (arms down): x to the
// subject's left, y up, z forward. The built-in offsets are rough values
// for an adult of about 1.75 m: a subject calibration refines them.
//
// A set read from a Vicon VSK keeps the VSK's segment names in
// `source_segment` and its offsets (the VSK's segment frame, which for
// Vicon's templates is also x left, y up, z forward).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

namespace swarmcap {

struct MarkerSetEntry {
  std::string label;           // as in the recording, without subject prefix
  std::string segment;         // a model joint name (see above); empty if none maps
  std::string source_segment;  // the segment name of the source (VSK), else empty
  Eigen::Vector3d offset_m = Eigen::Vector3d::Zero();
};

struct MarkerSet {
  std::string name;
  std::string source;  // "builtin", a file path
  std::vector<MarkerSetEntry> markers;

  // Index of a label (exact; a subject prefix is stripped first), -1 when absent.
  int Find(std::string_view label) const;
};

// "virtual19", "plug-in-gait", "cmu41", "squat53".
std::vector<std::string> BuiltinMarkerSetNames();
// Throws UsageError for an unknown name (listing the known ones).
MarkerSet BuiltinMarkerSet(std::string_view name);

// The built-in marker set that names the most of `labels` (a subject prefix
// is stripped; ties: the first in BuiltinMarkerSetNames()).
MarkerSet BestBuiltinMarkerSet(const std::vector<std::string>& labels);

// JSON (docs/FORMATS.md):
//   { "format": "swarmcap-markerset", "version": 1, "name": "...", "units": "metres",
//     "markers": [ { "label": "LFHD", "segment": "neck", "offset": [x, y, z] } ] }
// Reading throws InputError (file, field) for bad JSON, a segment that is
// not a model joint, a repeated label.
MarkerSet ReadMarkerSetJson(const std::string& path);
MarkerSet ParseMarkerSetJson(const std::string& text, const std::string& file_name);
std::string MarkerSetToJson(const MarkerSet& set);

// The model segment of a Vicon segment name ("LeftUpLeg" -> "l_hip",
// "Spine1" -> "pelvis", "Head" -> "neck", ...); empty when unknown.
std::string ModelSegmentOfViconSegment(std::string_view vicon_segment);

}  // namespace swarmcap
