// The detection noise of a take, estimated from the take itself (issue 10
// part 2): the pixel sd per image axis of a detection about the projection
// of its marker, from which the tracker derives its kernel scale, gates and
// triangulation thresholds (tracker.h, TrackerOptions::noise_px;
// docs/LIKELIHOOD.md, "The noise model").
//
// Estimator. After each tracked frame, every model marker of the pose is
// projected into every view and paired with the nearest detection within
// gate_px; a marker is used when it pairs in at least min_views views (a
// confident match: seen where the pose puts it in several views). The
// frame's estimate is the median distance of those pairs divided by
// sqrt(2 ln 2) (the median of the distance of a 2-D Gaussian with sd sigma
// per axis is sigma sqrt(2 ln 2)) and multiplied by fit_factor, which
// undoes the part of the noise that the pose, fitted to the same
// detections, absorbs (measured, noise.cc). The median ignores any
// share under one half of wrong pairs (false positives, a neighbour's
// detection). The take's estimate is the median of the last `window`
// frames' estimates: deterministic, independent of threads, and it
// follows a noise that changes during the take.
#pragma once

#include <deque>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "swarmcap/likelihood/likelihood.h"

namespace swarmcap {

struct NoiseEstimatorOptions {
  double gate_px = 25.0;     // pairing radius, at least (grown to 6 x the estimate); > 0
  int min_views = 2;         // views a marker must pair in; >= 1
  int min_pairs = 8;         // a frame with fewer pairs adds nothing; >= 1
  int window = 25;           // frames of the running median; >= 1
  double fit_factor = 1.3;    // residual -> noise (the fit's share, see above); > 0
  bool IsValid(std::string* error) const;
};

// The frame's noise estimate (px, per axis) from the residuals of the pose
// whose markers are `markers` (3 x the model's markers, world); < 0 when fewer than
// min_pairs pairs were found. `gate_px` replaces options.gate_px when > 0.
double FrameNoisePx(const FrameObservations& obs, const Eigen::Matrix3Xd& markers,
                    const NoiseEstimatorOptions& options, double gate_px = -1.0);

class NoiseEstimator {
 public:
  explicit NoiseEstimator(const NoiseEstimatorOptions& options = {});
  // Adds the frame's residuals (FrameNoisePx with the gate grown to 6 x the
  // current estimate); returns the frame's estimate (< 0: none).
  double AddFrame(const FrameObservations& obs, const Eigen::Matrix3Xd& markers);
  // The running estimate (px); < 0 before any frame gave one.
  double px() const { return px_; }
  int frames() const { return frames_; }

 private:
  NoiseEstimatorOptions options_;
  std::deque<double> recent_;
  double px_ = -1.0;
  int frames_ = 0;
};

}  // namespace swarmcap
