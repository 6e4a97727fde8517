// The oracle floor: the 45-DOF model fitted to the ground-truth markers of
// every frame. No tracker using this model can do better than this fit, so
// its error against truth is the floor that tracker results are read against.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "swarmcap/body/body_model.h"
#include "swarmcap/io/take.h"
#include "swarmcap/optim/marker_fit.h"
#include "swarmcap/track/refine.h"

namespace swarmcap {

// The body model of a take's subject, built from subject.bvh. With
// LockRule::kClipMean (the default) its locked joints sit at the subject's
// calibration pose (the file's single frame); kRest locks them at zero.
BodyModel BuildTakeBodyModel(const Take& take, const std::string& mapping_path = "",
                             LockRule lock_rule = LockRule::kClipMean);

struct OracleFitResult {
  PoseTrack poses;
  MarkerTrack markers;
  std::vector<double> rms_mm;      // per frame: RMS marker residual of the fit
  std::vector<int> iterations;     // per frame
  std::vector<double> ms;          // per frame: wall time
};

// Fits every truth frame in order, warm-started from the previous frame's
// fit (frame 0 from InitialPoseFromMarkers). Throws InputError when the take
// has no truth.
OracleFitResult FitTakeToTruth(const Take& take, const BodyModel& model,
                               const MarkerFitOptions& options = {});

// The floor at the take's detection quality (`fit --from-detections`):
// every frame fitted to its noisy 2-D detections with the TRUE association
// (detection_labels.csv): the labelled markers seen in >= 2 views are
// triangulated (DLT) and the model fitted to them in 3-D (warm start from
// the previous frame; frame 0 from InitialPoseFromMarkers), then
// RefinePoseToPairs minimises the Cauchy-robust reprojection error of
// every labelled detection. No per-frame tracker that has to find the
// association itself can do better at that noise. rms_mm holds the final
// reprojection RMS in PIXELS here, iterations the LM iterations.
// `labels` must match the take's detections (checked).
// The RefineOptions of the floor: 50 iterations, kernel 4 px, prior 0.05.
RefineOptions DetectionFitOptions();
OracleFitResult FitTakeToDetections(const Take& take, const DetectionLabels& labels, const BodyModel& model,
                                    const RefineOptions& options = DetectionFitOptions());

// Writes a tracker-style output folder (poses.csv, markers.csv, frames.csv
// with `frame,fitness,evaluations,ms`, summary.json, and motion.bvh when
// `motion` is given) by the output rule of io/output_folder.h (verb "fit"
// unless given): nothing half-written, nothing but these files replaced.
void WriteEstimateFolder(const std::string& dir, const PoseTrack& poses, const MarkerTrack& markers,
                         const std::vector<double>& fitness, const std::vector<long>& evaluations,
                         const std::vector<double>& ms, const nlohmann::json& summary,
                         const MotionClip* motion = nullptr, const OutputRule& rule = OutputRule{"fit"});
// The first four cells of a frames.csv row: frame,fitness,evaluations,ms.
std::string FramesCsvCells(int frame, double fitness, long evaluations, double ms);
// The same files into a staged output (the caller checked early and
// commits). extra_header (e.g. "support,reproj_px") is appended to
// frames.csv's header and extra_cells[i] to row i, each after a comma.
void WriteEstimateFiles(const OutputFolder& out, const PoseTrack& poses, const MarkerTrack& markers,
                        const std::vector<double>& fitness, const std::vector<long>& evaluations,
                        const std::vector<double>& ms, const nlohmann::json& summary,
                        const MotionClip* motion = nullptr, const std::string& extra_header = "",
                        const std::vector<std::string>& extra_cells = {});

}  // namespace swarmcap
