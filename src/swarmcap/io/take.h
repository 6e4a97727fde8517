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
#include "swarmcap/io/output_folder.h"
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
  // A take of recorded markers (io/marker_take.h): the markers ("model":
  // "recorded", their labels, the marker set) and how the recording was
  // placed in the rig's world. Empty for a take of the 19 virtual markers.
  nlohmann::json markers = nlohmann::json::object();
  nlohmann::json placement = nlohmann::json::object();
};

// The largest take ReadTake accepts (take.json's `frames`, and frames x
// views), checked before anything is allocated for it.
inline constexpr int kMaxTakeFrames = 1000000;
inline constexpr long kMaxTakeFrameViews = 16000000;
inline constexpr int kMaxTakeViews = 256;

// Valid but suspicious things ReadTake found: each is one warning line, and
// the counts go into the summaries (track's summary.json "take_warnings").
struct TakeWarnings {
  long duplicate_detections = 0;          // detections.csv rows given twice
  long out_of_order_detections = 0;       // rows whose frame goes back
  bool no_detections = false;             // detections.csv holds only its header
  std::vector<int> empty_views;           // views without a single detection
  int frames_without_detections = 0;      // frames no view detected anything in
  std::vector<int> views_missing_truth;   // views none of the truth markers projects into
  int frames_without_truth = 0;           // frames of take.json that truth.csv does not hold
  std::vector<std::string> lines;         // the warnings, one sentence each

  bool empty() const { return lines.empty(); }
  nlohmann::json ToJson() const;
};

struct Take {
  TakeInfo info;
  Rig rig;
  Detections detections;
  std::optional<MarkerTrack> truth;
  // The 3-D points of every frame (3 x K_f, world, metres: a take of
  // recorded markers' points.csv, io/marker_take.h), for a tracker with
  // TrackerOptions::input points; empty otherwise (ReadTake leaves it so).
  std::vector<Eigen::Matrix3Xd> points;
  // Written to detection_labels.csv when set (synthetic takes); ReadTake
  // leaves it empty: the tracker never sees it.
  std::optional<DetectionLabels> detection_labels;
  MotionClip subject;  // skeleton + one calibration frame
  TakeWarnings warnings;  // filled by ReadTake
};

// Reads and cross-checks a take folder: take.json fields, cameras.json with
// one camera per view (same names, same order), detections and truth ids in
// range. Throws InputError naming the file, line and field. Fills
// take.warnings. A take of recorded markers (take.json "markers" "model":
// "recorded"; io/marker_take.h) is refused with a UsageError that says a
// subject is needed: this take is for the 19-marker model.
Take ReadTake(const std::string& dir);

// take.json and cameras.json of any take folder (recorded markers too),
// cross-checked as by ReadTake.
void ReadTakeInfoAndRig(const std::string& dir, TakeInfo* info, Rig* rig);

// A take whose per-frame files are to be streamed (io/take_stream.h): the
// take as ReadTake gives it, but for detections (empty) and truth (only
// frame 0, when truth.csv has it: an empty track otherwise; nullopt without
// truth.csv). Every file is checked and the warnings are found as by
// ReadTake, holding one frame at a time.
struct TakeHeader {
  Take take;
  int truth_frames = 0;  // frames truth.csv holds
};
// std::nullopt when a row of detections.csv or truth.csv goes back to an
// earlier frame (the file cannot be streamed: ReadTake it).
std::optional<TakeHeader> ReadTakeHeader(const std::string& dir);

// Writes a take folder by the output rule of io/output_folder.h (`rule.verb`
// "synth" unless given): nothing half-written, only the take's files replaced.
void WriteTake(const Take& take, const std::string& dir, const OutputRule& rule = OutputRule{"synth"});
// The same into a staged output (the caller checks early and commits).
void WriteTakeFiles(const Take& take, const OutputFolder& out);

nlohmann::json TakeInfoToJson(const TakeInfo& info);

}  // namespace swarmcap
