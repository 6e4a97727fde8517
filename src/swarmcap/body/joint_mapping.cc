#include "swarmcap/body/joint_mapping.h"

#include <algorithm>
#include <cctype>
#include <initializer_list>
#include <optional>
#include <set>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "swarmcap/body/json_file.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap {
namespace {

using Table = std::map<std::string, std::string>;

// Builds a full table from the left-side names; the right side is derived by
// `mirror` (a function from a left name to its right name).
template <typename Mirror>
Table MakeTable(const std::string& pelvis, const std::string& neck, const std::string& head,
                const std::array<std::string, 8>& left, Mirror mirror) {
  // left = shoulder, elbow, wrist, hand_end, hip, knee, ankle, toe_end.
  static const std::array<const char*, 8> kLimbKeys = {
      "shoulder", "elbow", "wrist", "hand_end", "hip", "knee", "ankle", "toe_end"};
  Table t;
  t["pelvis"] = pelvis;
  t["neck"] = neck;
  t["head_end"] = head;
  for (int i = 0; i < 8; ++i) {
    t[std::string("l_") + kLimbKeys[i]] = left[i];
    t[std::string("r_") + kLimbKeys[i]] = mirror(left[i]);
  }
  return t;
}

std::string MirrorLeftRight(const std::string& s) {  // "LeftArm" -> "RightArm"
  SWARMCAP_CHECK(StartsWith(s, "Left"));
  return "Right" + s.substr(4);
}
std::string MirrorLr(const std::string& s) {  // "lfemur" -> "rfemur"
  SWARMCAP_CHECK(!s.empty() && s[0] == 'l');
  return "r" + s.substr(1);
}

const std::map<std::string, Table>& Tables() {
  static const std::map<std::string, Table> kTables = {
      {"cmu", MakeTable("Hips", "Neck", "Head",
                        {"LeftArm", "LeftForeArm", "LeftHand", "LeftHandIndex1", "LeftUpLeg",
                         "LeftLeg", "LeftFoot", "LeftToeBase"},
                        MirrorLeftRight)},
      {"cmu-asf", MakeTable("root", "lowerneck", "head",
                            {"lhumerus", "lradius", "lwrist", "lfingers", "lfemur", "ltibia",
                             "lfoot", "ltoes"},
                            MirrorLr)},
      {"accad", MakeTable("Hips", "Neck", "Head",
                          {"LeftArm", "LeftForeArm", "LeftHand", "LeftHand", "LeftUpLeg",
                           "LeftLeg", "LeftFoot", "LeftToeBase"},
                          MirrorLeftRight)},
      {"cmumrl", MakeTable("pelvis", "head", "head",
                           {"lhumerus", "lradius", "lhand", "lhand", "lfemur", "ltibia", "lfoot",
                            "ltoes"},
                           MirrorLr)},
  };
  return kTables;
}

// Model joints (the plain keys) and the key of their model parent.
struct TreeEdge {
  const char* key;
  const char* parent;
};
constexpr TreeEdge kModelTree[] = {
    {"neck", "pelvis"},       {"l_shoulder", "pelvis"}, {"l_elbow", "l_shoulder"},
    {"l_wrist", "l_elbow"},   {"r_shoulder", "pelvis"}, {"r_elbow", "r_shoulder"},
    {"r_wrist", "r_elbow"},   {"l_hip", "pelvis"},      {"l_knee", "l_hip"},
    {"l_ankle", "l_knee"},    {"r_hip", "pelvis"},      {"r_knee", "r_hip"},
    {"r_ankle", "r_knee"},
};
// End keys and the plain key of the model joint that carries their marker.
constexpr TreeEdge kEndCarrier[] = {
    {"head_end", "neck"},     {"l_hand_end", "l_wrist"}, {"r_hand_end", "r_wrist"},
    {"l_toe_end", "l_ankle"}, {"r_toe_end", "r_ankle"},
};

std::string JoinNames(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) {
    if (!out.empty()) out += ", ";
    out += n;
  }
  return out;
}

std::string SkeletonJointList(const Skeleton& s) {
  std::vector<std::string> names;
  names.reserve(s.joints.size());
  for (const auto& j : s.joints) names.push_back(j.name);
  return JoinNames(names);
}

bool IsDescendantOrSelf(const Skeleton& s, int joint, int ancestor) {
  for (int j = joint; j >= 0; j = s.joints[j].parent) {
    if (j == ancestor) return true;
  }
  return false;
}

// ---- name heuristic -------------------------------------------------------

enum Side { kNone = 0, kLeft = 1, kRight = 2 };

struct NameInfo {
  Side side = kNone;
  std::string base;  // lower case, no separators, no side, no namespace
};

bool IsLimbWord(std::string_view w) {
  static const std::set<std::string, std::less<>> kWords = {
      "femur", "tibia", "foot", "toes", "toe", "humerus", "radius", "wrist", "hand",
      "fingers", "thumb", "clavicle", "hipjoint", "shoulder", "elbow", "knee", "ankle", "hip",
      "upleg", "leg", "arm", "forearm", "uparm", "upperarm", "lowerarm", "thigh", "shin",
      "calf", "heel", "collar", "ulna"};
  return kWords.count(w) > 0;
}

bool IsNamespaceToken(const std::string& t) {
  if (StartsWith(t, "mixamorig")) return true;
  if (t == "bip" || t == "bip01" || t == "bip001" || t == "def" || t == "org" || t == "mch") {
    return true;
  }
  if (StartsWith(t, "character")) {
    return std::all_of(t.begin() + 9, t.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); });
  }
  return false;
}

NameInfo ParseJointName(std::string_view name) {
  if (auto colon = name.rfind(':'); colon != std::string_view::npos) name = name.substr(colon + 1);
  std::vector<std::string> tokens;
  std::string cur;
  auto flush = [&] {
    if (!cur.empty()) tokens.push_back(cur);
    cur.clear();
  };
  const size_t n = name.size();
  for (size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(name[i]);
    if (!std::isalnum(c)) {
      flush();
      continue;
    }
    if (std::isupper(c) && !cur.empty() && i > 0) {
      const auto prev = static_cast<unsigned char>(name[i - 1]);
      const bool next_lower = i + 1 < n && std::islower(static_cast<unsigned char>(name[i + 1]));
      if (std::islower(prev) || std::isdigit(prev) || (std::isupper(prev) && next_lower)) flush();
    }
    cur.push_back(static_cast<char>(std::tolower(c)));
  }
  flush();
  tokens.erase(std::remove_if(tokens.begin(), tokens.end(), IsNamespaceToken), tokens.end());

  NameInfo info;
  for (auto it = tokens.begin(); it != tokens.end(); ++it) {
    if (*it == "left" || *it == "l") {
      info.side = kLeft;
    } else if (*it == "right" || *it == "r") {
      info.side = kRight;
    } else {
      continue;
    }
    tokens.erase(it);
    break;
  }
  // Glued prefixes: "leftupleg" (all one case), "lfemur" (ASF).
  if (info.side == kNone && !tokens.empty()) {
    for (const auto& [word, side] : {std::pair<std::string_view, Side>{"left", kLeft}, {"right", kRight}}) {
      if (tokens[0].size() > word.size() && StartsWith(tokens[0], word)) {
        info.side = side;
        tokens[0].erase(0, word.size());
        break;
      }
    }
  }
  if (info.side == kNone && !tokens.empty() && tokens[0].size() > 1 &&
      (tokens[0][0] == 'l' || tokens[0][0] == 'r') && IsLimbWord(std::string_view(tokens[0]).substr(1))) {
    info.side = tokens[0][0] == 'l' ? kLeft : kRight;
    tokens[0].erase(0, 1);
  }
  for (const auto& t : tokens) info.base += t;
  // Leading zeros of numbers go: "index.01" and "Neck01" read as index1, neck1.
  std::string base;
  const std::string& raw = info.base;
  auto digit = [&](size_t i) { return i < raw.size() && std::isdigit(static_cast<unsigned char>(raw[i])); };
  for (size_t i = 0; i < raw.size(); ++i) {
    if (raw[i] == '0' && (i == 0 || !digit(i - 1)) && digit(i + 1)) {
      while (raw[i] == '0' && digit(i + 1)) ++i;
    }
    base.push_back(raw[i]);
  }
  info.base = std::move(base);
  return info;
}

class Heuristic {
 public:
  explicit Heuristic(const Skeleton& s) : s_(s) {
    info_.reserve(s.joints.size());
    for (const auto& j : s.joints) info_.push_back(ParseJointName(j.name));
  }

  // The first joint (by priority of `bases`, then joint order) with that side
  // and base, below `within` (strictly, unless `or_self`), with an end point
  // when `need_end`. -1 when none.
  int Find(Side side, std::initializer_list<std::string_view> bases, int within, bool or_self,
           bool need_end) const {
    for (std::string_view b : bases) {
      for (size_t j = 0; j < s_.joints.size(); ++j) {
        if (Accept(static_cast<int>(j), side, within, or_self, need_end) && info_[j].base == b) {
          return static_cast<int>(j);
        }
      }
    }
    return -1;
  }

  // As Find, matching a base prefix (and not the suffix "end").
  int FindPrefix(Side side, std::string_view prefix, int within, bool need_end) const {
    for (size_t j = 0; j < s_.joints.size(); ++j) {
      const std::string& b = info_[j].base;
      if (Accept(static_cast<int>(j), side, within, true, need_end) && StartsWith(b, prefix) &&
          !(b.size() >= 3 && b.compare(b.size() - 3, 3, "end") == 0)) {
        return static_cast<int>(j);
      }
    }
    return -1;
  }

  bool HasEnd(int j) const { return j >= 0 && s_.JointEnd(j).has_value(); }

 private:
  bool Accept(int j, Side side, int within, bool or_self, bool need_end) const {
    if (info_[j].side != side) return false;
    if (within >= 0) {
      if (!IsDescendantOrSelf(s_, j, within)) return false;
      if (!or_self && j == within) return false;
    }
    return !need_end || HasEnd(j);
  }

  const Skeleton& s_;
  std::vector<NameInfo> info_;
};

}  // namespace

bool IsEndKey(std::string_view key) {
  return key.size() > 4 && key.substr(key.size() - 4) == "_end";
}

int MappingKeyMarker(std::string_view key) {
  for (int i = 0; i < kNumMappingKeys; ++i) {
    if (kMappingKeys[i] == key) return i;
  }
  return -1;
}

std::string_view MarkerMappingKey(int marker) {
  SWARMCAP_CHECK(marker >= 0 && marker < kNumMappingKeys);
  return kMappingKeys[marker];
}

const std::vector<std::string>& MappingTableFamilies() {
  static const std::vector<std::string> kFamilies = {"cmu", "cmu-asf", "accad", "cmumrl"};
  return kFamilies;
}

const std::map<std::string, std::string>& MappingTable(const std::string& family) {
  return Tables().at(family);
}

JointMapping HeuristicMapping(const Skeleton& skeleton,
                              const std::map<std::string, std::string>& fixed) {
  JointMapping m;
  m.method = "heuristic";
  if (skeleton.joints.empty()) return m;
  const Heuristic h(skeleton);
  // Records the choice for `key`; a fixed choice wins (and anchors the
  // searches below it).
  auto set = [&](const std::string& key, int joint) {
    if (auto it = fixed.find(key); it != fixed.end()) joint = skeleton.FindJoint(it->second);
    if (joint >= 0) m.source[key] = skeleton.joints[joint].name;
    return joint;
  };

  int pelvis = h.Find(kNone, {"hips", "pelvis", "hip", "root"}, -1, true, false);
  if (pelvis < 0) pelvis = 0;  // the skeleton's root
  pelvis = set("pelvis", pelvis);

  int neck = h.Find(kNone, {"neck", "lowerneck", "neck1", "neckbase"}, pelvis, false, false);
  if (neck < 0) neck = h.Find(kNone, {"head"}, pelvis, false, false);  // MRL: neck = head origin
  neck = set("neck", neck);
  if (neck >= 0) {
    int head = h.Find(kNone, {"head"}, neck, true, true);
    if (head < 0) head = h.Find(kNone, {"headtop", "headtopend", "headend"}, neck, false, true);
    set("head_end", head);
  } else {
    set("head_end", -1);
  }

  for (Side side : {kLeft, kRight}) {
    const std::string p = side == kLeft ? "l_" : "r_";
    const int shoulder =
        set(p + "shoulder",
            h.Find(side, {"upperarm", "humerus", "arm", "uparm", "shoulder"}, pelvis, false, false));
    const int elbow =
        set(p + "elbow", shoulder < 0 ? -1 : h.Find(side, {"forearm", "lowerarm", "radius", "elbow",
                                                      "lowarm", "ulna"},
                                               shoulder, false, false));
    const int wrist =
        set(p + "wrist", elbow < 0 ? -1 : h.Find(side, {"wrist", "hand"}, elbow, false, false));
    int hand = -1;
    if (wrist >= 0) {
      hand = h.Find(side,
                    {"handindex1", "fingers", "index1", "finger1", "handmiddle1", "middle1",
                     "finger", "fingerbase", "hand"},
                    wrist, true, true);
      if (hand < 0 && h.HasEnd(wrist)) hand = wrist;
    }
    set(p + "hand_end", hand);
    const int hip = set(p + "hip", h.Find(side, {"upleg", "upperleg", "thigh", "femur", "hip", "uleg"},
                                         pelvis, false, false));
    const int knee =
        set(p + "knee", hip < 0 ? -1 : h.Find(side, {"leg", "lowerleg", "shin", "calf", "tibia", "knee",
                                                "lowleg", "loleg"},
                                         hip, false, false));
    const int ankle =
        set(p + "ankle", knee < 0 ? -1 : h.Find(side, {"foot", "ankle"}, knee, false, false));
    int toe = -1;
    if (ankle >= 0) {
      toe = h.Find(side, {"toebase", "toes", "toe", "ball", "toe0", "toe1"}, ankle, true, true);
      if (toe < 0) toe = h.FindPrefix(side, "toe", ankle, true);
      if (toe < 0 && h.HasEnd(ankle)) toe = ankle;
    }
    set(p + "toe_end", toe);
  }
  return m;
}

std::map<std::string, std::string> ReadMappingFile(const std::string& path,
                                                   const Skeleton& skeleton) {
  std::string text;
  const nlohmann::json doc = internal::ReadJsonFile(path, &text);
  if (!doc.is_object()) {
    throw InputError(path, 1, "", "expected a JSON object {\"pelvis\": \"JOINT\", ...}");
  }
  std::map<std::string, std::string> out;
  for (const auto& [key, value] : doc.items()) {
    if (StartsWith(key, "_")) continue;
    const int line = internal::LineOfKey(text, key);
    if (MappingKeyMarker(key) < 0) {
      std::vector<std::string> keys(kMappingKeys.begin(), kMappingKeys.end());
      throw InputError(path, line, key, "unknown mapping key; expected one of " + JoinNames(keys));
    }
    if (!value.is_string()) {
      throw InputError(path, line, key, "expected a joint name (a string), got " + value.dump());
    }
    const std::string joint = value.get<std::string>();
    if (skeleton.FindJoint(joint) < 0) {
      throw InputError(path, line, key,
                       "no joint '" + joint + "' in skeleton '" + skeleton.name +
                           "' (joints: " + SkeletonJointList(skeleton) + ")");
    }
    out[key] = joint;
  }
  return out;
}

std::vector<std::string> MissingMappingKeys(const JointMapping& mapping) {
  std::vector<std::string> missing;
  for (std::string_view k : kMappingKeys) {
    if (!mapping.source.count(std::string(k))) missing.emplace_back(k);
  }
  return missing;
}

std::vector<std::string> MappingProblems(const Skeleton& skeleton, const JointMapping& mapping) {
  std::vector<std::string> problems;
  const std::vector<std::string> missing = MissingMappingKeys(mapping);
  if (!missing.empty()) problems.push_back("no joint for key(s) " + JoinNames(missing));
  for (const auto& [key, joint] : mapping.source) {
    if (MappingKeyMarker(key) < 0) {
      problems.push_back("unknown key '" + key + "'");
      continue;
    }
    const int j = skeleton.FindJoint(joint);
    if (j < 0) {
      problems.push_back("key '" + key + "': no joint '" + joint + "'");
    } else if (IsEndKey(key) && !skeleton.JointEnd(j)) {
      problems.push_back("key '" + key + "': joint '" + joint +
                         "' has no end point (several children and no End Site)");
    }
  }
  if (!problems.empty()) return problems;

  // The 14 rotating joints: distinct, and each below its model parent.
  std::map<int, std::string> key_of_joint;
  std::vector<std::string> plain = {"pelvis"};
  for (const auto& e : kModelTree) plain.emplace_back(e.key);
  for (const auto& k : plain) {
    const int j = skeleton.FindJoint(mapping.source.at(k));
    auto [it, inserted] = key_of_joint.emplace(j, k);
    if (!inserted) {
      problems.push_back("keys '" + it->second + "' and '" + k + "' both name joint '" +
                         mapping.source.at(k) + "'");
    }
  }
  if (!problems.empty()) return problems;
  auto nearest_model_joint = [&](int j) {
    for (; j >= 0; j = skeleton.joints[j].parent) {
      if (key_of_joint.count(j)) return j;
    }
    return -1;
  };
  auto describe = [&](int j) {
    return j < 0 ? std::string("none")
                 : "'" + key_of_joint.at(j) + "' (joint '" + skeleton.joints[j].name + "')";
  };
  for (const auto& e : kModelTree) {
    const int j = skeleton.FindJoint(mapping.source.at(e.key));
    const int want = skeleton.FindJoint(mapping.source.at(e.parent));
    const int got = nearest_model_joint(skeleton.joints[j].parent);
    if (got != want) {
      problems.push_back("key '" + std::string(e.key) + "' (joint '" + skeleton.joints[j].name +
                         "') must hang below " + describe(want) +
                         " with no other model joint in between; its nearest model ancestor is " +
                         describe(got));
    }
  }
  for (const auto& e : kEndCarrier) {
    const int j = skeleton.FindJoint(mapping.source.at(e.key));
    const int want = skeleton.FindJoint(mapping.source.at(e.parent));
    const int got = nearest_model_joint(j);
    if (got != want) {
      problems.push_back("key '" + std::string(e.key) + "' (joint '" + skeleton.joints[j].name +
                         "') must be " + describe(want) + " or below it with no other model joint "
                         "in between; it is carried by " + describe(got));
    }
  }
  return problems;
}

JointMapping MapSkeleton(const Skeleton& skeleton, const std::string& mapping_json_path) {
  std::map<std::string, std::string> from_file;
  if (!mapping_json_path.empty()) from_file = ReadMappingFile(mapping_json_path, skeleton);

  JointMapping mapping;
  for (const std::string& family : MappingTableFamilies()) {
    JointMapping candidate{MappingTable(family), "table:" + family};
    if (MappingProblems(skeleton, candidate).empty()) {
      mapping = std::move(candidate);
      break;
    }
  }
  if (mapping.method.empty()) mapping = HeuristicMapping(skeleton, from_file);
  if (!mapping_json_path.empty()) {
    for (const auto& [k, v] : from_file) mapping.source[k] = v;
    mapping.method = "file:" + mapping_json_path;
  }

  const std::string where = mapping_json_path.empty() ? skeleton.name : mapping_json_path;
  const std::vector<std::string> missing = MissingMappingKeys(mapping);
  if (!missing.empty()) {
    throw InputError(where, 0, "joint mapping",
                     "cannot find the source joint for key(s) " + JoinNames(missing) +
                         " (tried the tables " + JoinNames(MappingTableFamilies()) +
                         " and the name heuristic); skeleton '" + skeleton.name +
                         "' has joints: " + SkeletonJointList(skeleton) +
                         ". Give a JSON joint-mapping file {\"" + missing[0] + "\": \"JOINT\", ...}");
  }
  const std::vector<std::string> problems = MappingProblems(skeleton, mapping);
  if (!problems.empty()) {
    std::string msg = "unusable joint mapping (" + mapping.method + "): ";
    for (size_t i = 0; i < problems.size(); ++i) msg += (i ? "; " : "") + problems[i];
    msg += ". Skeleton '" + skeleton.name + "' has joints: " + SkeletonJointList(skeleton);
    throw InputError(where, 0, "joint mapping", msg);
  }
  return mapping;
}

}  // namespace swarmcap
