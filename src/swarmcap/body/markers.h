// The 19 markers of swarmcap's body model: joint centres and limb ends, the
// set X = {x_1..x_M} of the paper (section II.C). Their order is fixed and
// is part of every file format that lists markers.
#pragma once

#include <array>
#include <string_view>

namespace swarmcap {

inline constexpr int kNumMarkers = 19;

inline constexpr std::array<std::string_view, kNumMarkers> kMarkerNames = {
    "pelvis",     "neck",    "head_top", "l_shoulder", "l_elbow", "l_wrist", "l_hand",
    "r_shoulder", "r_elbow", "r_wrist",  "r_hand",     "l_hip",   "l_knee",  "l_ankle",
    "l_toe",      "r_hip",   "r_knee",   "r_ankle",    "r_toe"};

// Marker indices, for code that names one marker.
enum MarkerId : int {
  kPelvis = 0, kNeck, kHeadTop,
  kLShoulder, kLElbow, kLWrist, kLHand,
  kRShoulder, kRElbow, kRWrist, kRHand,
  kLHip, kLKnee, kLAnkle, kLToe,
  kRHip, kRKnee, kRAnkle, kRToe,
};

// The marker's name; index must be in [0, kNumMarkers).
std::string_view MarkerName(int index);

// The index of a marker name (exact, lower case), -1 when unknown.
int MarkerIndex(std::string_view name);

}  // namespace swarmcap
