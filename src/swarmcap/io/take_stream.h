// Streaming reads of a take's per-frame files (issue 12, part 7): a take of
// any length is read holding a bounded number of frames in memory.
//
// The scans check every row of detections.csv and truth.csv with the checks
// and messages of ReadDetectionsCsv and ReadMarkerCsv (io/take_files.h) and
// the limits of ReadFileToString (util/text.h), in file order, holding one
// frame at a time. That needs the rows in frame order, as swarmcap writes
// them: a file with a row that goes back to an earlier frame is reported as
// not `sorted` (the scan stops there) and is to be read whole
// (ReadDetectionsCsv, ReadMarkerCsv). After a scan, the frame readers give
// the frames in order, one at a time.
#pragma once

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "swarmcap/io/take_files.h"

namespace swarmcap {

// A text file read line by line with the limits of ReadFileToString (a
// regular file no larger than max_bytes, lines no longer than
// max_line_bytes, no UTF-16/32 byte-order mark; a UTF-8 one is skipped).
// Lines come without their '\n' and a trailing '\r'.
class LineReader {
 public:
  explicit LineReader(const std::string& path);
  ~LineReader();
  LineReader(const LineReader&) = delete;
  LineReader& operator=(const LineReader&) = delete;
  // The next line and its 1-based number; false at the end of the file.
  bool Next(std::string* line, int* line_number);
  const std::string& path() const { return path_; }

 private:
  bool Fill();
  std::string path_;
  std::FILE* file_ = nullptr;
  std::vector<char> buffer_;
  size_t pos_ = 0, end_ = 0;
  int line_ = 0;
  long long bytes_ = 0, max_bytes_ = 0;
  bool eof_ = false;
};

struct DetectionsScan {
  bool sorted = true;                 // no row goes back to an earlier frame (else the rest is not scanned)
  DetectionsCsvStats stats;
  std::vector<long> per_view;         // detections per view
  int frames_without_detections = 0;  // frames with no row at all
};
// Checks detections.csv (frame ids below num_frames, view ids below num_views).
DetectionsScan ScanDetectionsCsv(const std::string& path, int num_frames, int num_views);

// The frames of a scanned, sorted detections.csv, in order.
class DetectionsFrameReader {
 public:
  DetectionsFrameReader(const std::string& path, int num_frames, int num_views);
  // Frame `frame` (ascending from one call to the next): a one-frame window
  // (Detections::first_frame() == frame), valid until the next call.
  const Detections& Frame(int frame);

 private:
  struct Row {
    int frame = -1, view = 0;
    double u = 0, v = 0;
  };
  bool ReadRow(Row* row);
  LineReader lines_;
  int num_frames_, num_views_;
  Row pending_;
  bool has_pending_ = false, at_end_ = false;
  Detections window_;
  std::vector<std::vector<Eigen::Vector2d>> cells_;
};

struct MarkerScan {
  bool sorted = true;  // no row goes back to an earlier frame
  int frames = 0;      // distinct frames
  bool has_frame0 = false;
};
// Checks a markers/truth CSV (frame ids below num_frames when >= 0).
MarkerScan ScanMarkerCsv(const std::string& path, int num_frames = -1);

// The frames of a scanned, sorted markers CSV, in order.
class MarkerFrameReader {
 public:
  MarkerFrameReader(const std::string& path, int num_frames = -1);
  // The next frame of the file and its positions (3 x kNumMarkers, NaN
  // where absent); false at the end.
  bool Next(int* frame, Eigen::Matrix3Xd* positions);

 private:
  bool ReadRow(int* frame, int* marker, Eigen::Vector3d* x);
  LineReader lines_;
  int num_frames_;
  int pending_frame_ = -1, pending_marker_ = 0;
  Eigen::Vector3d pending_x_;
  bool has_pending_ = false, at_end_ = false;
};

}  // namespace swarmcap
