// Steps shared by the verbs (synth, fit, eval) and the demo that chains them.
#pragma once

#include <optional>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "swarmcap/body/body_model.h"
#include "swarmcap/body/marker_set.h"
#include "swarmcap/eval/label_score.h"
#include "swarmcap/eval/metrics.h"
#include "swarmcap/synth/synthesize.h"
#include "swarmcap/track/oracle_fit.h"
#include "swarmcap/track/track_output.h"
#include "swarmcap/track/tracker.h"

namespace swarmcap::exe {

// Every verb that writes a folder goes through io/output_folder.h: the
// folder is checked (rule.verb, --force, the inputs) before any work.

// The inputs of a synthesis (the clip, its skeleton, the mapping).
std::vector<std::string> SynthInputs(const SynthOptions& options);

// --force on a verb that writes a folder (or file), documented alike.
CLI::Option* AddForceFlag(CLI::App* cmd, bool* force);
// A seed option: an integer in [0, 2^63) (a negative one is a usage error,
// never wrapped around).
CLI::Option* AddSeedOption(CLI::App* cmd, const std::string& name, uint64_t* seed, const std::string& help);

// Synthesises and writes a take; prints a summary (with the input warnings
// count) unless quiet.
SynthSummary SynthToFolder(const SynthOptions& options, const std::string& out_dir, bool quiet,
                           const OutputRule& rule = OutputRule{"synth"});

struct FitReport {
  int frames = 0;
  double mean_rms_mm = 0;
  double median_ms = 0;
  EvalResult eval;  // the fit against truth: the oracle floor
  bool has_eval = true;
  // fit --subject on a take with detection_labels.csv: the labelling
  // floor, the detections labelled by the fit's projections (labels.csv)
  // against their true labels.
  std::optional<LabelEvalResult> label_floor;
};
// frames, mean_rms_mm and median_ms of a fit (eval left to the caller).
FitReport FitReportOf(const OracleFitResult& fit);
// Fits the take's truth and writes poses.csv, markers.csv, frames.csv and
// summary.json to out_dir. from_detections: fits the labelled 2-D
// detections instead (FitTakeToDetections; needs detection_labels.csv;
// evaluated against truth when the take has it, else eval is empty and
// mean_rms_mm is the mean reprojection RMS in px).
FitReport FitToFolder(const std::string& take_dir, const std::string& out_dir,
                      const std::string& mapping_path, LockRule lock_rule = LockRule::kClipMean,
                      bool from_detections = false, const OutputRule& rule = OutputRule{"fit"});

// Tracks a take folder (then smooths it as `smoother` says) and writes the
// estimate folder (track/track_output.h); a progress bar on stderr when
// stderr is a terminal and !quiet. The take's warnings go to stderr, one
// line each.
TrackReport TrackToFolder(const std::string& take_dir, const std::string& out_dir,
                          const TrackerOptions& options, const std::string& mapping_path, bool quiet,
                          const SmootherOptions& smoother = {}, const OutputRule& rule = OutputRule{"track"},
                          const FrameRange& frames = {});

// A calibrated subject (`subject_dir`: a folder of `swarmcap subject`, or
// its subject.json) on a take of recorded markers (`synth --markers`;
// exe/subject_track.cc). The subject's model carries its markers
// (SubjectMarkerModel); the take's labels are matched to them by name.
// InputError (exit 3) when none of the subject's markers is a label of the
// take, for a missing subject.json or truth.csv; UsageError for a take of
// the 19 virtual markers.
// fit --subject: the model fitted to the labelled markers of every frame
// (markers missing in a frame left out): the subject's oracle floor. It
// also writes labels.csv, every detection labelled by the fit's projected
// markers by track --subject's rule (match radius match_px, undistorted
// px), and scores it against detection_labels.csv when the take has one:
// the ambiguity floor of labelling the 2-D detections.
FitReport FitSubjectToFolder(const std::string& take_dir, const std::string& subject_dir, const std::string& out_dir,
                             const OutputRule& rule = OutputRule{"fit"}, double match_px = 12.0);
// track --subject: tracks the take's 2-D detections with the subject's
// model (init truth: the fit of the first frame's labelled markers; auto:
// the first frame's triangulated points labelled with the subject
// (subject/label_points.h) and fitted, else the heading search of init.h)
// and writes the track folder plus labels.csv (`row,marker` for every data
// row of detections.csv: the marker it was matched to under the tracked
// pose, empty for a ghost or an unused detection; label_passes: the
// refinement passes of track/detection_labels.h), markers.c3d (the
// tracked markers as a labelled C3D, millimetres, the take's world) and
// joints.csv. With options.input points: the take's 3-D points, by the
// labeller (points_solver "labeller": subject/label_points.h labels the
// points over time, each frame's pose is its fit to them) or by the
// tracker's swarm on the 3-D nearest-point likelihood ("swarm").
inline constexpr int kDefaultLabelPasses = 3;
struct SubjectTrackSettings {
  int label_passes = kDefaultLabelPasses;  // 2-D: 0..10
  std::string points_solver = "labeller";  // 3-D points: labeller | swarm
  // 2-D: first (the labeller's pose of each frame kept without a search
  // when trusted, TrackerOptions::proposals_first) | labeller (every frame
  // searched, the labeller's pose kept when it costs less) | none
  std::string proposals = "first";
  // 3-D points: the labeller's labelled trajectories low-passed before each
  // frame's fit (a Gaussian of this cut-off, Hz; gaps never filled): < 0
  // auto (6 Hz when the labeller's noise estimate exceeds 1 mm per axis,
  // else off), 0 off.
  double points_filter_hz = -1.0;
};
TrackReport TrackSubjectToFolder(const std::string& take_dir, const std::string& subject_dir,
                                 const std::string& out_dir, const TrackerOptions& options, bool quiet,
                                 const SmootherOptions& smoother = {}, const OutputRule& rule = OutputRule{"track"},
                                 const FrameRange& frames = {}, const SubjectTrackSettings& settings = {});

// Prints every warning line to stderr ("swarmcap: warning: ...").
void PrintWarnings(const TakeWarnings& warnings);

// An "auto or a number" flag: "auto" gives auto_value, a number in [lo, hi]
// itself; anything else is UsageError("FLAG must be EXPECTED, got 'TEXT'").
double ParseAutoOrNumberArg(const std::string& text, const char* flag, double lo, double hi, double auto_value,
                            const char* expected);
// --noise-px: "auto" (TrackerOptions::kNoiseAuto) or a number in [0, 1000]
// (px per image axis; 0: off). UsageError otherwise.
double ParseNoisePxArg(const std::string& text);

// --threads above the machine's cores: a warning on stderr (the range
// 1..kMaxThreads itself is TrackerOptions::IsValid's).
void WarnAboutThreads(int threads);

// --markerset NAME|FILE: a built-in set name, a marker-set JSON or a Vicon
// VSK. Throws UsageError for an unknown name (listing the known ones).
MarkerSet LoadMarkerSetArg(const std::string& arg);

double Median(std::vector<double> v);
// The largest per-frame mean error (mm); NaN frames are skipped.
double MaxFrameError(const EvalResult& r);

}  // namespace swarmcap::exe
