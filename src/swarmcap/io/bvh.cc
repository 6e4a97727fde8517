#include "swarmcap/io/bvh.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <limits>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "swarmcap/geometry/rotation.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap {
namespace {

// ---------------------------------------------------------------- reading

bool EqualsNoCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    char x = a[i], y = b[i];
    if (x >= 'A' && x <= 'Z') x = static_cast<char>(x - 'A' + 'a');
    if (y >= 'A' && y <= 'Z') y = static_cast<char>(y - 'A' + 'a');
    if (x != y) return false;
  }
  return true;
}

bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

// Parses a whole token as a double without allocating. False when the token
// is not exactly one number. Accepts a leading '+'; accepts nan/inf (the
// caller checks finiteness).
bool ParseNumber(std::string_view token, double* value) {
  const char* first = token.data();
  const char* last = first + token.size();
  if (first != last && *first == '+') ++first;
  if (first == last) return false;
  auto [ptr, ec] = std::from_chars(first, last, *value);
  return ec == std::errc() && ptr == last;
}

// Lines of the text as views, '\r' stripped.
std::vector<std::string_view> ViewLines(const std::string& text) {
  std::vector<std::string_view> lines;
  size_t start = 0;
  while (start < text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string_view line(text.data() + start, end - start);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back(line);
    start = end + 1;
  }
  return lines;
}

// Splits a line on blanks; '{' and '}' are tokens of their own.
template <typename F>
void ForEachToken(std::string_view line, F&& f) {
  size_t i = 0;
  while (i < line.size()) {
    if (IsBlank(line[i])) {
      ++i;
      continue;
    }
    if (line[i] == '{' || line[i] == '}') {
      f(line.substr(i, 1));
      ++i;
      continue;
    }
    size_t j = i;
    while (j < line.size() && !IsBlank(line[j]) && line[j] != '{' && line[j] != '}') ++j;
    f(line.substr(i, j - i));
    i = j;
  }
}

std::string_view FirstToken(std::string_view line) {
  std::string_view first;
  bool found = false;
  ForEachToken(line, [&](std::string_view t) {
    if (!found) first = t;
    found = true;
  });
  return first;
}

bool ParseChannelName(std::string_view name, Channel* channel) {
  static constexpr Channel kAll[] = {Channel::kXposition, Channel::kYposition,
                                     Channel::kZposition, Channel::kXrotation,
                                     Channel::kYrotation, Channel::kZrotation};
  for (Channel c : kAll) {
    if (EqualsNoCase(name, ChannelName(c))) {
      *channel = c;
      return true;
    }
  }
  return false;
}

struct Token {
  std::string_view text;
  int line;  // 1-based
};

// An open '{' block: a joint, or the End Site of a joint.
struct OpenBlock {
  int joint;
  bool end_site;
  int line;  // where the ROOT / JOINT / End Site keyword is
  bool has_offset = false;
  bool has_channels = false;
  Eigen::Vector3d end_offset = Eigen::Vector3d::Zero();
};

class BvhParser {
 public:
  BvhParser(const std::string& text, const std::string& file, const MotionReadOptions& options)
      : file_(file), options_(options), lines_(ViewLines(text)) {}

  MotionClip Parse() {
    ParseHierarchy();
    ParseMotionHeader();
    ParseFrames();
    Finish();
    return std::move(clip_);
  }

 private:
  [[noreturn]] void Fail(int line, const std::string& field, const std::string& message) const {
    throw InputError(file_, line, field, message);
  }
  int LastLine() const { return std::max<int>(1, static_cast<int>(lines_.size())); }
  Skeleton& skel() { return clip_.skeleton; }
  const Skeleton& skel() const { return clip_.skeleton; }

  // ---- HIERARCHY

  void Tokenize() {
    size_t li = 0;
    // The first non-blank line must start with HIERARCHY.
    for (; li < lines_.size(); ++li) {
      if (!Trim(lines_[li]).empty()) break;
    }
    if (li == lines_.size()) Fail(1, "HIERARCHY", "empty file: expected 'HIERARCHY'");
    std::string_view first = FirstToken(lines_[li]);
    if (!EqualsNoCase(first, "HIERARCHY")) {
      Fail(static_cast<int>(li) + 1, "HIERARCHY",
           fmt::format("expected 'HIERARCHY' at the start of a BVH file, got '{}'", first));
    }
    bool first_line = true;
    for (; li < lines_.size(); ++li) {
      const int line_no = static_cast<int>(li) + 1;
      bool skip_first = first_line;
      first_line = false;
      bool motion = false;
      bool at_start = true;
      ForEachToken(lines_[li], [&](std::string_view t) {
        if (skip_first) {  // the HIERARCHY keyword itself
          skip_first = false;
          at_start = false;
          return;
        }
        if (motion) return;
        if (at_start && EqualsNoCase(t, "MOTION")) motion = true;
        at_start = false;
        tokens_.push_back({t, line_no});
      });
      if (motion) {
        motion_line_ = static_cast<int>(li);
        return;
      }
    }
  }

  // The end of the tokens from i on that share the line of tokens_[i - 1]
  // (the keyword), up to a brace.
  size_t SameLineEnd(size_t i) const {
    if (i == 0 || i >= tokens_.size()) return i;
    const int line = tokens_[i - 1].line;
    size_t j = i;
    while (j < tokens_.size() && tokens_[j].line == line && tokens_[j].text != "{" &&
           tokens_[j].text != "}") {
      ++j;
    }
    return j;
  }

  std::string TruncatedMessage() const {
    const OpenBlock& top = stack_.back();
    const std::string what =
        top.end_site ? fmt::format("the End Site of joint '{}'", skel().joints[top.joint].name)
                     : fmt::format("joint '{}'", skel().joints[top.joint].name);
    return fmt::format("truncated file: it ends inside {} (opened at line {}), {} '}}' missing",
                       what, top.line, stack_.size());
  }

  void ExpectOpenBrace(size_t* i, const Token& keyword, const std::string& what) {
    if (*i >= tokens_.size()) {
      Fail(keyword.line, "{",
           fmt::format("truncated file: it ends before the '{{' of {}", what));
    }
    const Token& t = tokens_[*i];
    if (t.text != "{") {
      Fail(t.line, "{", fmt::format("expected '{{' after {}, got '{}'", what, t.text));
    }
    ++*i;
  }

  void ParseHierarchy() {
    Tokenize();
    std::unordered_map<std::string, int> line_of_joint;
    size_t i = 0;
    while (true) {
      if (i >= tokens_.size()) {
        if (!stack_.empty()) Fail(LastLine(), "}", TruncatedMessage());
        if (skel().joints.empty()) Fail(LastLine(), "ROOT", "no ROOT joint in the HIERARCHY");
        Fail(LastLine(), "MOTION", "missing MOTION section after the HIERARCHY");
      }
      const Token t = tokens_[i++];
      if (EqualsNoCase(t.text, "ROOT") || EqualsNoCase(t.text, "JOINT")) {
        const bool is_root = EqualsNoCase(t.text, "ROOT");
        const std::string keyword = is_root ? "ROOT" : "JOINT";
        size_t end = SameLineEnd(i);
        if (end == i) Fail(t.line, keyword, "missing joint name");
        std::string name;
        for (size_t k = i; k < end; ++k) {
          if (!name.empty()) name += ' ';
          name += tokens_[k].text;
        }
        i = end;
        if (!stack_.empty() && stack_.back().end_site) {
          Fail(t.line, keyword,
               fmt::format("{} '{}' inside an End Site (unbalanced braces: missing '}}' of the "
                           "End Site opened at line {})",
                           keyword, name, stack_.back().line));
        }
        if (is_root && !stack_.empty()) {
          Fail(t.line, "ROOT",
               fmt::format("ROOT '{}' inside joint '{}' (unbalanced braces: missing '}}' of the "
                           "joint opened at line {})",
                           name, skel().joints[stack_.back().joint].name, stack_.back().line));
        }
        if (!is_root && stack_.empty()) {
          Fail(t.line, "JOINT",
               skel().joints.empty()
                   ? fmt::format("JOINT '{}' before any ROOT", name)
                   : fmt::format("JOINT '{}' outside the ROOT block (unbalanced braces: one '}}' "
                                 "too many before it?)",
                                 name));
        }
        auto [it, inserted] = line_of_joint.emplace(name, t.line);
        if (!inserted) {
          Fail(t.line, keyword,
               fmt::format("joint '{}' is defined twice (first at line {})", name, it->second));
        }
        ExpectOpenBrace(&i, t, fmt::format("{} {}", keyword, name));
        SkeletonJoint joint;
        joint.name = name;
        joint.parent = stack_.empty() ? -1 : stack_.back().joint;
        joint.first_channel = skel().num_channels;
        skel().joints.push_back(std::move(joint));
        stack_.push_back({static_cast<int>(skel().joints.size()) - 1, false, t.line});
      } else if (EqualsNoCase(t.text, "End")) {
        if (i >= tokens_.size() || tokens_[i].line != t.line ||
            !EqualsNoCase(tokens_[i].text, "Site")) {
          Fail(t.line, "End Site", "expected 'End Site'");
        }
        i = SameLineEnd(i);  // some writers put a name after "End Site"
        if (stack_.empty()) {
          Fail(t.line, "End Site",
               "End Site outside any joint (unbalanced braces: one '}' too many before it?)");
        }
        if (stack_.back().end_site) {
          Fail(t.line, "End Site",
               fmt::format("End Site inside an End Site (unbalanced braces: missing '}}' of the "
                           "End Site opened at line {})",
                           stack_.back().line));
        }
        const int joint = stack_.back().joint;
        if (skel().joints[joint].end_site) {
          Fail(t.line, "End Site",
               fmt::format("joint '{}' has a second End Site", skel().joints[joint].name));
        }
        ExpectOpenBrace(&i, t, fmt::format("the End Site of joint '{}'", skel().joints[joint].name));
        stack_.push_back({joint, true, t.line});
      } else if (EqualsNoCase(t.text, "OFFSET")) {
        if (stack_.empty()) {
          Fail(t.line, "OFFSET",
               "OFFSET outside any joint (unbalanced braces: one '}' too many before it?)");
        }
        OpenBlock& top = stack_.back();
        if (top.has_offset) Fail(t.line, "OFFSET", "a second OFFSET in the same block");
        size_t end = SameLineEnd(i);
        if (end - i != 3) {
          Fail(t.line, "OFFSET", fmt::format("expected 3 values, got {}", end - i));
        }
        Eigen::Vector3d v;
        for (int k = 0; k < 3; ++k) {
          std::string_view tok = tokens_[i + k].text;
          if (!ParseNumber(tok, &v[k])) {
            Fail(t.line, "OFFSET", fmt::format("expected a number, got '{}'", tok));
          }
          if (!std::isfinite(v[k])) {
            Fail(t.line, "OFFSET", fmt::format("expected a finite number, got '{}'", tok));
          }
        }
        i = end;
        top.has_offset = true;
        if (top.end_site) {
          top.end_offset = v;
        } else {
          skel().joints[top.joint].offset = v;
        }
      } else if (EqualsNoCase(t.text, "CHANNELS")) {
        ParseChannels(t, &i);
      } else if (t.text == "}") {
        if (stack_.empty()) {
          Fail(t.line, "}", "'}' without a matching '{' (unbalanced braces)");
        }
        const OpenBlock top = stack_.back();
        stack_.pop_back();
        SkeletonJoint& joint = skel().joints[top.joint];
        if (!top.has_offset) {
          Fail(top.line, "OFFSET",
               top.end_site ? fmt::format("the End Site of joint '{}' has no OFFSET", joint.name)
                            : fmt::format("joint '{}' has no OFFSET", joint.name));
        }
        if (top.end_site) joint.end_site = top.end_offset;
      } else if (t.text == "{") {
        Fail(t.line, "{", "unexpected '{' (unbalanced braces)");
      } else if (EqualsNoCase(t.text, "MOTION")) {
        if (!stack_.empty()) {
          const OpenBlock& top = stack_.back();
          Fail(t.line, "}",
               fmt::format("MOTION inside joint '{}' opened at line {} (unbalanced braces: {} "
                           "'}}' missing)",
                           skel().joints[top.joint].name, top.line, stack_.size()));
        }
        if (skel().joints.empty()) Fail(t.line, "ROOT", "no ROOT joint before MOTION");
        return;
      } else {
        Fail(t.line, "HIERARCHY",
             fmt::format("unexpected '{}' (expected ROOT, JOINT, End Site, OFFSET, CHANNELS, "
                         "'}}' or MOTION)",
                         t.text));
      }
    }
  }

  void ParseChannels(const Token& t, size_t* i) {
    if (stack_.empty()) {
      Fail(t.line, "CHANNELS",
           "CHANNELS outside any joint (unbalanced braces: one '}' too many before it?)");
    }
    OpenBlock& top = stack_.back();
    if (top.end_site) Fail(t.line, "CHANNELS", "an End Site cannot have CHANNELS");
    if (top.has_channels) Fail(t.line, "CHANNELS", "a second CHANNELS in the same joint");
    size_t end = SameLineEnd(*i);
    if (end == *i) Fail(t.line, "CHANNELS", "missing the channel count");
    const long count =
        ParseInt(tokens_[*i].text, SourceLocation{file_, t.line, "CHANNELS"}, "a channel count");
    const size_t num_names = end - *i - 1;
    if (count < 0) Fail(t.line, "CHANNELS", fmt::format("negative channel count {}", count));
    if (static_cast<size_t>(count) != num_names) {
      Fail(t.line, "CHANNELS",
           fmt::format("CHANNELS says {} channels but lists {} names", count, num_names));
    }
    SkeletonJoint& joint = skel().joints[top.joint];
    for (size_t k = *i + 1; k < end; ++k) {
      Channel c;
      if (!ParseChannelName(tokens_[k].text, &c)) {
        Fail(t.line, "CHANNELS",
             fmt::format("unknown channel '{}' (expected Xposition, Yposition, Zposition, "
                         "Xrotation, Yrotation or Zrotation)",
                         tokens_[k].text));
      }
      if (std::find(joint.channels.begin(), joint.channels.end(), c) != joint.channels.end()) {
        Fail(t.line, "CHANNELS",
             fmt::format("channel '{}' listed twice for joint '{}'", ChannelName(c), joint.name));
      }
      if (IsRotation(c)) joint.rotation_order.push_back(static_cast<int>(joint.channels.size()));
      joint.channels.push_back(c);
    }
    *i = end;
    // Columns are numbered in the order the CHANNELS lines appear.
    joint.first_channel = skel().num_channels;
    skel().num_channels += static_cast<int>(count);
    channel_joint_.resize(skel().num_channels, top.joint);
    top.has_channels = true;
  }

  // ---- MOTION

  // The next non-blank line at or after *li, or -1.
  int NextNonBlank(int li) const {
    while (li < static_cast<int>(lines_.size()) && Trim(lines_[li]).empty()) ++li;
    return li < static_cast<int>(lines_.size()) ? li : -1;
  }

  // "Key: value" with the key compared without case; returns the value.
  std::string_view ExpectKeyValue(int li, std::string_view key, const std::string& field,
                                  const char* example) const {
    std::string_view line = Trim(lines_[li]);
    size_t colon = line.find(':');
    if (colon == std::string_view::npos || !EqualsNoCase(Trim(line.substr(0, colon)), key)) {
      Fail(li + 1, field, fmt::format("expected '{}', got '{}'", example, line));
    }
    return Trim(line.substr(colon + 1));
  }

  void ParseMotionHeader() {
    // Anything after MOTION on its own line is not expected.
    int li = NextNonBlank(motion_line_ + 1);
    if (li < 0) {
      Fail(LastLine(), "Frames", "truncated file: it ends after MOTION, expected 'Frames: N'");
    }
    std::string_view v = ExpectKeyValue(li, "Frames", "Frames", "Frames: N");
    const long frames = ParseInt(v, SourceLocation{file_, li + 1, "Frames"}, "a frame count");
    if (frames <= 0) {
      Fail(li + 1, "Frames",
           frames == 0 ? std::string("the file has zero frames ('Frames: 0')")
                       : fmt::format("negative frame count {}", frames));
    }
    if (frames > std::numeric_limits<int>::max()) {
      Fail(li + 1, "Frames", fmt::format("frame count {} is too large", frames));
    }
    num_frames_ = static_cast<int>(frames);
    frames_line_ = li + 1;
    li = NextNonBlank(li + 1);
    if (li < 0) {
      Fail(LastLine(), "Frame Time",
           "truncated file: it ends after 'Frames:', expected 'Frame Time: SECONDS'");
    }
    v = ExpectKeyValue(li, "Frame Time", "Frame Time", "Frame Time: SECONDS");
    const double dt = ParseDouble(v, SourceLocation{file_, li + 1, "Frame Time"}, "a frame time");
    if (dt <= 0) {
      Fail(li + 1, "Frame Time", fmt::format("the frame time must be positive, got {}", v));
    }
    clip_.motion.frame_time_s = dt;
    first_frame_line_ = li + 1;
  }

  std::string ChannelField(int column) const {
    const SkeletonJoint& j = clip_.skeleton.joints[channel_joint_[column]];
    return j.name + "." + ChannelName(j.channels[column - j.first_channel]);
  }

  void ParseFrames() {
    const int nc = clip_.skeleton.num_channels;
    if (nc == 0) Fail(frames_line_, "CHANNELS", "the HIERARCHY has no channels");
    // Never more rows than lines left, whatever 'Frames:' claims.
    const size_t max_rows = std::min<size_t>(
        static_cast<size_t>(num_frames_), lines_.size() - static_cast<size_t>(first_frame_line_));
    raw_.assign(max_rows * static_cast<size_t>(nc), 0.0);
    int f = 0;
    for (int li = first_frame_line_; li < static_cast<int>(lines_.size()); ++li) {
      const std::string_view line = lines_[li];
      const int line_no = li + 1;
      size_t p = 0;
      while (p < line.size() && IsBlank(line[p])) ++p;
      if (p == line.size()) continue;  // blank line
      if (f == num_frames_) {
        Fail(line_no, "Frames",
             fmt::format("'Frames: {}' (line {}) but more frame lines follow: line {} would be "
                         "frame {} (counting from 0)",
                         num_frames_, frames_line_, line_no, f));
      }
      double* row = raw_.data() + static_cast<size_t>(f) * nc;
      int k = 0;
      while (p < line.size()) {
        size_t q = p;
        while (q < line.size() && !IsBlank(line[q])) ++q;
        if (k < nc) {
          std::string_view tok = line.substr(p, q - p);
          if (!ParseNumber(tok, &row[k])) {
            Fail(line_no, ChannelField(k),
                 fmt::format("frame {} (counting from 0), value {} of {}: expected a number, "
                             "got '{}'",
                             f, k + 1, nc, tok));
          }
          if (!std::isfinite(row[k])) {
            Fail(line_no, ChannelField(k),
                 fmt::format("frame {} (counting from 0), value {} of {}: expected a finite "
                             "number, got '{}'",
                             f, k + 1, nc, tok));
          }
        }
        ++k;
        p = q;
        while (p < line.size() && IsBlank(line[p])) ++p;
      }
      if (k != nc) {
        Fail(line_no, "MOTION",
             fmt::format("frame {} (counting from 0): expected {} values (one per channel), "
                         "got {}",
                         f, nc, k));
      }
      ++f;
    }
    if (f < num_frames_) {
      Fail(frames_line_, "Frames",
           fmt::format("'Frames: {}' but only {} frame lines follow (truncated file?)",
                       num_frames_, f));
    }
  }

  // ---- family, units, T-pose, conversion

  std::string DetectFamily() const {
    const Skeleton& s = clip_.skeleton;
    auto count = [&](std::initializer_list<const char*> names) {
      int n = 0;
      for (const char* name : names) n += s.FindJoint(name) >= 0 ? 1 : 0;
      return n;
    };
    if (count({"LHipJoint", "RHipJoint", "LowerBack", "LeftFingerBase", "RightFingerBase",
               "LThumb", "RThumb", "Neck1", "LeftHandIndex1"}) >= 4) {
      return "cmu";
    }
    if (!s.joints.empty() && EqualsNoCase(s.joints[0].name, "pelvis") &&
        count({"lfemur", "ltibia", "rfemur", "rtibia", "lhumerus", "rhumerus", "lradius",
               "rradius"}) >= 4) {
      return "cmumrl";
    }
    if (s.FindJoint("ToSpine") >= 0 &&
        count({"LeftUpLeg", "RightUpLeg", "LeftArm", "RightArm", "Spine1"}) >= 2) {
      return "accad";
    }
    return "generic";
  }

  // A subject height outside this range (metres) means the unit is wrong.
  static constexpr double kMinHeightM = 0.5;
  static constexpr double kMaxHeightM = 2.5;

  void ChooseUnits(double height_units) {
    ClipInfo& info = clip_.info;
    if (!options_.units.empty()) {
      info.metres_per_unit = MetresPerUnit(options_.units);
      info.units_source =
          fmt::format("flag: {} ({:.4g} m/unit), rest height {:.2f} m", options_.units,
                      info.metres_per_unit, height_units * info.metres_per_unit);
      return;
    }
    std::string family_unit;
    if (info.family == "cmu") family_unit = "cmu";
    if (info.family == "accad" || info.family == "cmumrl") family_unit = "cm";
    if (!family_unit.empty()) {
      const double mpu = MetresPerUnit(family_unit);
      const double h = height_units * mpu;
      if (h >= kMinHeightM && h <= kMaxHeightM) {
        info.metres_per_unit = mpu;
        info.units_source =
            fmt::format("guessed: family {}, rest height {:.1f} units -> {} ({:.4g} m/unit), "
                        "{:.2f} m",
                        info.family, height_units, family_unit, mpu, h);
        return;
      }
    }
    if (!(height_units > 0)) {
      Fail(1, "units",
           "the skeleton has zero height, so its length unit cannot be guessed: pass --units "
           "m|cm|mm|inch|cmu");
    }
    static constexpr const char* kCandidates[] = {"m", "cm", "mm", "inch", "cmu"};
    const char* best = "m";
    double best_score = 1e300;
    for (const char* u : kCandidates) {
      double score = std::abs(std::log(height_units * MetresPerUnit(u) / 1.7));
      if (score < best_score) {
        best_score = score;
        best = u;
      }
    }
    const double h = height_units * MetresPerUnit(best);
    if (h < kMinHeightM || h > kMaxHeightM) {
      Fail(1, "units",
           fmt::format("implausible subject height: {:.4g} units tall, which is {:.2f} m in the "
                       "nearest unit ({}), outside {}..{} m; pass --units m|cm|mm|inch|cmu if "
                       "that is right",
                       height_units, h, best, kMinHeightM, kMaxHeightM));
    }
    info.metres_per_unit = MetresPerUnit(best);
    info.units_source =
        fmt::format("guessed: rest height {:.1f} units -> {} ({:.4g} m/unit), {:.2f} m",
                    height_units, best, info.metres_per_unit,
                    height_units * info.metres_per_unit);
  }

  // SOURCES.md's rule for every joint: a position channel replaces that
  // OFFSET component, for the skeleton too. The OFFSET of a non-root joint
  // with position channels becomes the channels' mean over the clip (file
  // units), so the bones (and the height that gives the unit) are the posed
  // skeleton's, not the OFFSET lines'. The motion is unchanged (the channels
  // still replace the OFFSET in every frame). The root's OFFSET places no
  // bone and is left as written.
  void PoseOffsetsFromPositionChannels() {
    const int nc = clip_.skeleton.num_channels;
    for (SkeletonJoint& j : clip_.skeleton.joints) {
      if (j.parent < 0) continue;
      for (size_t k = 0; k < j.channels.size(); ++k) {
        if (IsRotation(j.channels[k])) continue;
        const int c = j.first_channel + static_cast<int>(k);
        double sum = 0.0;
        for (int f = 0; f < num_frames_; ++f) sum += raw_[static_cast<size_t>(f) * nc + c];
        j.offset[ChannelAxis(j.channels[k])] = sum / num_frames_;
      }
    }
  }

  // See bvh.h: a cgspeed calibration frame holds whole degrees, mostly 0.
  bool FirstFrameIsTPose() const {
    if (clip_.info.family != "cmu" || num_frames_ < 2) return false;
    const int nc = clip_.skeleton.num_channels;
    int num_rot = 0, nonzero0 = 0, nonzero1 = 0, fractional1 = 0;
    for (int c = 0; c < nc; ++c) {
      if (!is_rotation_[c]) continue;
      ++num_rot;
      const double v0 = raw_[c], v1 = raw_[nc + c];
      if (std::abs(v0 - std::round(v0)) > 1e-6) return false;
      if (std::abs(v0) > 1e-6) ++nonzero0;
      if (std::abs(v1) > 1e-6) ++nonzero1;
      if (std::abs(v1 - std::round(v1)) > 1e-6) ++fractional1;
    }
    if (num_rot == 0) return false;
    return 4 * nonzero0 <= num_rot && nonzero1 > std::max(2 * nonzero0, 3) && fractional1 > 0;
  }

  void Finish() {
    Skeleton& s = clip_.skeleton;
    const int nc = s.num_channels;
    s.name = std::filesystem::path(file_).stem().string();
    is_rotation_.assign(nc, false);
    for (const SkeletonJoint& j : s.joints) {
      for (size_t k = 0; k < j.channels.size(); ++k) {
        is_rotation_[j.first_channel + k] = IsRotation(j.channels[k]);
      }
    }
    ClipInfo& info = clip_.info;
    info.path = file_;
    info.format = "bvh";
    info.family = DetectFamily();
    PoseOffsetsFromPositionChannels();
    ChooseUnits(s.RestHeight());
    info.first_frame_is_tpose = FirstFrameIsTPose();

    const double mpu = info.metres_per_unit;
    for (SkeletonJoint& j : s.joints) {
      j.offset *= mpu;
      if (j.end_site) *j.end_site *= mpu;
    }
    std::vector<double> scale(nc);
    for (int c = 0; c < nc; ++c) scale[c] = is_rotation_[c] ? DegToRad(1.0) : mpu;
    Eigen::MatrixXd& values = clip_.motion.values;
    values.resize(num_frames_, nc);
    for (int c = 0; c < nc; ++c) {
      for (int f = 0; f < num_frames_; ++f) {
        values(f, c) = raw_[static_cast<size_t>(f) * nc + c] * scale[c];
      }
    }
  }

  const std::string& file_;
  const MotionReadOptions& options_;
  std::vector<std::string_view> lines_;
  std::vector<Token> tokens_;
  std::vector<OpenBlock> stack_;
  std::vector<int> channel_joint_;  // column -> joint
  std::vector<bool> is_rotation_;   // column -> rotation channel?
  std::vector<double> raw_;         // frames x channels, row-major, file units
  int motion_line_ = -1;            // 0-based index of the MOTION line
  int frames_line_ = 0;             // 1-based
  int first_frame_line_ = 0;        // 0-based index of the line after Frame Time
  int num_frames_ = 0;
  MotionClip clip_;
};

// ---------------------------------------------------------------- writing

void AppendFixed(std::string* out, double v, int decimals) {
  char buf[512];
  auto [ptr, ec] = std::to_chars(buf, buf + sizeof(buf), v, std::chars_format::fixed, decimals);
  SWARMCAP_CHECK(ec == std::errc());
  const char* begin = buf;
  if (buf[0] == '-') {  // no "-0.000000"
    bool all_zero = true;
    for (const char* c = buf + 1; c < ptr; ++c) {
      if (*c != '0' && *c != '.') all_zero = false;
    }
    if (all_zero) begin = buf + 1;
  }
  out->append(begin, static_cast<size_t>(ptr - begin));
}

void AppendShortest(std::string* out, double v) {
  char buf[64];
  auto [ptr, ec] = std::to_chars(buf, buf + sizeof(buf), v);
  SWARMCAP_CHECK(ec == std::errc());
  out->append(buf, ptr);
}

// JointOut::source of a rotation channel written as 0 (the padding of a
// joint with fewer than three rotation channels).
constexpr int kZeroChannel = -2;

// How one joint's channels are written.
struct JointOut {
  std::vector<Channel> channels;
  // Per written channel: the index into joint.channels to copy, or -1 for a
  // baked rotation (then `baked_axis` tells which Euler angle).
  std::vector<int> source;
  bool bake = false;
};

JointOut PlanJoint(const SkeletonJoint& joint) {
  JointOut out;
  std::vector<int> rot_in_file;
  for (size_t k = 0; k < joint.channels.size(); ++k) {
    if (IsRotation(joint.channels[k])) rot_in_file.push_back(static_cast<int>(k));
  }
  SWARMCAP_CHECK_MSG(joint.rotation_order.size() == rot_in_file.size(),
                     "rotation_order must list every rotation channel of joint " + joint.name);
  // Without rotation channels the local rotation is C I C^-1 = I: nothing to bake.
  const bool identity_axis = joint.axis.isApprox(Eigen::Matrix3d::Identity(), 1e-12);
  // A joint without channels (ASF's 0-DOF bones) gets three zero rotation
  // channels: strict readers (Blender, MotionBuilder) need a CHANNELS line
  // in every joint.
  if ((!identity_axis && !rot_in_file.empty()) || joint.channels.empty()) {
    out.bake = true;
    for (size_t k = 0; k < joint.channels.size(); ++k) {
      if (!IsRotation(joint.channels[k])) {
        out.channels.push_back(joint.channels[k]);
        out.source.push_back(static_cast<int>(k));
      }
    }
    for (Channel c : {Channel::kZrotation, Channel::kYrotation, Channel::kXrotation}) {
      out.channels.push_back(c);
      out.source.push_back(-1);
    }
    return out;
  }
  if (joint.rotation_order == rot_in_file) {
    out.channels = joint.channels;
    for (size_t k = 0; k < joint.channels.size(); ++k) out.source.push_back(static_cast<int>(k));
  } else {
    for (size_t k = 0; k < joint.channels.size(); ++k) {
      if (!IsRotation(joint.channels[k])) {
        out.channels.push_back(joint.channels[k]);
        out.source.push_back(static_cast<int>(k));
      }
    }
    for (int k : joint.rotation_order) {
      out.channels.push_back(joint.channels[k]);
      out.source.push_back(k);
    }
  }
  // One or two rotation channels (ASF's "dof ry rz" on an identity axis):
  // Blender's importer needs three, so the missing axes follow, always zero
  // (a zero turn is the identity: the product is unchanged).
  if (!rot_in_file.empty() && rot_in_file.size() < 3) {
    for (Channel c : {Channel::kXrotation, Channel::kYrotation, Channel::kZrotation}) {
      if (std::find(out.channels.begin(), out.channels.end(), c) == out.channels.end()) {
        out.channels.push_back(c);
        out.source.push_back(kZeroChannel);
      }
    }
  }
  return out;
}

void AppendIndent(std::string* out, int depth) { out->append(static_cast<size_t>(depth), '\t'); }

void AppendVector(std::string* out, const Eigen::Vector3d& v, double units_per_metre,
                  int decimals) {
  for (int k = 0; k < 3; ++k) {
    out->push_back(' ');
    AppendFixed(out, v[k] * units_per_metre, decimals);
  }
}

}  // namespace

MotionClip ParseBvh(const std::string& text, const std::string& file_name_for_errors,
                    const MotionReadOptions& options) {
  BvhParser parser(text, file_name_for_errors, options);
  return parser.Parse();
}

MotionClip ReadBvh(const std::string& path, const MotionReadOptions& options) {
  return ParseBvh(ReadFileToString(path), path, options);
}

struct BvhStreamWriter::Plan {
  std::vector<std::vector<int>> children;
  std::vector<int> order;  // depth-first, children in index order
  std::vector<JointOut> joints;
};

BvhStreamWriter::BvhStreamWriter(const Skeleton& skeleton, double metres_per_unit, int decimals)
    : skeleton_(skeleton), decimals_(decimals) {
  SWARMCAP_CHECK(decimals >= 0 && decimals <= 17);
  SWARMCAP_CHECK(metres_per_unit > 0);
  units_per_metre_ = 1.0 / metres_per_unit;
  const Skeleton& s = skeleton_;
  const int nj = static_cast<int>(s.joints.size());
  auto plan = std::make_shared<Plan>();
  std::vector<std::vector<int>>& children = plan->children;
  children.resize(nj);
  std::vector<int> roots;
  for (int j = 0; j < nj; ++j) {
    const int p = s.joints[j].parent;
    SWARMCAP_CHECK(p < j);
    (p < 0 ? roots : children[p]).push_back(j);
  }
  std::vector<int>& order = plan->order;
  order.reserve(nj);
  {
    std::vector<int> todo(roots.rbegin(), roots.rend());
    while (!todo.empty()) {
      int j = todo.back();
      todo.pop_back();
      order.push_back(j);
      for (auto it = children[j].rbegin(); it != children[j].rend(); ++it) todo.push_back(*it);
    }
  }
  plan->joints.resize(nj);
  for (int j = 0; j < nj; ++j) plan->joints[j] = PlanJoint(s.joints[j]);
  plan_ = std::move(plan);
}

std::string BvhStreamWriter::Header(int num_frames, double frame_time_s, size_t reserve_bytes) const {
  SWARMCAP_CHECK(frame_time_s > 0);
  const Skeleton& s = skeleton_;
  const int decimals = decimals_;
  const double units_per_metre = units_per_metre_;
  const std::vector<std::vector<int>>& children = plan_->children;
  const std::vector<JointOut>& plan = plan_->joints;
  std::string out;
  out.reserve(4096 + reserve_bytes);
  out += "HIERARCHY\n";
  std::vector<int> open;  // joints whose '}' is still to be written
  auto close_top = [&]() {
    const int j = open.back();
    const int depth = static_cast<int>(open.size()) - 1;
    open.pop_back();
    // The grammar of strict readers: a joint holds child joints or one End
    // Site, never both. A joint with children loses its End Site (for ASF
    // bones it repeats the child's OFFSET); a leaf always gets one.
    if (children[j].empty()) {
      AppendIndent(&out, depth + 1);
      out += "End Site\n";
      AppendIndent(&out, depth + 1);
      out += "{\n";
      AppendIndent(&out, depth + 2);
      out += "OFFSET";
      AppendVector(&out, s.joints[j].end_site.value_or(Eigen::Vector3d::Zero()), units_per_metre,
                   decimals);
      out += '\n';
      AppendIndent(&out, depth + 1);
      out += "}\n";
    }
    AppendIndent(&out, depth);
    out += "}\n";
  };
  for (int j : plan_->order) {
    const SkeletonJoint& joint = s.joints[j];
    while (!open.empty() && open.back() != joint.parent) close_top();
    const int depth = static_cast<int>(open.size());
    AppendIndent(&out, depth);
    out += joint.parent < 0 ? "ROOT " : "JOINT ";
    out += joint.name;
    out += '\n';
    AppendIndent(&out, depth);
    out += "{\n";
    AppendIndent(&out, depth + 1);
    out += "OFFSET";
    AppendVector(&out, joint.offset, units_per_metre, decimals);
    out += '\n';
    SWARMCAP_CHECK(!plan[j].channels.empty());
    AppendIndent(&out, depth + 1);
    out += fmt::format("CHANNELS {}", plan[j].channels.size());
    for (Channel c : plan[j].channels) {
      out += ' ';
      out += ChannelName(c);
    }
    out += '\n';
    open.push_back(j);
  }
  while (!open.empty()) close_top();

  out += "MOTION\n";
  out += fmt::format("Frames: {}\n", num_frames);
  out += "Frame Time: ";
  AppendShortest(&out, frame_time_s);
  out += '\n';
  return out;
}

void BvhStreamWriter::AppendFrame(const Eigen::VectorXd& frame, std::string* out_text) const {
  SWARMCAP_CHECK(frame.size() == skeleton_.num_channels);
  std::string& out = *out_text;
  static constexpr int kZyx[3] = {2, 1, 0};
  bool first = true;
  for (int j : plan_->order) {
    const SkeletonJoint& joint = skeleton_.joints[j];
    const JointOut& p = plan_->joints[j];
    double euler[3] = {0, 0, 0};
    if (p.bake) {
      const Eigen::Matrix3d r = JointLocalTransform(joint, frame).linear();
      MatrixToEuler(r, kZyx, euler);
    }
    int baked = 0;
    for (size_t k = 0; k < p.channels.size(); ++k) {
      if (!first) out += ' ';
      first = false;
      double v;
      if (p.source[k] == kZeroChannel) {
        v = 0.0;
      } else if (p.source[k] < 0) {
        v = RadToDeg(euler[baked++]);
      } else {
        v = frame[joint.first_channel + p.source[k]];
        v = IsRotation(p.channels[k]) ? RadToDeg(v) : v * units_per_metre_;
      }
      AppendFixed(&out, v, decimals_);
    }
  }
  out += '\n';
}

std::string BvhToString(const MotionClip& clip, int decimals) {
  SWARMCAP_CHECK(decimals >= 0 && decimals <= 17);
  const Skeleton& s = clip.skeleton;
  const Motion& m = clip.motion;
  SWARMCAP_CHECK(clip.info.metres_per_unit > 0);
  SWARMCAP_CHECK(m.values.cols() == s.num_channels);
  SWARMCAP_CHECK(m.frame_time_s > 0);
  const BvhStreamWriter writer(s, clip.info.metres_per_unit, decimals);
  std::string out =
      writer.Header(m.num_frames(), m.frame_time_s, static_cast<size_t>(m.num_frames()) * s.num_channels * (decimals + 6));
  Eigen::VectorXd frame(s.num_channels);
  for (int f = 0; f < m.num_frames(); ++f) {
    frame = m.values.row(f).transpose();
    writer.AppendFrame(frame, &out);
  }
  return out;
}

void WriteBvh(const MotionClip& clip, const std::string& path, int decimals) {
  WriteFileAtomically(path, BvhToString(clip, decimals));
}

}  // namespace swarmcap
