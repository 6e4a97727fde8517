// The 19 markers of swarmcap's body model: joint centres and limb ends, the
// set X = {x_1..x_M} of the paper (section II.C). Their order is fixed and
// is part of every file format that lists markers.
#pragma once

#include <array>
#include <string_view>
#include <utility>

namespace swarmcap {

inline constexpr int kNumMarkers = 19;
// The most markers a body model carries (BodyModel::WithMarkers: a
// calibrated subject's skin markers, 39-60 in practice); fixed-size scratch
// of the likelihoods and the quality record is this large.
inline constexpr int kMaxMarkers = 128;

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

// The 18 segments of the stick figure, a tree over the 19 markers: pelvis to
// neck to head top, neck to each shoulder, elbow, wrist and hand, pelvis to
// each hip, knee, ankle and toe. The pictures of `swarmcap render` and the
// page of `swarmcap view` draw these.
inline constexpr int kNumBones = 18;
inline constexpr std::array<std::pair<int, int>, kNumBones> kSkeletonBones = {{
    {kPelvis, kNeck},         {kNeck, kHeadTop},
    {kNeck, kLShoulder},      {kLShoulder, kLElbow}, {kLElbow, kLWrist}, {kLWrist, kLHand},
    {kNeck, kRShoulder},      {kRShoulder, kRElbow}, {kRElbow, kRWrist}, {kRWrist, kRHand},
    {kPelvis, kLHip},         {kLHip, kLKnee},       {kLKnee, kLAnkle},  {kLAnkle, kLToe},
    {kPelvis, kRHip},         {kRHip, kRKnee},       {kRKnee, kRAnkle},  {kRAnkle, kRToe},
}};

// The marker's name; index must be in [0, kNumMarkers).
std::string_view MarkerName(int index);

// The index of a marker name (exact, lower case), -1 when unknown.
int MarkerIndex(std::string_view name);

}  // namespace swarmcap
