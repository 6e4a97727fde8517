// The detections of one view of one synthesised frame: each marker's
// noisy projection, the false detections and the shuffle that unlabels
// them. Shared by the clip synthesis (synthesize.h) and the synthesis from
// recorded markers (marker_synth.h), so both draw them alike.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "swarmcap/camera/camera.h"
#include "swarmcap/util/random.h"

namespace swarmcap {

// One marker's random numbers in one view, drawn whatever happens (so that
// one setting does not shift the streams of the others): detected with
// probability detection_rate, then a 3-D and a 2-D standard normal.
struct MarkerDraws {
  bool detected = false;
  Eigen::Vector3d d3;
  Eigen::Vector2d d2;
};
MarkerDraws DrawMarker(double detection_rate, Rng* rng);

enum class DrawnDetection { kOutsideImage, kMissed, kDetected };

// The detection of the marker at world point x (metres) in the view of
// `proj` / `cam`: x moved by noise_m * d3, projected, moved by
// noise_px * d2 (pixels) into *px. kOutsideImage when that is behind the
// camera or outside the image, kMissed when the marker was not detected,
// else kDetected. *clean_visible says whether the clean projection of x
// (*clean) is in the image.
DrawnDetection DrawDetection(const CameraProjector& proj, const Camera& cam, const Eigen::Vector3d& x,
                             const MarkerDraws& draws, double noise_m, double noise_px, Eigen::Vector2d* clean,
                             bool* clean_visible, Eigen::Vector2d* px);

// Appends `count` false detections to *pts (label -1 in *who): with
// clutter "body" (and at least one true projection) each near a random
// point of `near` (Gaussian, clutter_sigma_px per axis, clamped into the
// image), otherwise uniform in the image; then shuffles *pts and *who
// together (Fisher-Yates). Draws from *rng in that order.
void AddClutterAndShuffle(const Camera& cam, const std::string& clutter, double clutter_sigma_px,
                          const std::vector<Eigen::Vector2d>& near, int count, Rng* rng,
                          std::vector<Eigen::Vector2d>* pts, std::vector<int>* who);

}  // namespace swarmcap
