// `swarmcap synth`: turns a mocap clip (or a built-in procedural motion)
// into a PEAR-like multi-view take with exact ground truth.
//
// Definitions (also in docs/FORMATS.md):
//  - detection_rate (the paper's DR): each marker in each view is detected
//    independently with this probability.
//  - false_positives_pct (the paper's FP, whose unit the paper leaves
//    unstated): false detections per view per frame, as a percentage of the
//    true marker count: each (frame, view) gets Poisson(FP/100 * 19) of them.
//    "uniform" clutter places them uniformly in the image; "body" clutter
//    places each one at a random marker's projection plus a 2D Gaussian
//    offset of clutter_sigma_px, clipped to the image.
//  - noise_mm: each marker is displaced, independently in every view, by an
//    isotropic 3D Gaussian of this standard deviation per axis before it is
//    projected (the paper's sigma); noise_px: 2D Gaussian pixel noise of
//    this standard deviation per axis after projection.
//  - A marker that projects outside the image or lies behind a camera is not
//    detected. Detections are shuffled within each (frame, view).
// Randomness: each (frame, view) draws from its own stream derived from
// (seed, frame, view), so the take depends on the seed alone.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "swarmcap/io/take.h"

namespace swarmcap {

// Upper bounds of the synthesis settings (docs/FORMATS.md, "Numeric
// arguments"); the take's length is also bounded by kMaxTakeFrames.
inline constexpr double kMaxSynthFps = 1000.0;
inline constexpr double kMaxFalsePositivesPct = 1000.0;  // 190 false detections per view and frame on average
inline constexpr double kMaxNoise = 1000.0;              // mm or px
inline constexpr double kMaxBuiltinDurationS = 3600.0;

struct SynthOptions {
  std::string motion;           // a clip path, or builtin:walk|jog|jump|skip|wave|stretch
  std::string skeleton_path;    // the subject's ASF, for an AMC motion
  std::string units;            // --units for a BVH ("" = guess)
  std::string mapping_path;     // optional joint-mapping JSON
  std::string rig = "pear16";   // the only preset for now
  std::vector<int> views = {0, 4, 8, 12};
  double fps = 25.0;
  double detection_rate = 1.0;       // [0, 1]
  double false_positives_pct = 0.0;  // >= 0
  std::string clutter = "uniform";   // uniform | body
  double clutter_sigma_px = 40.0;
  double noise_mm = 0.0;             // >= 0
  double noise_px = 0.0;             // >= 0
  int frame_begin = 0;               // output frames [frame_begin, frame_end) at fps
  int frame_end = -1;                // -1 = to the end
  uint64_t seed = 1;
  std::string truth = "source";      // source | model
  double builtin_duration_s = 4.0;   // length of a built-in motion
  double margin_px = 16.0;           // rig fitting: every marker this far inside every image
  bool IsValid(std::string* error) const;
};

struct SynthSummary {
  int frames = 0;
  int views = 0;
  long true_detections = 0;
  long false_detections = 0;
  long missed = 0;           // dropped by detection_rate
  long outside_image = 0;    // not visible (outside the image or behind)
  double model_floor_mean_mm = -1;  // only for truth = model: fit residual
};

// Builds the take in memory. Throws InputError / UsageError for bad input.
Take Synthesize(const SynthOptions& options, SynthSummary* summary = nullptr);

// Parses "A:B" (either side may be empty) into [begin, end); -1 end = open.
void ParseFrameRange(const std::string& text, int* begin, int* end);

// The subject's calibration pose: every joint the body model does not move
// at the clip's mean local rotation (chordal mean; joints with fewer than
// three rotation channels: the circular mean of each angle), the rotations
// of the moved joints and the root at zero, and every position channel of a
// non-root joint at its clip mean (it is the bone, SOURCES.md's rule). This
// is the single frame of subject.bvh.
Eigen::VectorXd CalibrationFrame(const Skeleton& skeleton, const Motion& motion,
                                 const std::vector<int>& moved_joints);

}  // namespace swarmcap
