// A take of recorded markers (`swarmcap synth --markers FILE.c3d`,
// docs/FORMATS.md): the folder of io/take.h with the recording's own
// marker labels in place of the 19 virtual markers, and its 3-D points.
//
//   take.json             as io/take.h, plus "markers" ("model": "recorded",
//                         "labels", "marker_set", ...) and "placement"
//   cameras.json          the rig
//   detections.csv        frame,view,u,v
//   detection_labels.csv  row,marker: the recorded label of every detection
//                         (empty: a recorded unlabelled point or a false
//                         positive); evaluation only
//   truth.csv             frame,marker,x,y,z: the labelled markers (names =
//                         take.json's labels), missing samples absent
//   points.csv            frame,x,y,z: every recorded point of the frame,
//                         labelled or not, shuffled
//   point_labels.csv      row,marker: the label of every points.csv row
//                         (empty: unlabelled); evaluation only
//   joint_centres.csv     frame,marker,x,y,z: the recording's own joint
//                         centres (a Plug-in Gait model's), under the model's
//                         joint names; only when the file has them;
//                         evaluation only
// No subject.bvh: there is no skeleton; ReadTake refuses the take (a
// 19-marker tracker cannot use it), ReadMarkerTake reads it.
#pragma once

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "swarmcap/io/take.h"

namespace swarmcap {

inline constexpr const char* kRecordedMarkerModel = "recorded";

// Labelled 3-D markers under their own names: positions[i] is
// 3 x names.size() for frames[i]; a missing sample is a NaN column.
struct NamedMarkerTrack {
  std::vector<std::string> names;
  std::vector<int> frames;
  std::vector<Eigen::Matrix3Xd> positions;
  int size() const { return static_cast<int>(frames.size()); }
};

// The 3-D points of every take frame (points.csv): points[f] is 3 x K_f,
// labels[f][k] the index into `names` of point k (-1: unlabelled). Row
// order of points.csv: frame-major, then k.
struct PointFrames {
  std::vector<Eigen::Matrix3Xd> points;
  std::vector<std::vector<int>> labels;  // empty when not read
  std::vector<std::string> names;
  int num_frames() const { return static_cast<int>(points.size()); }
  long TotalCount() const;
};

struct MarkerTake {
  TakeInfo info;  // info.markers["labels"] = truth.names
  Rig rig;
  Detections detections;
  DetectionLabels detection_labels;  // names = truth.names (written; ReadMarkerTake leaves it empty)
  NamedMarkerTrack truth;
  PointFrames points;  // labels written; ReadMarkerTake leaves them empty
  // The joint centres the recording's own model computed (Plug-in Gait's
  // segment points), named by model joint (l_hip, l_knee, ...), in the
  // world frame like truth; empty names: the file has none. Written as
  // joint_centres.csv; ReadMarkerTake leaves it empty (evaluation only).
  NamedMarkerTrack joint_centres;
};

// Whether take.json declares recorded markers ("markers": {"model": "recorded"}).
bool IsRecordedMarkerTake(const TakeInfo& info);
// take.json's marker labels (markers.labels); InputError (field
// 'markers.labels') when absent, not strings, empty or repeated.
std::vector<std::string> TakeMarkerLabels(const TakeInfo& info, const std::string& take_json_path);

// truth.csv with the given marker names (InputError for another name, a
// repeated (frame, marker), a frame outside [0, num_frames) when >= 0).
NamedMarkerTrack ReadNamedMarkerCsv(const std::string& path, const std::vector<std::string>& names,
                                    int num_frames = -1);
void WriteNamedMarkerCsv(const std::string& path, const NamedMarkerTrack& track);
// The marker names a frame,marker,x,y,z file holds, in the order they first
// appear (InputError for a bad header, an empty name or one with a control
// character).
std::vector<std::string> MarkerCsvNames(const std::string& path);

// points.csv: frame ids in [0, num_frames); rows in any order, each
// frame's points kept in file order.
PointFrames ReadPointsCsv(const std::string& path, int num_frames);
void WritePointsCsv(const std::string& path, const PointFrames& points);
// Where every data row of points.csv lands in ReadPointsCsv's frames: by
// 0-based data row, (frame, its index among the frame's points). Throws
// InputError as ReadPointsCsv.
std::vector<std::pair<int, int>> PointRowSlots(const std::string& points_path, int num_frames);
// point_labels.csv against points.csv (`row` = 0-based data row of
// points_path; every row exactly once): fills points->labels and names.
void ReadPointLabelsCsv(const std::string& path, const std::string& points_path,
                        const std::vector<std::string>& names, PointFrames* points);
void WritePointLabelsCsv(const std::string& path, const PointFrames& points);

// Writes every file above into a staged output folder.
void WriteMarkerTakeFiles(const MarkerTake& take, const OutputFolder& out);
// Reads take.json, cameras.json, detections.csv, truth.csv (when present)
// and points.csv; the label files are for evaluation (read them with
// ReadDetectionLabelsCsv(..., &names) and ReadPointLabelsCsv). Throws
// InputError, and UsageError for a take of the 19 virtual markers.
MarkerTake ReadMarkerTake(const std::string& dir);

}  // namespace swarmcap
