// The paper's accuracy metrics (section IV): the HumanEva error (mean
// Euclidean distance over the markers of a frame, then mu and sigma over
// frames) and CLEAR-MOT's MMTA / MMTP, both frame-averaged (the paper) and
// pooled over all frames (the CLEAR tradition).
//
// Definitions, for a common frame t with M_t markers present in the truth:
//   e_tm      = |x_tm - x^_tm| in mm, for markers present in both tracks.
//   mean_t    = mean of e_tm over the markers estimated in frame t.
//   C_t       = {m : e_tm < threshold_mm} (strict); MMTA_t = 100 |C_t| / M_t;
//   MMTP_t    = mean of e_tm over C_t (undefined when C_t is empty).
// Missing values:
//   - a marker absent (any non-finite coordinate) in the TRUTH is skipped:
//     it counts nowhere. A frame with no truth marker at all is skipped by
//     every average and counted in frames_without_truth.
//   - a marker absent in the ESTIMATE while present in the truth is a miss:
//     it counts in M_t (so it lowers MMTA) but has no distance, so it is left
//     out of mean_t, MMTP_t and every mean/std; counted in
//     missing_estimates. A frame with no estimated marker has no mean_t: it
//     is left out of mu/sigma and counted in frames_without_estimate.
// Frame averages: mean_mm / std_mm = mean and POPULATION standard deviation
// of mean_t over the frames that have one; mmta_pct = mean of MMTA_t; mmtp_mm
// = mean of MMTP_t over the frames with at least one match (frames without
// a match are counted in frames_without_match; the paper's tables print NaN
// for MMTP in that case, i.e. NaN here iff frames_without_match > 0 would be
// their convention); NaN when no frame has a match.
// Pooled: mean_mm / std_mm = mean and population std of every e_tm;
// mmta_pct = 100 * total matches / total truth markers; mmtp_mm = mean of
// every matched e_tm.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "swarmcap/io/take_files.h"

namespace swarmcap {

inline constexpr double kEvalNaN = std::numeric_limits<double>::quiet_NaN();

struct EvalOptions {
  // A marker estimate "matches" when it is closer than this (mm); > 0.
  double threshold_mm = 100.0;
  // Frames present in only one track: false -> InputError; true -> they are
  // listed in the result and the common frames are evaluated.
  bool allow_missing = false;
  // Names used in error messages (the file paths, for the command line).
  std::string truth_label = "truth";
  std::string estimate_label = "estimate";
  // The markers' names (a subject's), one per column of every frame;
  // empty: the 19 of body/markers.h. Evaluate() takes the truth's names
  // when these are empty.
  std::vector<std::string> marker_names;

  bool IsValid(std::string* error) const;
};

struct FrameEval {
  int frame = 0;
  int num_truth = 0;      // markers present in the truth
  int num_estimated = 0;  // of those, present in the estimate
  int matched = 0;        // of those, closer than the threshold
  double mean_mm = kEvalNaN;   // NaN when num_estimated == 0
  double mmta_pct = kEvalNaN;  // NaN when num_truth == 0
  double mmtp_mm = kEvalNaN;   // NaN when matched == 0
};

struct MetricSummary {
  double mean_mm = kEvalNaN;
  double std_mm = kEvalNaN;
  double mmta_pct = kEvalNaN;
  double mmtp_mm = kEvalNaN;
};

struct EvalResult {
  double threshold_mm = 100.0;
  int num_frames = 0;   // common frames evaluated
  int num_markers = 0;  // markers per frame (19, or EvalOptions::marker_names')
  // Frame-averaged (the paper's): see the definitions above.
  double mean_mm = kEvalNaN;
  double std_mm = kEvalNaN;
  double mmta_pct = kEvalNaN;
  double mmtp_mm = kEvalNaN;
  MetricSummary pooled;
  // Mean error of each marker over the frames where both tracks have it
  // (NaN when none); same order as marker_names.
  std::vector<std::string> marker_names;
  std::vector<double> per_marker_mean_mm;

  int frames_without_match = 0;     // frames with truth markers but no match
  int frames_without_truth = 0;     // common frames with no truth marker
  int frames_without_estimate = 0;  // frames with truth but no estimated marker
  long truth_markers = 0;           // marker instances present in the truth
  long estimated_markers = 0;       // of those, present in the estimate
  long matched_markers = 0;         // of those, closer than the threshold
  long missing_estimates = 0;       // truth_markers - estimated_markers

  std::vector<int> missing_in_estimate;  // truth frames without an estimate
  std::vector<int> missing_in_truth;     // estimate frames without truth
  std::vector<FrameEval> per_frame;      // the common frames, ascending
};

// Compares an estimate with the ground truth (both in metres). Throws
// InputError (naming options.truth_label / estimate_label, field "frame")
// for a duplicate frame, for frames missing from one track unless
// allow_missing, and when the tracks have no frame in common; UsageError
// when !options.IsValid().
EvalResult Evaluate(const MarkerTrack& truth, const MarkerTrack& estimate,
                    const EvalOptions& options = {});

// Evaluate one frame at a time (a long take: the tracks need not be held;
// what it keeps per frame is the FrameEval and the markers' errors).
// Add the common frames in ascending order and the frames missing from
// either track; Finish throws as Evaluate does, and otherwise gives
// Evaluate's result, bit for bit.
class EvalAccumulator {
 public:
  explicit EvalAccumulator(const EvalOptions& options = {});  // UsageError when !options.IsValid()
  void Add(int frame, const Eigen::Matrix3Xd& truth, const Eigen::Matrix3Xd& estimate);
  void AddMissingInEstimate(int frame);
  void AddMissingInTruth(int frame);
  // truth_frames and estimate_frames: the tracks' sizes (for the message).
  EvalResult Finish(int truth_frames, int estimate_frames);

 private:
  EvalOptions options_;
  EvalResult r_;
  std::vector<double> marker_sum_;
  std::vector<int> marker_count_;
  std::vector<double> frame_means_, frame_mmta_, frame_mmtp_, all_errors_;
  double matched_sum_ = 0;
};

// Keys: frames, markers, mean_mm, std_mm, mmta_pct, mmtp_mm, pooled {mean_mm,
// std_mm, mmta_pct, mmtp_mm}, per_marker_mean_mm {name: mm}, threshold_mm,
// frames_without_match, missing_in_estimate [frames], missing_in_truth
// [frames], counts {...}. Undefined values (NaN) are null.
nlohmann::json EvalResultToJson(const EvalResult& result);

// A few lines in millimetres for a terminal.
std::string EvalResultToText(const EvalResult& result);

inline constexpr const char* kPerFrameCsvHeader = "frame,mean_mm,mmta_pct,mmtp_mm,matched";
// Writes `frame,mean_mm,mmta_pct,mmtp_mm,matched`, one row per evaluated
// frame; undefined values are written as `nan`. Atomic.
void WritePerFrameCsv(const std::string& path, const EvalResult& result);

}  // namespace swarmcap
