#include "swarmcap/io/asf_amc.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <optional>
#include <string_view>
#include <unordered_map>
#include <utility>

#include "swarmcap/geometry/rotation.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The lines of `text` as views (LF or CRLF), without copying.
std::vector<std::string_view> SplitLineViews(std::string_view text) {
  std::vector<std::string_view> lines;
  size_t start = 0;
  while (start < text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back(line);
    start = end + 1;
  }
  return lines;
}

// Splits on spaces, tabs and '\r' into `out` (cleared first; no allocation
// once `out` has grown).
void Tokenize(std::string_view line, std::vector<std::string_view>* out) {
  out->clear();
  size_t i = 0;
  const size_t n = line.size();
  while (i < n) {
    while (i < n && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    size_t j = i;
    while (j < n && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
    if (j > i) out->push_back(line.substr(i, j - i));
    i = j;
  }
}

bool IsComment(const std::vector<std::string_view>& tokens) {
  return !tokens.empty() && tokens[0][0] == '#';
}

std::string Quote(std::string_view s) { return "'" + std::string(s) + "'"; }

std::string FileStem(const std::string& path) {
  return std::filesystem::path(path).stem().string();
}

std::string JoinTokens(const std::vector<std::string_view>& tokens, size_t first) {
  std::string out;
  for (size_t k = first; k < tokens.size(); ++k) {
    if (!out.empty()) out += ' ';
    out += tokens[k];
  }
  return out;
}

// 0, 1, 2 for an axis letter x/y/z (either case), else -1.
int AxisOfLetter(char c) {
  switch (c) {
    case 'x': case 'X': return 0;
    case 'y': case 'Y': return 1;
    case 'z': case 'Z': return 2;
    default: return -1;
  }
}

// Parses an Euler order such as "XYZ" (three distinct axes).
void ParseAxisOrder(std::string_view token, const SourceLocation& where, int order[3]) {
  bool ok = token.size() == 3;
  for (int k = 0; ok && k < 3; ++k) {
    order[k] = AxisOfLetter(token[k]);
    ok = order[k] >= 0;
  }
  ok = ok && order[0] != order[1] && order[1] != order[2] && order[0] != order[2];
  if (!ok) {
    throw InputError(where, "expected an axis order of three distinct letters X, Y, Z "
                            "(e.g. XYZ), got " + Quote(token));
  }
}

// C for `axis a0 a1 a2 O0O1O2`: the first listed rotation is applied first,
// C = R_O2(a2) R_O1(a1) R_O0(a0).
Eigen::Matrix3d AxisMatrix(const double angles_rad[3], const int order[3]) {
  const int rev_order[3] = {order[2], order[1], order[0]};
  const double rev_angles[3] = {angles_rad[2], angles_rad[1], angles_rad[0]};
  return EulerToMatrix(rev_order, rev_angles);
}

// The rotation channels of `channels`, reversed (ASF applies the first listed
// rotation first, so it is the rightmost factor).
std::vector<int> ReversedRotationOrder(const std::vector<Channel>& channels) {
  std::vector<int> order;
  for (int k = static_cast<int>(channels.size()) - 1; k >= 0; --k) {
    if (IsRotation(channels[k])) order.push_back(k);
  }
  return order;
}

// "rx" / "RX" -> kXrotation, "tz" -> kZposition; nullopt otherwise.
std::optional<Channel> ChannelOfDof(std::string_view token) {
  if (token.size() != 2) return std::nullopt;
  int axis = AxisOfLetter(token[1]);
  if (axis < 0) return std::nullopt;
  char kind = token[0];
  if (kind == 'r' || kind == 'R') return static_cast<Channel>(static_cast<int>(Channel::kXrotation) + axis);
  if (kind == 't' || kind == 'T') return static_cast<Channel>(static_cast<int>(Channel::kXposition) + axis);
  return std::nullopt;
}

// Parses the channel list of a `dof` or root `order` line.
std::vector<Channel> ParseChannels(const std::vector<std::string_view>& tokens, size_t first,
                                   const SourceLocation& where) {
  std::vector<Channel> channels;
  for (size_t k = first; k < tokens.size(); ++k) {
    std::optional<Channel> c = ChannelOfDof(tokens[k]);
    if (!c) {
      std::string extra = ToLower(tokens[k]) == "l"
                              ? " (the bone-stretch dof 'l' is not supported)"
                              : "";
      throw InputError(where, "unknown dof " + Quote(tokens[k]) +
                                  ", expected one of rx ry rz tx ty tz" + extra);
    }
    for (Channel seen : channels) {
      if (seen == *c) throw InputError(where, "dof " + Quote(tokens[k]) + " is listed twice");
    }
    channels.push_back(*c);
  }
  return channels;
}

// Parses "(lo hi) (lo hi) ..." from `text` (the rest of a `limits` line or a
// continuation line) into `out`.
void ParseLimitPairs(std::string_view text, const SourceLocation& where,
                     std::vector<std::pair<double, double>>* out) {
  std::vector<std::string_view> inner;
  size_t i = 0;
  while (true) {
    while (i < text.size() && (text[i] == ' ' || text[i] == '\t' || text[i] == '\r')) ++i;
    if (i == text.size()) return;
    if (text[i] != '(') {
      throw InputError(where, "expected '(' to start a (min max) pair, got " +
                                  Quote(text.substr(i)));
    }
    size_t close = text.find(')', i);
    if (close == std::string_view::npos) {
      throw InputError(where, "unclosed '(' in " + Quote(text.substr(i)));
    }
    Tokenize(text.substr(i + 1, close - i - 1), &inner);
    if (inner.size() != 2) {
      throw InputError(where, "expected a pair (min max), got " +
                                  Quote(text.substr(i, close - i + 1)));
    }
    double lo = ParseDouble(inner[0], where, "a limit (number or inf)", true);
    double hi = ParseDouble(inner[1], where, "a limit (number or inf)", true);
    if (std::isnan(lo) || std::isnan(hi) || lo > hi) {
      throw InputError(where, "expected min <= max in " + Quote(text.substr(i, close - i + 1)));
    }
    out->emplace_back(lo, hi);
    i = close + 1;
  }
}

std::array<double, 3> ParseVector3(const std::vector<std::string_view>& tokens,
                                   const SourceLocation& where) {
  if (tokens.size() != 4) {
    throw InputError(where, "expected 3 numbers, got " + std::to_string(tokens.size() - 1));
  }
  return {ParseDouble(tokens[1], where), ParseDouble(tokens[2], where),
          ParseDouble(tokens[3], where)};
}

// A bone as parsed, before the hierarchy.
struct RawBone {
  AsfBone bone;
  int name_line = 0;
  bool has_direction = false;
  bool has_length = false;
  double length_units = 0.0;
  double axis_angles[3] = {0, 0, 0};  // file angle unit
  int axis_order[3] = {0, 1, 2};
  int axis_line = 0;
  std::vector<Channel> channels;
  bool has_dof = false;
  int dof_line = 0;
  std::vector<std::pair<double, double>> limits;  // file angle unit
  int limits_line = 0;
};

struct RawRoot {
  std::vector<Channel> channels;
  int axis_order[3] = {0, 1, 2};
  double position[3] = {0, 0, 0};
  double orientation[3] = {0, 0, 0};
};

class AsfParser {
 public:
  AsfParser(std::string_view text, const std::string& file) : file_(file) {
    lines_ = SplitLineViews(text);
  }

  Skeleton Parse(const MotionReadOptions& options, AsfInfo* info_out);

 private:
  enum class Section { kNone, kUnits, kDocumentation, kRoot, kBoneData, kHierarchy, kSkip };

  SourceLocation At(int line, std::string field) const {
    return SourceLocation{file_, line, std::move(field)};
  }
  int LineNo(size_t index) const { return static_cast<int>(index) + 1; }

  void StartSection(size_t index);
  void ParseUnitsLine(size_t index);
  void ParseRootLine(size_t index);
  // Parses a bone block whose `begin` is at lines_[*index]; leaves *index on
  // its `end`.
  void ParseBone(size_t* index);
  // Parses the hierarchy block whose `begin` is at lines_[*index].
  void ParseHierarchy(size_t* index);
  Skeleton Build(double metres_per_unit);

  std::string file_;
  std::vector<std::string_view> lines_;
  std::vector<std::string_view> tok_;

  Section section_ = Section::kNone;
  bool seen_root_ = false, seen_bonedata_ = false, seen_hierarchy_ = false, seen_units_ = false;
  AsfInfo info_;
  RawRoot root_;
  std::vector<RawBone> bones_;
  std::unordered_map<std::string, int> bone_index_;
  // children_[b + 1] lists the children of bone b (index 0: the root).
  std::vector<std::vector<int>> children_;
  std::vector<int> parent_line_;  // per bone: the hierarchy line naming its parent
  int hierarchy_line_ = 0;
};

void AsfParser::StartSection(size_t index) {
  const int line = LineNo(index);
  const std::string key = ToLower(tok_[0]);
  auto once = [&](bool* seen) {
    if (*seen) throw InputError(At(line, key), "section " + key + " appears twice");
    *seen = true;
  };
  if (key == ":version") {
    info_.version = JoinTokens(tok_, 1);
    section_ = Section::kSkip;
  } else if (key == ":name") {
    info_.name = JoinTokens(tok_, 1);
    section_ = Section::kSkip;
  } else if (key == ":units") {
    once(&seen_units_);
    section_ = Section::kUnits;
    if (tok_.size() > 1) {
      tok_.erase(tok_.begin());
      ParseUnitsLine(index);
    }
  } else if (key == ":documentation") {
    section_ = Section::kDocumentation;
  } else if (key == ":root") {
    once(&seen_root_);
    section_ = Section::kRoot;
  } else if (key == ":bonedata") {
    once(&seen_bonedata_);
    section_ = Section::kBoneData;
  } else if (key == ":hierarchy") {
    once(&seen_hierarchy_);
    section_ = Section::kHierarchy;
  } else {
    section_ = Section::kSkip;  // an unknown section (e.g. :skin): skipped
  }
  if (section_ != Section::kUnits && section_ != Section::kSkip && tok_.size() > 1) {
    throw InputError(At(line, key), "unexpected " + Quote(tok_[1]) + " after " + key);
  }
}

void AsfParser::ParseUnitsLine(size_t index) {
  const int line = LineNo(index);
  if (tok_.size() % 2 != 0) {
    throw InputError(At(line, ToLower(tok_.back())),
                     "expected a value after " + Quote(tok_.back()));
  }
  for (size_t k = 0; k < tok_.size(); k += 2) {
    const std::string key = ToLower(tok_[k]);
    const SourceLocation where = At(line, key);
    if (key == "mass") {
      info_.mass = ParseDouble(tok_[k + 1], where, "a mass");
    } else if (key == "length") {
      info_.length = ParseDouble(tok_[k + 1], where, "a positive length factor");
      if (info_.length <= 0.0) {
        throw InputError(where, "expected a positive length factor, got " + Quote(tok_[k + 1]));
      }
    } else if (key == "angle") {
      const std::string unit = ToLower(tok_[k + 1]);
      if (unit == "deg" || unit == "degree" || unit == "degrees") {
        info_.angles_in_degrees = true;
      } else if (unit == "rad" || unit == "radian" || unit == "radians") {
        info_.angles_in_degrees = false;
      } else {
        throw InputError(where, "expected deg or rad, got " + Quote(tok_[k + 1]));
      }
    } else {
      throw InputError(where, "unknown unit " + Quote(tok_[k]) + ", expected mass, length or angle");
    }
  }
}

void AsfParser::ParseRootLine(size_t index) {
  const int line = LineNo(index);
  const std::string key = ToLower(tok_[0]);
  const SourceLocation where = At(line, key);
  if (key == "order") {
    root_.channels = ParseChannels(tok_, 1, where);
  } else if (key == "axis") {
    if (tok_.size() != 2) throw InputError(where, "expected one axis order such as XYZ");
    ParseAxisOrder(tok_[1], where, root_.axis_order);
  } else if (key == "position" || key == "orientation") {
    std::array<double, 3> v = ParseVector3(tok_, where);
    double* dst = key == "position" ? root_.position : root_.orientation;
    for (int k = 0; k < 3; ++k) dst[k] = v[k];
  } else {
    throw InputError(where, "unknown :root keyword " + Quote(tok_[0]) +
                                ", expected order, axis, position or orientation");
  }
}

void AsfParser::ParseBone(size_t* index) {
  const int begin_line = LineNo(*index);
  RawBone raw;
  raw.bone.line = begin_line;
  auto twice = [&](bool given, const std::string& key, int line) {
    if (given) throw InputError(At(line, key), Quote(key) + " is given twice in one bone");
  };
  bool has_id = false, has_axis = false, has_limits = false;
  size_t i = *index + 1;
  for (; i < lines_.size(); ++i) {
    Tokenize(lines_[i], &tok_);
    if (tok_.empty() || IsComment(tok_)) continue;
    const int line = LineNo(i);
    const std::string key = ToLower(tok_[0]);
    const SourceLocation where = At(line, key);
    if (key == "end") {
      if (tok_.size() > 1) throw InputError(where, "unexpected " + Quote(tok_[1]) + " after end");
      break;
    }
    if (key[0] == ':' || key == "begin") {
      throw InputError(At(begin_line, "end"),
                       "the bone block opened at line " + std::to_string(begin_line) +
                           " is not closed by 'end' (found " + Quote(tok_[0]) + " at line " +
                           std::to_string(line) + ")");
    }
    if (key == "id") {
      twice(has_id, key, line);
      has_id = true;
      if (tok_.size() != 2) throw InputError(where, "expected one integer");
      raw.bone.id = static_cast<int>(ParseInt(tok_[1], where, "a bone id"));
    } else if (key == "name") {
      twice(!raw.bone.name.empty(), key, line);
      if (tok_.size() != 2) throw InputError(where, "expected one bone name");
      raw.bone.name = std::string(tok_[1]);
      raw.name_line = line;
    } else if (key == "direction") {
      twice(raw.has_direction, key, line);
      raw.has_direction = true;
      std::array<double, 3> v = ParseVector3(tok_, where);
      raw.bone.direction = Eigen::Vector3d(v[0], v[1], v[2]);
    } else if (key == "length") {
      twice(raw.has_length, key, line);
      raw.has_length = true;
      if (tok_.size() != 2) throw InputError(where, "expected one number");
      raw.length_units = ParseDouble(tok_[1], where, "a length");
      if (raw.length_units < 0.0) {
        throw InputError(where, "expected a length >= 0, got " + Quote(tok_[1]));
      }
    } else if (key == "axis") {
      twice(has_axis, key, line);
      has_axis = true;
      if (tok_.size() != 5) {
        throw InputError(where, "expected 'axis a0 a1 a2 ORDER' (three angles and an order "
                                "such as XYZ)");
      }
      for (int k = 0; k < 3; ++k) raw.axis_angles[k] = ParseDouble(tok_[1 + k], where, "an angle");
      ParseAxisOrder(tok_[4], where, raw.axis_order);
      raw.axis_line = line;
    } else if (key == "dof") {
      twice(raw.has_dof, key, line);
      raw.has_dof = true;
      raw.channels = ParseChannels(tok_, 1, where);
      raw.dof_line = line;
    } else if (key == "limits") {
      twice(has_limits, key, line);
      has_limits = true;
      raw.limits_line = line;
      std::string_view rest = Trim(lines_[i]);
      rest.remove_prefix(tok_[0].size());
      ParseLimitPairs(rest, where, &raw.limits);
      // Continuation lines start with '('.
      while (i + 1 < lines_.size()) {
        std::string_view next = Trim(lines_[i + 1]);
        if (next.empty() || next[0] != '(') break;
        ++i;
        ParseLimitPairs(next, At(LineNo(i), "limits"), &raw.limits);
      }
    } else if (key == "bodymass" || key == "cofmass") {
      // Accepted and ignored.
    } else {
      throw InputError(where, "unknown bone keyword " + Quote(tok_[0]) +
                                  ", expected id, name, direction, length, axis, dof, limits "
                                  "or end");
    }
  }
  if (i == lines_.size()) {
    throw InputError(At(begin_line, "end"), "the bone block opened at line " +
                                                std::to_string(begin_line) +
                                                " is not closed by 'end' (end of file)");
  }
  *index = i;
  if (raw.bone.name.empty()) {
    throw InputError(At(begin_line, "name"), "the bone at lines " + std::to_string(begin_line) +
                                                 "-" + std::to_string(LineNo(i)) +
                                                 " has no name");
  }
  if (!raw.has_direction) {
    throw InputError(At(begin_line, "direction"),
                     "bone " + Quote(raw.bone.name) + " has no direction");
  }
  if (!raw.has_length) {
    throw InputError(At(begin_line, "length"), "bone " + Quote(raw.bone.name) + " has no length");
  }
  if (has_limits && raw.limits.size() != raw.channels.size()) {
    throw InputError(At(raw.limits_line, "limits"),
                     "bone " + Quote(raw.bone.name) + " has " + std::to_string(raw.limits.size()) +
                         " limit pairs for " + std::to_string(raw.channels.size()) + " dofs");
  }
  if (raw.bone.name == "root") {
    throw InputError(At(raw.name_line, "name"), "a bone may not be named 'root'");
  }
  auto [it, inserted] = bone_index_.emplace(raw.bone.name, static_cast<int>(bones_.size()));
  if (!inserted) {
    throw InputError(At(raw.name_line, "name"),
                     "bone " + Quote(raw.bone.name) + " is defined twice (first at line " +
                         std::to_string(bones_[it->second].name_line) + ")");
  }
  bones_.push_back(std::move(raw));
}

void AsfParser::ParseHierarchy(size_t* index) {
  hierarchy_line_ = LineNo(*index);
  children_.assign(bones_.size() + 1, {});
  parent_line_.assign(bones_.size(), 0);
  size_t i = *index + 1;
  for (; i < lines_.size(); ++i) {
    Tokenize(lines_[i], &tok_);
    if (tok_.empty() || IsComment(tok_)) continue;
    const int line = LineNo(i);
    const SourceLocation where = At(line, "hierarchy");
    if (ToLower(tok_[0]) == "end" && tok_.size() == 1) break;
    if (tok_[0][0] == ':') {
      throw InputError(At(hierarchy_line_, "hierarchy"),
                       "the :hierarchy block opened at line " + std::to_string(hierarchy_line_) +
                           " is not closed by 'end' (found " + Quote(tok_[0]) + " at line " +
                           std::to_string(line) + ")");
    }
    if (tok_.size() < 2) {
      throw InputError(where, "expected 'parent child ...', got only " + Quote(tok_[0]));
    }
    int parent = -1;  // the root
    if (tok_[0] != "root") {
      auto it = bone_index_.find(std::string(tok_[0]));
      if (it == bone_index_.end()) {
        throw InputError(where, "unknown bone " + Quote(tok_[0]) + " (not in :bonedata)");
      }
      parent = it->second;
    }
    for (size_t k = 1; k < tok_.size(); ++k) {
      if (tok_[k] == "root") throw InputError(where, "the root cannot be a child");
      auto it = bone_index_.find(std::string(tok_[k]));
      if (it == bone_index_.end()) {
        throw InputError(where, "unknown bone " + Quote(tok_[k]) + " (not in :bonedata)");
      }
      const int child = it->second;
      if (child == parent) throw InputError(where, "bone " + Quote(tok_[k]) + " is its own parent");
      if (parent_line_[child] != 0) {
        throw InputError(where, "bone " + Quote(tok_[k]) + " already has a parent (line " +
                                    std::to_string(parent_line_[child]) + ")");
      }
      parent_line_[child] = line;
      children_[parent + 1].push_back(child);
    }
  }
  if (i == lines_.size()) {
    throw InputError(At(hierarchy_line_, "hierarchy"),
                     "the :hierarchy block opened at line " + std::to_string(hierarchy_line_) +
                         " is not closed by 'end' (end of file)");
  }
  *index = i;
}

Skeleton AsfParser::Parse(const MotionReadOptions& options, AsfInfo* info_out) {
  bool hierarchy_done = false;
  for (size_t i = 0; i < lines_.size(); ++i) {
    Tokenize(lines_[i], &tok_);
    if (tok_.empty() || IsComment(tok_)) continue;
    const int line = LineNo(i);
    if (tok_[0][0] == ':') {
      StartSection(i);
      continue;
    }
    const std::string key = ToLower(tok_[0]);
    switch (section_) {
      case Section::kNone:
        throw InputError(At(line, ""), "expected a section keyword such as :units, got " +
                                           Quote(tok_[0]));
      case Section::kUnits:
        ParseUnitsLine(i);
        break;
      case Section::kRoot:
        ParseRootLine(i);
        break;
      case Section::kBoneData:
        if (key != "begin" || tok_.size() != 1) {
          throw InputError(At(line, "begin"), "expected 'begin' to start a bone, got " +
                                                  Quote(lines_[i]));
        }
        ParseBone(&i);
        break;
      case Section::kHierarchy:
        if (hierarchy_done) {
          throw InputError(At(line, "hierarchy"), "unexpected " + Quote(tok_[0]) +
                                                      " after the :hierarchy block's end");
        }
        if (key != "begin" || tok_.size() != 1) {
          throw InputError(At(line, "hierarchy"), "expected 'begin' to start the hierarchy, got " +
                                                      Quote(lines_[i]));
        }
        ParseHierarchy(&i);
        hierarchy_done = true;
        break;
      case Section::kDocumentation:
      case Section::kSkip:
        break;
    }
  }
  if (!seen_root_) throw InputError(At(0, ":root"), "the file has no :root section");
  if (!bones_.empty() && !hierarchy_done) {
    throw InputError(At(0, ":hierarchy"), "the file has bones but no :hierarchy block");
  }
  if (!hierarchy_done) {
    children_.assign(1, {});
    parent_line_.clear();
  }

  if (!options.units.empty()) {
    info_.metres_per_unit = MetresPerUnit(options.units);
    info_.units_source = "flag";
  } else {
    info_.metres_per_unit = 0.0254 / info_.length;
    info_.units_source = "file";
  }
  Skeleton skeleton = Build(info_.metres_per_unit);
  skeleton.name = FileStem(file_);
  if (info_out) {
    info_.bones.clear();
    for (const RawBone& b : bones_) info_.bones.push_back(b.bone);
    *info_out = info_;
  }
  return skeleton;
}

Skeleton AsfParser::Build(double metres_per_unit) {
  const double angle_scale = info_.angles_in_degrees ? kPi / 180.0 : 1.0;
  for (RawBone& b : bones_) b.bone.length_m = b.length_units * metres_per_unit;

  Skeleton skeleton;
  SkeletonJoint root;
  root.name = "root";
  root.offset = Eigen::Vector3d(root_.position[0], root_.position[1], root_.position[2]) *
                metres_per_unit;
  double orientation_rad[3];
  for (int k = 0; k < 3; ++k) orientation_rad[k] = root_.orientation[k] * angle_scale;
  root.axis = AxisMatrix(orientation_rad, root_.axis_order);
  root.channels = root_.channels;
  root.rotation_order = ReversedRotationOrder(root.channels);
  skeleton.joints.push_back(std::move(root));

  // Depth-first from the root, children in the listed order.
  struct Pending {
    int bone;
    int parent_joint;
    int parent_bone;  // -1: the root
  };
  std::vector<Pending> stack;
  for (auto it = children_[0].rbegin(); it != children_[0].rend(); ++it) {
    stack.push_back({*it, 0, -1});
  }
  std::vector<bool> placed(bones_.size(), false);
  while (!stack.empty()) {
    Pending p = stack.back();
    stack.pop_back();
    const RawBone& b = bones_[p.bone];
    placed[p.bone] = true;
    SkeletonJoint j;
    j.name = b.bone.name;
    j.parent = p.parent_joint;
    if (p.parent_bone >= 0) {
      const AsfBone& pb = bones_[p.parent_bone].bone;
      j.offset = pb.direction * pb.length_m;
    }
    double axis_rad[3];
    for (int k = 0; k < 3; ++k) axis_rad[k] = b.axis_angles[k] * angle_scale;
    j.axis = AxisMatrix(axis_rad, b.axis_order);
    j.channels = b.channels;
    j.rotation_order = ReversedRotationOrder(j.channels);
    j.end_site = b.bone.direction * b.bone.length_m;
    if (!b.limits.empty()) {
      for (size_t k = 0; k < b.channels.size(); ++k) {
        if (IsRotation(b.channels[k])) {
          j.limits.emplace_back(b.limits[k].first * angle_scale, b.limits[k].second * angle_scale);
        } else {
          j.limits.emplace_back(-kInf, kInf);
        }
      }
    }
    const int joint_index = static_cast<int>(skeleton.joints.size());
    skeleton.joints.push_back(std::move(j));
    const std::vector<int>& kids = children_[p.bone + 1];
    for (auto it = kids.rbegin(); it != kids.rend(); ++it) {
      stack.push_back({*it, joint_index, p.bone});
    }
  }
  for (size_t k = 0; k < bones_.size(); ++k) {
    if (!placed[k]) {
      const int line = parent_line_.empty() || parent_line_[k] == 0 ? bones_[k].name_line
                                                                     : parent_line_[k];
      throw InputError(At(line, "hierarchy"), "bone " + Quote(bones_[k].bone.name) +
                                                  " is not connected to the root in :hierarchy");
    }
  }
  int column = 0;
  for (SkeletonJoint& j : skeleton.joints) {
    j.first_channel = column;
    column += static_cast<int>(j.channels.size());
  }
  skeleton.num_channels = column;
  return skeleton;
}

struct StringHash {
  using is_transparent = void;
  size_t operator()(std::string_view s) const { return std::hash<std::string_view>{}(s); }
};

void CheckFps(double fps) {
  if (!(fps > 0.0) || !std::isfinite(fps)) {
    throw UsageError("the AMC frame rate must be a positive number, got " + std::to_string(fps));
  }
}

}  // namespace

Skeleton ParseAsf(const std::string& text, const std::string& file_name_for_errors,
                  const MotionReadOptions& options, AsfInfo* info) {
  AsfParser parser(text, file_name_for_errors);
  return parser.Parse(options, info);
}

Skeleton ReadAsf(const std::string& asf_path, const MotionReadOptions& options, AsfInfo* info) {
  return ParseAsf(ReadFileToString(asf_path), asf_path, options, info);
}

Motion ParseAmc(const std::string& text, const std::string& file_name_for_errors,
                const Skeleton& skeleton, const AsfInfo& info,
                const MotionReadOptions& options) {
  CheckFps(options.amc_fps);
  const std::string& file = file_name_for_errors;
  const std::vector<std::string_view> lines = SplitLineViews(text);

  std::unordered_map<std::string, int, StringHash, std::equal_to<>> joint_of_name;
  for (size_t k = 0; k < skeleton.joints.size(); ++k) {
    joint_of_name.emplace(skeleton.joints[k].name, static_cast<int>(k));
  }
  const int row_size = skeleton.num_channels;
  const double mpu = info.metres_per_unit;
  bool degrees = info.angles_in_degrees;

  int bones_per_frame = 1;  // + the frame number line
  for (const SkeletonJoint& j : skeleton.joints) bones_per_frame += j.channels.empty() ? 0 : 1;
  std::vector<double> values;  // row-major frames x channels
  values.reserve((lines.size() / static_cast<size_t>(bones_per_frame) + 1) *
                 static_cast<size_t>(row_size));
  std::vector<int> seen_line(skeleton.joints.size(), 0);
  std::vector<std::string_view> tok;
  long frame_number = 0;
  int frame_line = 0;
  int num_frames = 0;

  auto finish_frame = [&]() {
    if (num_frames == 0) return;
    for (size_t k = 0; k < skeleton.joints.size(); ++k) {
      const SkeletonJoint& j = skeleton.joints[k];
      if (!j.channels.empty() && seen_line[k] == 0) {
        throw InputError(file, frame_line, j.name,
                         "frame " + std::to_string(frame_number) + " (line " +
                             std::to_string(frame_line) + ") has no values for bone " +
                             Quote(j.name));
      }
    }
  };

  for (size_t i = 0; i < lines.size(); ++i) {
    Tokenize(lines[i], &tok);
    if (tok.empty() || IsComment(tok)) continue;
    const int line = static_cast<int>(i) + 1;
    if (tok[0][0] == ':') {
      const std::string key = ToLower(tok[0]);
      if (num_frames > 0) {
        throw InputError(file, line, key, "header keyword " + Quote(tok[0]) +
                                              " after the first frame");
      }
      if (tok.size() > 1) {
        throw InputError(file, line, key, "unexpected " + Quote(tok[1]) + " after " + key);
      }
      if (key == ":fully-specified") {
        // The only layout we read.
      } else if (key == ":degrees") {
        degrees = true;
      } else if (key == ":radians") {
        degrees = false;
      } else {
        throw InputError(file, line, key, "unknown AMC header " + Quote(tok[0]) +
                                              ", expected :FULLY-SPECIFIED, :DEGREES or :RADIANS");
      }
      continue;
    }
    const char c0 = tok[0][0];
    if (tok.size() == 1 && ((c0 >= '0' && c0 <= '9') || c0 == '-' || c0 == '+')) {
      finish_frame();
      const long n = ParseInt(tok[0], SourceLocation{file, line, "frame"}, "a frame number");
      if (num_frames > 0 && n != frame_number + 1) {
        throw InputError(file, line, "frame", "frame numbers out of sequence: expected " +
                                                  std::to_string(frame_number + 1) + ", got " +
                                                  std::to_string(n));
      }
      frame_number = n;
      frame_line = line;
      ++num_frames;
      values.resize(values.size() + static_cast<size_t>(row_size), 0.0);
      std::fill(seen_line.begin(), seen_line.end(), 0);
      continue;
    }
    if (num_frames == 0) {
      throw InputError(file, line, "frame", "expected a frame number before the bone values, got " +
                                                Quote(tok[0]));
    }
    auto it = joint_of_name.find(tok[0]);
    if (it == joint_of_name.end()) {
      throw InputError(file, line, std::string(tok[0]),
                       "unknown bone " + Quote(tok[0]) + " (not in the ASF skeleton)");
    }
    const int k = it->second;
    const SkeletonJoint& j = skeleton.joints[k];
    if (seen_line[k] != 0) {
      throw InputError(file, line, j.name, "bone " + Quote(j.name) + " appears twice in frame " +
                                               std::to_string(frame_number) + " (first at line " +
                                               std::to_string(seen_line[k]) + ")");
    }
    seen_line[k] = line;
    const size_t n = j.channels.size();
    if (tok.size() - 1 != n) {
      throw InputError(file, line, j.name,
                       "bone " + Quote(j.name) + " has " + std::to_string(n) +
                           " dofs, got " + std::to_string(tok.size() - 1) + " values");
    }
    double* row = values.data() + static_cast<size_t>(num_frames - 1) * row_size + j.first_channel;
    for (size_t v = 0; v < n; ++v) {
      double x = 0.0;
      std::string_view t = tok[v + 1];
      auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), x);
      if (ec != std::errc() || ptr != t.data() + t.size() || !std::isfinite(x)) {
        const std::string what = "a number (value " + std::to_string(v + 1) + " of " +
                                 std::to_string(n) + " of bone '" + j.name + "')";
        // Slow path: a leading '+', or an error that ParseDouble reports.
        x = ParseDouble(t, SourceLocation{file, line, j.name}, what.c_str());
      }
      if (IsRotation(j.channels[v])) {
        row[v] = degrees ? x * (kPi / 180.0) : x;
      } else {
        row[v] = x * mpu;
      }
    }
  }
  finish_frame();
  if (num_frames == 0) {
    throw InputError(file, static_cast<int>(lines.size()), "frames", "the AMC file has no frames");
  }

  Motion motion;
  motion.frame_time_s = 1.0 / options.amc_fps;
  motion.values = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic,
                                                 Eigen::RowMajor>>(values.data(), num_frames,
                                                                   row_size);
  return motion;
}

MotionClip ReadAmc(const std::string& amc_path, const std::string& asf_path,
                   const MotionReadOptions& options) {
  CheckFps(options.amc_fps);
  MotionClip clip;
  AsfInfo asf_info;
  clip.skeleton = ReadAsf(asf_path, options, &asf_info);
  clip.motion = ParseAmc(ReadFileToString(amc_path), amc_path, clip.skeleton, asf_info, options);
  clip.info.path = amc_path;
  clip.info.format = "asf/amc";
  clip.info.family = "cmu-asf";
  clip.info.metres_per_unit = asf_info.metres_per_unit;
  clip.info.units_source = asf_info.units_source;
  clip.info.first_frame_is_tpose = false;
  return clip;
}

MotionClip ReadAsfAsClip(const std::string& asf_path, const MotionReadOptions& options) {
  CheckFps(options.amc_fps);
  MotionClip clip;
  AsfInfo asf_info;
  clip.skeleton = ReadAsf(asf_path, options, &asf_info);
  clip.motion.frame_time_s = 1.0 / options.amc_fps;
  clip.motion.values = Eigen::MatrixXd::Zero(1, clip.skeleton.num_channels);
  clip.info.path = asf_path;
  clip.info.format = "asf/amc";
  clip.info.family = "cmu-asf";
  clip.info.metres_per_unit = asf_info.metres_per_unit;
  clip.info.units_source = asf_info.units_source;
  clip.info.first_frame_is_tpose = false;
  return clip;
}

}  // namespace swarmcap
