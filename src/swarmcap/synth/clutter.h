// The false detections of one view of one synthesised frame and the
// shuffle that unlabels the view's detections: shared by the clip
// synthesis (synthesize.h) and the synthesis from recorded markers
// (marker_synth.h), so both draw them alike.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "swarmcap/camera/camera.h"
#include "swarmcap/util/random.h"

namespace swarmcap {

// Appends `count` false detections to *pts (label -1 in *who): with
// clutter "body" (and at least one true projection) each near a random
// point of `near` (Gaussian, clutter_sigma_px per axis, clamped into the
// image), otherwise uniform in the image; then shuffles *pts and *who
// together (Fisher-Yates). Draws from *rng in that order.
void AddClutterAndShuffle(const Camera& cam, const std::string& clutter, double clutter_sigma_px,
                          const std::vector<Eigen::Vector2d>& near, int count, Rng* rng,
                          std::vector<Eigen::Vector2d>* pts, std::vector<int>* who);

}  // namespace swarmcap
