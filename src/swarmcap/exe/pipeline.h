// Steps shared by the verbs (synth, fit, eval) and the demo that chains them.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "swarmcap/body/body_model.h"
#include "swarmcap/eval/metrics.h"
#include "swarmcap/synth/synthesize.h"
#include "swarmcap/track/track_output.h"
#include "swarmcap/track/tracker.h"

namespace swarmcap::exe {

// Synthesises and writes a take; prints a summary unless quiet.
SynthSummary SynthToFolder(const SynthOptions& options, const std::string& out_dir, bool quiet);

struct FitReport {
  int frames = 0;
  double mean_rms_mm = 0;
  double median_ms = 0;
  EvalResult eval;  // the fit against truth: the oracle floor
  bool has_eval = true;
};
// Fits the take's truth and writes poses.csv, markers.csv, frames.csv and
// summary.json to out_dir. from_detections: fits the labelled 2-D
// detections instead (FitTakeToDetections; needs detection_labels.csv;
// evaluated against truth when the take has it, else eval is empty and
// mean_rms_mm is the mean reprojection RMS in px).
FitReport FitToFolder(const std::string& take_dir, const std::string& out_dir,
                      const std::string& mapping_path, LockRule lock_rule = LockRule::kClipMean,
                      bool from_detections = false);

// Tracks a take folder and writes the estimate folder (track/track_output.h);
// a progress bar on stderr when stderr is a terminal and !quiet.
TrackReport TrackToFolder(const std::string& take_dir, const std::string& out_dir,
                          const TrackerOptions& options, const std::string& mapping_path, bool quiet);

double Median(std::vector<double> v);
// The largest per-frame mean error (mm); NaN frames are skipped.
double MaxFrameError(const EvalResult& r);

}  // namespace swarmcap::exe
