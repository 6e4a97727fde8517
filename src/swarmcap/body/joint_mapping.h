// Which joints of a source skeleton define swarmcap's 19 markers and which
// of them the 45-parameter body model rotates.
//
// A mapping has 19 keys (kMappingKeys), one per marker, in marker order.
// A plain key (pelvis, neck, l_shoulder, l_elbow, l_wrist, l_hip, l_knee,
// l_ankle and their r_ mirror)
// names the source joint whose ORIGIN is that marker; it is also the joint
// that the model rotates there. An *_end key (head_end, l_hand_end,
// l_toe_end, r_...) names the source joint whose END point
// (Skeleton::JointEnd) is the marker head_top / l_hand / l_toe / ...
//
// A mapping comes from, in this order of preference:
//  1. a built-in table for a known family (SOURCES.md "Marker definitions"):
//     "cmu" (CMU BVH, cgspeed names; also the built-in skeleton),
//     "cmu-asf" (CMU ASF/AMC), "accad" (ACCAD Female1), "cmumrl" (MRL);
//  2. a name heuristic for common conventions (LeftUpLeg/RightForeArm,
//     UpperArm_L/LowerLeg_R, thigh.L, lfemur/rhumerus, mixamorig:*,
//     "Bip01 L Thigh"; case-insensitive);
//  3. a JSON file {"pelvis": "Hips", "l_hand_end": "LeftHand", ...} whose
//     keys override the automatic choice one by one (keys starting with '_'
//     are ignored, so "_comment" is allowed); method is then "file:PATH"
//     even when the file names only some keys.
#pragma once

#include <array>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "swarmcap/body/markers.h"
#include "swarmcap/body/skeleton.h"

namespace swarmcap {

inline constexpr int kNumMappingKeys = kNumMarkers;
inline constexpr std::array<std::string_view, kNumMappingKeys> kMappingKeys = {
    "pelvis",     "neck",      "head_end",  "l_shoulder", "l_elbow", "l_wrist",
    "l_hand_end", "r_shoulder", "r_elbow",  "r_wrist",    "r_hand_end", "l_hip",
    "l_knee",     "l_ankle",   "l_toe_end", "r_hip",      "r_knee",  "r_ankle",
    "r_toe_end"};

// True for head_end, l_hand_end, ... (the marker is the joint's end point).
bool IsEndKey(std::string_view key);
// The marker (markers.h index) a mapping key defines, which is also the
// key's index in kMappingKeys; -1 for an unknown key.
int MappingKeyMarker(std::string_view key);
// The mapping key that defines a marker (e.g. "l_hand_end" for l_hand).
std::string_view MarkerMappingKey(int marker);

struct JointMapping {
  // key (kMappingKeys) -> source joint name.
  std::map<std::string, std::string> source;
  // "table:cmu", "table:cmu-asf", "table:accad", "table:cmumrl",
  // "heuristic", or "file:PATH".
  std::string method;
};

// The built-in table families, in the order they are tried.
const std::vector<std::string>& MappingTableFamilies();

// The built-in table of a family (all 19 keys), without checking a skeleton.
// Throws std::out_of_range for an unknown family.
const std::map<std::string, std::string>& MappingTable(const std::string& family);

// The name heuristic: every key it can resolve on `skeleton` (possibly not
// all of them). Keys in `fixed` (key -> joint name) are taken as given and
// anchor the searches below them (an elbow is looked for below the
// shoulder). method = "heuristic".
JointMapping HeuristicMapping(const Skeleton& skeleton,
                              const std::map<std::string, std::string>& fixed = {});

// Reads a mapping file (keys checked against kMappingKeys, values must be
// joints of `skeleton`). Throws InputError naming file, line and key.
std::map<std::string, std::string> ReadMappingFile(const std::string& path,
                                                   const Skeleton& skeleton);

// Everything that keeps `mapping` from defining the body model on
// `skeleton`; empty when it is usable. Checks: every key present, every
// joint exists, *_end joints have an end point, the 14 rotating joints are
// distinct and form the model's tree (elbow below shoulder, ... each limb
// root and the neck below the pelvis), and each end marker hangs below the
// joint that should carry it (hand below wrist, toe below ankle, head top
// below neck) with no other model joint in between.
std::vector<std::string> MappingProblems(const Skeleton& skeleton, const JointMapping& mapping);

// Keys of kMappingKeys that `mapping` lacks, in kMappingKeys order.
std::vector<std::string> MissingMappingKeys(const JointMapping& mapping);

// The mapping for a skeleton: the first built-in table that fits, else the
// heuristic, with a mapping file's keys (when given) overriding either.
// Throws InputError naming ALL missing keys and the skeleton's joint names
// when some key cannot be resolved, or the problems of MappingProblems.
JointMapping MapSkeleton(const Skeleton& skeleton, const std::string& mapping_json_path = "");

}  // namespace swarmcap
