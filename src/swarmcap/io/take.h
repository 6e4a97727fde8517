// A take: one folder holding everything a tracker needs, documented in
// docs/FORMATS.md.
//
//   take.json       format, version, fps, frame count, views, units, source,
//                   synthesis settings and seed (for a synthetic take)
//   cameras.json    the calibration (camera/calibration_io.h)
//   detections.csv  frame,view,u,v  (pixels, unlabelled)
//   truth.csv       frame,marker,x,y,z  (metres; when known)
//   detection_labels.csv  row,marker: the true marker of every detection
//                   (synthetic takes; written by WriteTake, never read by
//                   ReadTake: ReadDetectionLabelsCsv, for evaluation only)
//   subject.bvh     the subject's skeleton; its single frame is the
//                   subject's calibration pose (see docs/FORMATS.md)
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "swarmcap/body/skeleton.h"
#include "swarmcap/camera/rig.h"
#include "swarmcap/io/take_files.h"

namespace swarmcap {

inline constexpr const char* kTakeFormat = "swarmcap-take";
inline constexpr int kTakeVersion = 1;

struct TakeInfo {
  double fps = 25.0;
  int num_frames = 0;
  std::vector<std::string> views;  // camera names, in view-id order
  nlohmann::json source = nlohmann::json::object();     // where it came from
  nlohmann::json synthesis = nlohmann::json::object();  // settings + seed; empty if real
};

struct Take {
  TakeInfo info;
  Rig rig;
  Detections detections;
  std::optional<MarkerTrack> truth;
  // Written to detection_labels.csv when set (synthetic takes); ReadTake
  // leaves it empty: the tracker never sees it.
  std::optional<DetectionLabels> detection_labels;
  MotionClip subject;  // skeleton + one calibration frame
};

// Reads and cross-checks a take folder: take.json fields, cameras.json with
// one camera per view (same names, same order), detections and truth ids in
// range. Throws InputError naming the file, line and field.
Take ReadTake(const std::string& dir);

// Writes a take folder without ever leaving a half-written one: everything
// goes to a sibling temporary folder which then replaces `dir`. An existing
// `dir` is replaced only when it is empty or is itself a take (holds
// take.json); anything else is an InputError and nothing is touched.
void WriteTake(const Take& take, const std::string& dir);

nlohmann::json TakeInfoToJson(const TakeInfo& info);

// Replaces `dir` with the folder `staged` (a sibling written in full), under
// the same rule as WriteTake. Used by every command that writes a folder.
void CommitStagedFolder(const std::string& staged, const std::string& dir,
                        const char* marker_file);

// A fresh sibling folder of `dir` to stage output in.
std::string MakeStagingFolder(const std::string& dir);

}  // namespace swarmcap
