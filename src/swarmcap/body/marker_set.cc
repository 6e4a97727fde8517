#include "swarmcap/body/marker_set.h"

#include <map>
#include <set>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "swarmcap/body/body_model.h"
#include "swarmcap/body/json_file.h"
#include "swarmcap/body/markers.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/json.h"

namespace swarmcap {
namespace {

struct Row {
  const char* label;
  const char* segment;
  double x, y, z;  // metres: x left, y up, z forward, from the segment's joint
};

// One side's rows are written for the left ("L" labels, x > 0); the right
// side is added with x negated. Rows with a centre label (no side) are
// written once.
std::vector<MarkerSetEntry> Expand(std::initializer_list<Row> centre, std::initializer_list<Row> left) {
  std::vector<MarkerSetEntry> out;
  for (const Row& r : centre) out.push_back({r.label, r.segment, "", Eigen::Vector3d(r.x, r.y, r.z)});
  for (const char side : {'L', 'R'}) {
    for (const Row& r : left) {
      std::string label = r.label;
      std::string segment = r.segment;
      if (side == 'R') {
        label[0] = 'R';
        if (segment.rfind("l_", 0) == 0) segment[0] = 'r';
      }
      out.push_back({label, segment, "", Eigen::Vector3d(side == 'L' ? r.x : -r.x, r.y, r.z)});
    }
  }
  return out;
}

// Marker rows shared by the sets below (Plug-in Gait names).
const std::vector<Row> kHead = {
    {"LFHD", "neck", 0.07, 0.20, 0.08}, {"LBHD", "neck", 0.07, 0.18, -0.08}};
const std::vector<Row> kArmPig = {
    {"LSHO", "pelvis", 0.18, 0.47, 0.0},    {"LUPA", "l_shoulder", 0.05, -0.15, -0.02},
    {"LELB", "l_shoulder", 0.03, -0.29, -0.03}, {"LFRM", "l_elbow", 0.04, -0.14, 0.0},
    {"LWRA", "l_elbow", 0.03, -0.25, 0.03}, {"LWRB", "l_elbow", -0.02, -0.25, -0.03},
    {"LFIN", "l_wrist", 0.01, -0.08, 0.0}};

std::vector<MarkerSetEntry> Virtual19() {
  std::vector<MarkerSetEntry> out;
  for (int i = 0; i < kNumMarkers; ++i) {
    const std::string name(MarkerName(i));
    MarkerSetEntry e{name, name, "", Eigen::Vector3d::Zero()};
    if (name == "head_top") e = {name, "neck", "", Eigen::Vector3d(0, 0.25, 0)};
    if (name == "l_hand" || name == "r_hand") e = {name, name[0] == 'l' ? "l_wrist" : "r_wrist", "", Eigen::Vector3d(0, -0.08, 0)};
    if (name == "l_toe" || name == "r_toe") e = {name, name[0] == 'l' ? "l_ankle" : "r_ankle", "", Eigen::Vector3d(0, -0.06, 0.14)};
    out.push_back(e);
  }
  return out;
}

// Vicon Plug-in Gait full body (39 markers; the shared walk).
std::vector<MarkerSetEntry> PlugInGait() {
  std::vector<Row> left(kHead);
  for (const Row& r : kArmPig) left.push_back(r);
  for (const Row& r : std::initializer_list<Row>{{"LASI", "pelvis", 0.12, 0.05, 0.10},
                                                 {"LPSI", "pelvis", 0.05, 0.07, -0.12},
                                                 {"LTHI", "l_hip", 0.08, -0.20, 0.02},
                                                 {"LKNE", "l_hip", 0.06, -0.42, 0.0},
                                                 {"LTIB", "l_knee", 0.05, -0.20, 0.02},
                                                 {"LANK", "l_knee", 0.04, -0.42, 0.0},
                                                 {"LHEE", "l_ankle", 0.0, -0.04, -0.06},
                                                 {"LTOE", "l_ankle", 0.0, -0.06, 0.14}}) {
    left.push_back(r);
  }
  std::vector<MarkerSetEntry> out;
  for (const Row& r : std::initializer_list<Row>{{"C7", "pelvis", 0, 0.50, -0.08},
                                                 {"T10", "pelvis", 0, 0.30, -0.12},
                                                 {"CLAV", "pelvis", 0, 0.45, 0.08},
                                                 {"STRN", "pelvis", 0, 0.33, 0.12},
                                                 {"RBAK", "pelvis", -0.08, 0.38, -0.12}}) {
    out.push_back({r.label, r.segment, "", Eigen::Vector3d(r.x, r.y, r.z)});
  }
  for (const char side : {'L', 'R'}) {
    for (const Row& r : left) {
      std::string label = r.label, segment = r.segment;
      if (side == 'R') {
        label[0] = 'R';
        if (segment.rfind("l_", 0) == 0) segment[0] = 'r';
      }
      out.push_back({label, segment, "", Eigen::Vector3d(side == 'L' ? r.x : -r.x, r.y, r.z)});
    }
  }
  return out;
}

// CMU's 41 markers (the shared CMU trial): Plug-in Gait's upper body with
// RBAC, waist markers instead of ASIS/PSIS, a shin marker and MT5.
std::vector<MarkerSetEntry> Cmu41() {
  std::vector<MarkerSetEntry> out = Expand({{"C7", "pelvis", 0, 0.50, -0.08},
                                           {"T10", "pelvis", 0, 0.30, -0.12},
                                           {"CLAV", "pelvis", 0, 0.45, 0.08},
                                           {"STRN", "pelvis", 0, 0.33, 0.12},
                                           {"RBAC", "pelvis", -0.08, 0.38, -0.12}},
                                          {{"LFHD", "neck", 0.07, 0.20, 0.08},
                                           {"LBHD", "neck", 0.07, 0.18, -0.08},
                                           {"LSHO", "pelvis", 0.18, 0.47, 0.0},
                                           {"LUPA", "l_shoulder", 0.05, -0.15, -0.02},
                                           {"LELB", "l_shoulder", 0.03, -0.29, -0.03},
                                           {"LFRM", "l_elbow", 0.04, -0.14, 0.0},
                                           {"LWRA", "l_elbow", 0.03, -0.25, 0.03},
                                           {"LWRB", "l_elbow", -0.02, -0.25, -0.03},
                                           {"LFIN", "l_wrist", 0.01, -0.08, 0.0},
                                           {"LFWT", "pelvis", 0.12, 0.07, 0.10},
                                           {"LBWT", "pelvis", 0.07, 0.09, -0.12},
                                           {"LTHI", "l_hip", 0.08, -0.20, 0.02},
                                           {"LKNE", "l_hip", 0.06, -0.42, 0.0},
                                           {"LSHN", "l_knee", 0.03, -0.20, 0.05},
                                           {"LANK", "l_knee", 0.04, -0.42, 0.0},
                                           {"LHEE", "l_ankle", 0.0, -0.04, -0.06},
                                           {"LTOE", "l_ankle", 0.0, -0.06, 0.14},
                                           {"LMT5", "l_ankle", 0.04, -0.06, 0.10}});
  return out;
}

// The 53 markers of the shared squat (its VSK names the segments).
std::vector<MarkerSetEntry> Squat53() {
  return Expand({{"ARIEL", "neck", 0, 0.26, 0.0},
                 {"C7", "pelvis", 0, 0.50, -0.08},
                 {"T10", "pelvis", 0, 0.30, -0.12},
                 {"CLAV", "pelvis", 0, 0.45, 0.08},
                 {"STRN", "pelvis", 0, 0.33, 0.12}},
                {{"LFHD", "neck", 0.07, 0.20, 0.08},
                 {"LBHD", "neck", 0.07, 0.18, -0.08},
                 {"LFSH", "pelvis", 0.17, 0.46, 0.04},
                 {"LBSH", "pelvis", 0.17, 0.46, -0.05},
                 {"LUPA", "l_shoulder", 0.05, -0.15, -0.02},
                 {"LELB", "l_shoulder", 0.04, -0.29, -0.01},
                 {"LIEL", "l_shoulder", -0.04, -0.29, -0.01},
                 {"LOWR", "l_elbow", 0.03, -0.25, 0.0},
                 {"LIWR", "l_elbow", -0.03, -0.25, 0.0},
                 {"LWRE", "l_elbow", 0.0, -0.26, -0.02},
                 {"LIHAND", "l_wrist", -0.03, -0.07, 0.0},
                 {"LOHAND", "l_wrist", 0.03, -0.07, 0.0},
                 {"LFWT", "pelvis", 0.11, 0.09, 0.10},
                 {"LMWT", "pelvis", 0.16, 0.08, 0.0},
                 {"LBWT", "pelvis", 0.12, 0.07, -0.13},
                 {"LHIP", "l_hip", 0.09, -0.05, 0.0},
                 {"LKNE", "l_hip", 0.05, -0.40, 0.0},
                 {"LKNI", "l_hip", -0.05, -0.40, 0.0},
                 {"LSHN", "l_knee", 0.03, -0.20, 0.05},
                 {"LANK", "l_knee", 0.04, -0.35, 0.0},
                 {"LHEL", "l_ankle", 0.0, -0.04, -0.06},
                 {"LMT5", "l_ankle", 0.03, -0.06, 0.15},
                 {"LMT1", "l_ankle", -0.03, -0.06, 0.15},
                 {"LTOE", "l_ankle", 0.0, -0.05, 0.20}});
}

void CheckSet(const MarkerSet& set, const std::string& file) {
  std::set<std::string> seen;
  std::set<std::string> joints;
  for (int j = 0; j < kNumModelJoints; ++j) joints.emplace(ModelJointName(j));
  for (const auto& m : set.markers) {
    if (m.label.empty()) throw InputError(file, 0, "markers", "a marker without a label");
    if (!seen.insert(m.label).second) throw InputError(file, 0, m.label, "label listed twice");
    if (!m.segment.empty() && !joints.count(m.segment)) {
      throw InputError(file, 0, m.label, fmt::format("segment '{}' is not a model joint (pelvis, l_shoulder, ...)",
                                                     m.segment));
    }
    if (!m.offset_m.allFinite()) throw InputError(file, 0, m.label, "offset is not finite");
  }
}

}  // namespace

int MarkerSet::Find(std::string_view label) const {
  const size_t colon = label.rfind(':');
  if (colon != std::string_view::npos) label = label.substr(colon + 1);
  for (size_t i = 0; i < markers.size(); ++i) {
    if (markers[i].label == label) return static_cast<int>(i);
  }
  return -1;
}

std::vector<std::string> BuiltinMarkerSetNames() { return {"virtual19", "plug-in-gait", "cmu41", "squat53"}; }

MarkerSet BuiltinMarkerSet(std::string_view name) {
  MarkerSet set;
  set.name = std::string(name);
  set.source = "builtin";
  if (name == "virtual19") {
    set.markers = Virtual19();
  } else if (name == "plug-in-gait") {
    set.markers = PlugInGait();
  } else if (name == "cmu41") {
    set.markers = Cmu41();
  } else if (name == "squat53") {
    set.markers = Squat53();
  } else {
    std::string known;
    for (const auto& n : BuiltinMarkerSetNames()) known += (known.empty() ? "" : ", ") + n;
    throw UsageError(fmt::format("unknown marker set '{}' (built in: {}; or a .json/.vsk file)", name, known));
  }
  CheckSet(set, "builtin:" + set.name);
  return set;
}

MarkerSet ParseMarkerSetJson(const std::string& text, const std::string& file) {
  const nlohmann::json j = ParseJson(text, file);
  if (!j.is_object() || j.value("format", "") != "swarmcap-markerset") {
    throw InputError(file, 0, "format", "expected \"swarmcap-markerset\"");
  }
  if (j.value("units", "metres") != "metres") throw InputError(file, 0, "units", "expected \"metres\"");
  if (!j.contains("markers") || !j["markers"].is_array()) throw InputError(file, 0, "markers", "expected an array");
  MarkerSet set;
  set.name = j.value("name", "");
  set.source = file;
  for (const auto& m : j["markers"]) {
    MarkerSetEntry e;
    if (!m.is_object() || !m.contains("label") || !m["label"].is_string()) {
      throw InputError(file, internal::LineOfKey(text, "label"), "markers", "every marker needs a \"label\"");
    }
    e.label = m["label"].get<std::string>();
    const int line = internal::LineOfKey(text, e.label);
    if (m.contains("segment")) {
      if (!m["segment"].is_string()) throw InputError(file, line, e.label, "segment must be a string");
      e.segment = m["segment"].get<std::string>();
    }
    if (m.contains("source_segment") && m["source_segment"].is_string()) {
      e.source_segment = m["source_segment"].get<std::string>();
    }
    if (m.contains("offset")) {
      const auto& o = m["offset"];
      if (!o.is_array() || o.size() != 3 || !o[0].is_number() || !o[1].is_number() || !o[2].is_number()) {
        throw InputError(file, line, e.label, "offset must be [x, y, z] (metres)");
      }
      e.offset_m = Eigen::Vector3d(o[0].get<double>(), o[1].get<double>(), o[2].get<double>());
    }
    set.markers.push_back(std::move(e));
  }
  CheckSet(set, file);
  return set;
}

MarkerSet ReadMarkerSetJson(const std::string& path) {
  std::string text;
  internal::ReadJsonFile(path, &text);
  return ParseMarkerSetJson(text, path);
}

std::string MarkerSetToJson(const MarkerSet& set) {
  nlohmann::ordered_json j;
  j["format"] = "swarmcap-markerset";
  j["version"] = 1;
  j["name"] = set.name;
  j["units"] = "metres";
  nlohmann::ordered_json markers = nlohmann::ordered_json::array();
  for (const auto& m : set.markers) {
    nlohmann::ordered_json e;
    e["label"] = m.label;
    e["segment"] = m.segment;
    if (!m.source_segment.empty()) e["source_segment"] = m.source_segment;
    e["offset"] = {m.offset_m.x(), m.offset_m.y(), m.offset_m.z()};
    markers.push_back(e);
  }
  j["markers"] = markers;
  return j.dump(2) + "\n";
}

std::string ModelSegmentOfViconSegment(std::string_view s) {
  static const std::map<std::string, std::string, std::less<>> kMap = {
      {"Hips", "pelvis"},          {"Pelvis", "pelvis"},          {"Spine", "pelvis"},
      {"Spine1", "pelvis"},        {"Thorax", "pelvis"},          {"Neck", "neck"},
      {"Head", "neck"},            {"LeftShoulder", "pelvis"},    {"RightShoulder", "pelvis"},
      {"LeftArm", "l_shoulder"},   {"RightArm", "r_shoulder"},    {"LeftForeArm", "l_elbow"},
      {"RightForeArm", "r_elbow"}, {"LeftHand", "l_wrist"},       {"RightHand", "r_wrist"},
      {"LeftUpLeg", "l_hip"},      {"RightUpLeg", "r_hip"},       {"LeftLeg", "l_knee"},
      {"RightLeg", "r_knee"},      {"LeftFoot", "l_ankle"},       {"RightFoot", "r_ankle"},
      {"LeftToe", "l_ankle"},      {"RightToe", "r_ankle"},       {"L_Femur", "l_hip"},
      {"R_Femur", "r_hip"},        {"L_Tibia", "l_knee"},         {"R_Tibia", "r_knee"},
      {"L_Foot", "l_ankle"},       {"R_Foot", "r_ankle"},         {"L_Toe", "l_ankle"},
      {"R_Toe", "r_ankle"},        {"L_Humerus", "l_shoulder"},   {"R_Humerus", "r_shoulder"},
      {"L_Radius", "l_elbow"},     {"R_Radius", "r_elbow"},       {"L_Hand", "l_wrist"},
      {"R_Hand", "r_wrist"},       {"L_Collar", "pelvis"},        {"R_Collar", "pelvis"}};
  auto it = kMap.find(s);
  return it == kMap.end() ? std::string() : it->second;
}

MarkerSet BestBuiltinMarkerSet(const std::vector<std::string>& labels) {
  MarkerSet best;
  int best_count = -1;
  for (const std::string& name : BuiltinMarkerSetNames()) {
    MarkerSet set = BuiltinMarkerSet(name);
    int count = 0;
    for (const std::string& label : labels) count += set.Find(label) >= 0;
    if (count > best_count) {
      best_count = count;
      best = std::move(set);
    }
  }
  return best;
}

}  // namespace swarmcap
