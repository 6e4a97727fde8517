// Readers and writers of a take's CSV files: marker tracks (ground truth or
// a tracker's output), pose tracks and 2-D detections.
//
//   markers / truth   frame,marker,x,y,z     world coordinates, metres
//   poses             frame,<N names>        the body model's parameters (or q0..q{N-1})
//   detections        frame,view,u,v         pixels
//
// Readers are strict: the header must match exactly, every row must have the
// header's field count, ids must be in range, numbers finite, and a key
// ((frame, marker) or frame) may appear only once. Any violation throws
// InputError naming the file, the 1-based line and the column name. Blank
// lines are skipped; CRLF line ends are accepted. Rows may come in any
// order; in memory, frames are sorted ascending.
//
// Writers are atomic (a failure never leaves half a file) and print fixed
// decimals: metres 10, pixels 7, pose parameters 9, so that values
// round-trip to better than 1e-9 m, 1e-7 px and 1e-9 rad.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "swarmcap/body/markers.h"

namespace swarmcap {

// Per-frame 3-D marker positions (the markers of body/markers.h, in that
// order, or those of `names`). positions[i] is 3 x num_markers() for
// frames[i]; a marker absent for a frame (e.g. a tracker that did not
// output it) is a NaN column.
struct MarkerTrack {
  std::vector<int> frames;
  std::vector<Eigen::Matrix3Xd> positions;
  // The markers' names (a subject's, BodyModel::marker_names()); empty:
  // the 19 of body/markers.h.
  std::vector<std::string> names;

  int size() const { return static_cast<int>(frames.size()); }
  int num_markers() const { return names.empty() ? kNumMarkers : static_cast<int>(names.size()); }
  // A 3 x num_markers matrix of NaN (every marker absent).
  static Eigen::Matrix3Xd AbsentFrame(int num_markers = kNumMarkers);
};

// Per-frame pose parameters; every q has the same size (the header's N).
struct PoseTrack {
  std::vector<int> frames;
  std::vector<Eigen::VectorXd> q;
  // The parameters' names, poses.csv's header (BodyModel::param_names():
  // root_tx, ..., l_knee_rx, ...); empty: q0..q{N-1}.
  std::vector<std::string> names;

  int size() const { return static_cast<int>(frames.size()); }
};

// 2-D detections of every frame and view: a 2 x K matrix of pixel positions
// (K may be 0), in file order.
// A window holds only frames [first_frame(), first_frame() + window_frames())
// of a take of num_frames() frames (the streaming reader of io/take_stream.h);
// At and Mutable of a frame outside it are a programmer error.
class Detections {
 public:
  Detections() = default;
  Detections(int num_frames, int num_views);
  // A window of `window_frames` frames from `first_frame` of a take of `num_frames` frames.
  Detections(int num_frames, int num_views, int first_frame, int window_frames);

  int num_frames() const { return num_frames_; }
  int num_views() const { return num_views_; }
  int first_frame() const { return first_frame_; }
  int window_frames() const { return window_frames_; }
  const Eigen::Matrix2Xd& At(int frame, int view) const;
  Eigen::Matrix2Xd& Mutable(int frame, int view);
  // Total number of detections over all frames (of the window) and views.
  long TotalCount() const;

 private:
  int num_frames_ = 0;
  int num_views_ = 0;
  int first_frame_ = 0;
  int window_frames_ = 0;
  std::vector<Eigen::Matrix2Xd> points_;  // frame-major, from first_frame_
};

// Reads a markers/truth CSV. With num_frames >= 0, frame ids must be below it.
MarkerTrack ReadMarkerCsv(const std::string& path, int num_frames = -1);
// The true marker behind every detection of a synthetic take
// (detection_labels.csv): labels[frame * num_views + view][k] is the marker
// index of detection k of that (frame, view) in Detections' order, -1 for a
// false positive. Only evaluation (fit --from-detections, eval) reads it;
// the tracker never does.
// With `names` (a take of recorded markers, io/marker_take.h) the indices
// are into names instead of the 19 markers.
struct DetectionLabels {
  int num_views = 0;
  std::vector<std::string> names;  // empty: the 19 markers of body/markers.h
  std::vector<std::vector<int>> labels;  // frame-major, one entry per detection
  const std::vector<int>& At(int frame, int view) const { return labels[static_cast<size_t>(frame) * num_views + view]; }
};

// Reads detection_labels.csv (`row,marker`: row = the 0-based data row of
// `detections_path`, marker = a marker name or empty for a false positive;
// every data row of the detections exactly once, in any order) and returns
// the labels in the order ReadDetectionsCsv stores the detections.
// With `names`, markers are those names (and the result holds them).
DetectionLabels ReadDetectionLabelsCsv(const std::string& path, const std::string& detections_path,
                                       int num_frames, int num_views,
                                       const std::vector<std::string>* names = nullptr);
// Where every data row of a detections CSV lands in memory (the order
// ReadDetectionsCsv keeps): by 0-based data row, (frame * num_views + view,
// its index among that frame and view's detections). With slot_counts, also
// the detections of every slot. Throws InputError as ReadDetectionsCsv.
std::vector<std::pair<int, int>> DetectionRowSlots(const std::string& detections_path, int num_frames,
                                                   int num_views, std::vector<int>* slot_counts = nullptr);
// Writes `row,marker` (detection_labels.csv's format) for every row of
// `slots`: names[labels[slot][index]], empty for -1 (a ghost, unused).
void WriteRowLabelsCsv(const std::string& path, const std::vector<std::pair<int, int>>& slots,
                       const std::vector<std::vector<int>>& labels, const std::vector<std::string>& names);
// Writes the labels of `detections` in WriteDetectionsCsv's row order.
void WriteDetectionLabelsCsv(const std::string& path, const Detections& detections,
                             const DetectionLabels& labels);

// Writes one row per (frame, marker) present, frames in the track's order,
// markers in canonical order (track.names' when set). A column with any
// non-finite coordinate is absent and gets no row. Checks (programmer
// error) that the track is well-formed: sizes agree, 3 x num_markers(),
// frames >= 0 and unique.
void WriteMarkerCsv(const std::string& path, const MarkerTrack& track);

// One frame's rows of a markers CSV (WriteMarkerCsv's), appended to *out;
// kMarkerCsvHeader is its first line. With `names` (one per column) the
// markers are named by them instead of the 19.
inline constexpr const char* kMarkerCsvHeader = "frame,marker,x,y,z\n";
void AppendMarkerCsvRows(int frame, const Eigen::Matrix3Xd& positions, std::string* out,
                         const std::vector<std::string>* names = nullptr);

// Reads a poses CSV. N is taken from the header (at least one parameter
// column): `frame` then either q0..q{N-1} (older files; names stays empty)
// or N distinct parameter names (letters, digits, '_'; into names); with
// expected_num_q >= 0 it must equal N; with num_frames >= 0 frame ids must
// be below it.
PoseTrack ReadPoseCsv(const std::string& path, int expected_num_q = -1,
                      int num_frames = -1);
// The header is frame + track.names (q0..q{N-1} when empty). Checks
// (programmer error) equal sizes, N names, finite values and unique
// frames >= 0.
void WritePoseCsv(const std::string& path, const PoseTrack& track);

// WritePoseCsv's header line (frame + names, or q0..q{N-1} when names is
// empty), and one frame's row.
std::string PoseCsvHeader(const std::vector<std::string>& names, int num_q);
void AppendPoseCsvRow(int frame, const Eigen::VectorXd& q, std::string* out);

// What a detections CSV holds that is valid but suspicious (each becomes a
// warning of the take, io/take.h).
struct DetectionsCsvStats {
  long rows = 0;
  long duplicate_rows = 0;     // a (frame, view, u, v) row given again
  long out_of_order_rows = 0;  // a row whose frame is below the previous row's
  int first_duplicate_line = 0, first_out_of_order_line = 0;
};

// Reads a detections CSV; frame and view ids must be in [0, num_frames) and
// [0, num_views) (from take.json). A (frame, view) without rows has zero
// detections. `stats` (optional) receives the counts above.
Detections ReadDetectionsCsv(const std::string& path, int num_frames, int num_views,
                             DetectionsCsvStats* stats = nullptr);
// Rows frame-major, then view, then detection order. Checks finite values.
void WriteDetectionsCsv(const std::string& path, const Detections& detections);

}  // namespace swarmcap
