// What `swarmcap track` writes, and the whole take-folder -> estimate-folder
// step. The output folder (written whole or not at all, like every swarmcap
// folder):
//   poses.csv     frame,root_tx,...,neck_r?    (io/take_files.h; BodyModel::param_names())
//   markers.csv   frame,marker,x,y,z           (the model's 19 markers)
//   motion.bvh    the subject skeleton animated by the estimate
//   frames.csv    frame,fitness,evaluations,ms,support,reproj_px,status,unsupported
//                 (the quality record of quality.h)
//   summary.json  settings, timings, init, and the eval result vs truth
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "swarmcap/body/body_model.h"
#include "swarmcap/body/skeleton.h"
#include "swarmcap/eval/metrics.h"
#include "swarmcap/io/take.h"
#include "swarmcap/io/take_range.h"
#include "swarmcap/smooth/smoother.h"
#include "swarmcap/track/tracker.h"

namespace swarmcap {

// One frame of the source skeleton's channel values for model pose q:
// every model joint gets its rotation decomposed into its source joint's
// rotation channels (exact for 3 channels; a joint with 1 or 2 keeps the
// part about its own axes), every other channel keeps its value in
// `calibration_frame` (the locked joints), and the topmost ancestor of the
// pelvis gets the position and rotation that put the pelvis where the
// model's root is (exact when it has 3 position and 3 rotation channels).
// For a model built with the clip-mean lock rule from this one-frame
// calibration pose (a take's subject), the source skeleton's markers equal
// the model's markers.
Eigen::VectorXd SourceFrameFromModelPose(const BodyModel& model, const Skeleton& skeleton,
                                         const Eigen::VectorXd& calibration_frame, const Eigen::VectorXd& q);

// The subject clip (skeleton + one calibration frame) animated by `poses`
// at `fps`: one motion frame per pose.
MotionClip EstimateMotionClip(const BodyModel& model, const MotionClip& subject, const PoseTrack& poses,
                              double fps);

// Median and 95th percentile (linear interpolation); 0 for an empty list.
double Percentile(std::vector<double> v, double pct);

// A run of consecutive frames with the same non-`tracked` status.
struct StatusRange {
  std::string status;
  int first = 0, last = 0;
};
std::vector<StatusRange> NonTrackedRanges(const TrackResult& result);
// summary.json's "quality": counts per status, the non-tracked ranges, the
// thresholds, the re-initialisations.
nlohmann::json QualityJson(const TrackerOptions& options, const TrackResult& result);

// summary.json's "noise": the mode, the estimate (px per axis) and the
// thresholds it gave the last frame.
nlohmann::json NoiseJson(const TrackerOptions& options, const TrackResult& result);

// summary.json of a tracking run. `eval` when the take has truth.
nlohmann::json TrackSummaryJson(const TrackerOptions& options, const TrackResult& result, const EvalResult* eval);

// Writes the output folder above into a staged output (io/output_folder.h).
void WriteTrackFiles(const OutputFolder& out, const TrackResult& result, const MotionClip& motion,
                     const nlohmann::json& summary);

struct TrackReport {
  TrackResult result;
  std::optional<EvalResult> eval;  // against truth, when the take has it
  nlohmann::json summary;
  TakeWarnings warnings;           // the take's (io/take.h)
  SmoothSummary smooth;            // what the smoother did (mode "off": nothing)
  MotionClip motion;               // the subject animated by the estimate (motion.bvh)
};

// The smoother of `swarmcap track --smooth MODE` ("off", "lag:N" or
// "offline", the command line's default): it associates detections like
// the tracker's refinement (options.refine_options' gate and kernel).
// UsageError for another MODE.
SmootherOptions TrackSmootherOptions(const TrackerOptions& options, const std::string& mode = "offline");

// What TrackTakeToFolder does between reading the take and writing the
// folder, for a take already in memory (`take_dir` names it in messages and
// in summary.json): builds its body model, tracks, smooths, evaluates
// against the truth when there is one, and fills the summary. The Python
// module's track() is this, so it gives the command line's numbers.
// `frames` (track --frames A:B): only those frames of the take are tracked,
// initialised at frame A; the result, the eval (on the truth of those
// frames) and the summary ("frame_range") carry the take's own frame
// numbers. UsageError for a range outside the take (ResolveFrameRange).
// `model` (when given) is tracked with instead of the model of
// take.subject (a calibrated subject's, whose markers take.truth then
// holds; markers.csv is named by its markers).
// `solver` (when given) tracks the frames instead of TrackTake, with the
// same inputs (the take of the range's frames, numbered from 0); what it
// returns is smoothed, evaluated and summarised like TrackTake's result
// (`track --subject --input points`' labeller, exe/subject_track.cc).
using FrameSolver = std::function<TrackResult(const Take& take, const BodyModel& model,
                                              const TrackerOptions& options, const TrackProgress& progress)>;
TrackReport TrackLoadedTake(const Take& take, const std::string& take_dir, const TrackerOptions& options,
                            const std::string& mapping_path = "", const TrackProgress& progress = {},
                            const SmootherOptions& smoother = {}, const FrameRange& frames = {},
                            const BodyModel* model = nullptr, const FrameSolver& solver = {});

// Checks the output folder (by `rule`, verb "track" unless given; the take
// and the mapping count as inputs), reads the take, builds its body model
// (mapping_path: optional joint mapping JSON), tracks it, smooths the
// tracked poses as smoother.mode says (smooth/smoother.h; off by default;
// the output files and the eval then hold the smoothed poses, summary.json's
// "smooth" the solve) and writes `out_dir`. Every problem of the options,
// the output folder and the take (truth.csv lacking frames of take.json
// included; --init truth without the truth of the range's first frame) is
// found before the tracking starts. Throws UsageError for bad
// options or a refused output, InputError for a bad take. The take's
// warnings are in summary "take_warnings" and in TrackReport::warnings.
TrackReport TrackTakeToFolder(const std::string& take_dir, const std::string& out_dir,
                              const TrackerOptions& options, const std::string& mapping_path = "",
                              const TrackProgress& progress = {}, const SmootherOptions& smoother = {},
                              const OutputRule& rule = OutputRule{"track"}, const FrameRange& frames = {});

}  // namespace swarmcap
