// A strict BVH grammar checker for tests: what Blender's and
// MotionBuilder-style importers accept, written independently of
// swarmcap's reader (which is lenient on purpose).
//
//   file      := "HIERARCHY" root+ motion
//   root      := "ROOT" NAME "{" offset channels (joint+ | endsite) "}"
//   joint     := "JOINT" NAME "{" offset channels (joint+ | endsite) "}"
//   endsite   := "End" "Site" "{" offset "}"
//   offset    := "OFFSET" NUM NUM NUM
//   channels  := "CHANNELS" N CHANNEL{N}      (N >= 1; no channel twice; 0 or 3 rotations)
//   motion    := "MOTION" "Frames:" INT "Frame Time:" NUM  line{INT}
//   line      := NUM{total channels}
//
// Every keyword on its own line, exactly as spelled (case included), names
// without spaces or braces, unique joint names, numbers finite. Returns ""
// when the text is valid, else "line N: what is wrong".
#pragma once

#include <cmath>
#include <cstdlib>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace swarmcap::testing {

inline std::string CheckStrictBvh(const std::string& text) {
  std::vector<std::vector<std::string>> lines;
  {
    std::istringstream in(text);
    std::string line;
    while (std::getline(in, line)) {
      if (!line.empty() && line.back() == '\r') line.pop_back();
      std::istringstream ls(line);
      std::vector<std::string> tokens;
      std::string t;
      while (ls >> t) tokens.push_back(t);
      lines.push_back(tokens);
    }
  }
  size_t li = 0;
  auto err = [&](const std::string& what) { return "line " + std::to_string(li + 1) + ": " + what; };
  auto skip_blank = [&] {
    while (li < lines.size() && lines[li].empty()) ++li;
  };
  auto is_number = [](const std::string& s, double* v) {
    char* end = nullptr;
    *v = std::strtod(s.c_str(), &end);
    return !s.empty() && end == s.c_str() + s.size() && std::isfinite(*v);
  };
  auto expect_line = [&](const std::vector<std::string>& want) -> std::string {
    skip_blank();
    if (li >= lines.size()) return err("file ends, expected '" + want[0] + "'");
    if (lines[li] != want) return err("expected '" + want[0] + "...'");
    ++li;
    return "";
  };
  auto offset = [&]() -> std::string {
    skip_blank();
    if (li >= lines.size() || lines[li].size() != 4 || lines[li][0] != "OFFSET") {
      return err("expected 'OFFSET x y z'");
    }
    double v;
    for (int k = 1; k < 4; ++k) {
      if (!is_number(lines[li][k], &v)) return err("OFFSET value is not a number");
    }
    ++li;
    return "";
  };
  int total_channels = 0;
  std::set<std::string> names;
  static const std::set<std::string> kChannels = {"Xposition", "Yposition", "Zposition",
                                                  "Xrotation", "Yrotation", "Zrotation"};
  auto channels = [&]() -> std::string {
    skip_blank();
    if (li >= lines.size() || lines[li].size() < 2 || lines[li][0] != "CHANNELS") {
      return err("expected 'CHANNELS N ...' (every joint needs one)");
    }
    const int n = std::atoi(lines[li][1].c_str());
    if (n < 1 || n > 6 || std::to_string(n) != lines[li][1]) return err("bad channel count");
    if (static_cast<int>(lines[li].size()) != 2 + n) return err("channel count does not match the names");
    std::set<std::string> seen;
    for (int k = 0; k < n; ++k) {
      const std::string& c = lines[li][2 + k];
      if (!kChannels.count(c)) return err("unknown channel '" + c + "'");
      if (!seen.insert(c).second) return err("channel '" + c + "' twice");
    }
    // Blender's importer knows a joint's rotation order only from three
    // rotation channels: none or all three.
    const int rotations = static_cast<int>(seen.count("Xrotation") + seen.count("Yrotation") + seen.count("Zrotation"));
    if (rotations != 0 && rotations != 3) return err("a joint with 1 or 2 rotation channels (readers need 0 or 3)");
    total_channels += n;
    ++li;
    return "";
  };
  // A ROOT or JOINT block, the keyword line at li.
  std::function<std::string(const std::string&)> joint = [&](const std::string& keyword) -> std::string {
    skip_blank();
    if (li >= lines.size() || lines[li].size() != 2 || lines[li][0] != keyword) {
      return err("expected '" + keyword + " NAME' (one name, no spaces)");
    }
    const std::string name = lines[li][1];
    if (name.find_first_of("{}") != std::string::npos) return err("brace in a joint name");
    if (!names.insert(name).second) return err("joint '" + name + "' twice");
    ++li;
    if (std::string e = expect_line({"{"}); !e.empty()) return e;
    if (std::string e = offset(); !e.empty()) return e;
    if (std::string e = channels(); !e.empty()) return e;
    skip_blank();
    if (li < lines.size() && lines[li] == std::vector<std::string>{"End", "Site"}) {
      ++li;
      if (std::string e = expect_line({"{"}); !e.empty()) return e;
      if (std::string e = offset(); !e.empty()) return e;
      if (std::string e = expect_line({"}"}); !e.empty()) return e;
      skip_blank();
      if (li < lines.size() && !lines[li].empty() && lines[li][0] != "}") {
        return err("End Site beside child joints of '" + name + "'");
      }
      return expect_line({"}"});
    }
    int children = 0;
    while (true) {
      skip_blank();
      if (li >= lines.size()) return err("file ends inside joint '" + name + "'");
      if (lines[li][0] == "}") break;
      if (lines[li][0] == "End") return err("End Site beside child joints of '" + name + "'");
      if (std::string e = joint("JOINT"); !e.empty()) return e;
      ++children;
    }
    if (children == 0) return err("joint '" + name + "' has neither child joints nor an End Site");
    return expect_line({"}"});
  };

  if (std::string e = expect_line({"HIERARCHY"}); !e.empty()) return e;
  int roots = 0;
  while (true) {
    skip_blank();
    if (li >= lines.size()) return err("file ends before MOTION");
    if (lines[li] == std::vector<std::string>{"MOTION"}) break;
    if (std::string e = joint("ROOT"); !e.empty()) return e;
    ++roots;
  }
  if (roots == 0) return err("no ROOT");
  ++li;
  skip_blank();
  if (li >= lines.size() || lines[li].size() != 2 || lines[li][0] != "Frames:") return err("expected 'Frames: N'");
  const long frames = std::atol(lines[li][1].c_str());
  if (frames < 1 || std::to_string(frames) != lines[li][1]) return err("bad frame count");
  ++li;
  skip_blank();
  double v;
  if (li >= lines.size() || lines[li].size() != 3 || lines[li][0] != "Frame" || lines[li][1] != "Time:" ||
      !is_number(lines[li][2], &v) || !(v > 0)) {
    return err("expected 'Frame Time: SECONDS'");
  }
  ++li;
  long rows = 0;
  for (; li < lines.size(); ++li) {
    if (lines[li].empty()) {
      // Only trailing blank lines.
      for (size_t k = li; k < lines.size(); ++k) {
        if (!lines[k].empty()) return err("blank line between frames");
      }
      break;
    }
    if (static_cast<int>(lines[li].size()) != total_channels) {
      return err("expected " + std::to_string(total_channels) + " values, got " +
                 std::to_string(lines[li].size()));
    }
    for (const std::string& t : lines[li]) {
      if (!is_number(t, &v)) return err("motion value '" + t + "' is not a number");
    }
    ++rows;
  }
  if (rows != frames) return "Frames: " + std::to_string(frames) + " but " + std::to_string(rows) + " frame lines";
  return "";
}

}  // namespace swarmcap::testing
