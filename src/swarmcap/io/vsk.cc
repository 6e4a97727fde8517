#include "swarmcap/io/vsk.h"

#include <algorithm>
#include <map>

#include <fmt/core.h>

#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap {
namespace {

struct Tag {
  std::string name;  // "Marker", "/Segment", ...
  std::map<std::string, std::string> attributes;
  int line = 0;
};

// Every start/end tag of the document, attributes parsed; comments,
// declarations and processing instructions skipped.
std::vector<Tag> ScanTags(const std::string& text, const std::string& file) {
  std::vector<Tag> tags;
  int line = 1;
  size_t i = 0;
  auto count_lines = [&](size_t from, size_t to) {
    line += static_cast<int>(std::count(text.begin() + static_cast<long>(from), text.begin() + static_cast<long>(to), '\n'));
  };
  while (true) {
    const size_t lt = text.find('<', i);
    if (lt == std::string::npos) break;
    count_lines(i, lt);
    if (text.compare(lt, 4, "<!--") == 0) {
      const size_t end = text.find("-->", lt);
      if (end == std::string::npos) throw InputError(file, line, "", "unterminated comment");
      count_lines(lt, end);
      i = end + 3;
      continue;
    }
    if (lt + 1 < text.size() && (text[lt + 1] == '?' || text[lt + 1] == '!')) {
      const size_t end = text.find('>', lt);
      if (end == std::string::npos) throw InputError(file, line, "", "unterminated declaration");
      count_lines(lt, end);
      i = end + 1;
      continue;
    }
    Tag tag;
    tag.line = line;
    size_t p = lt + 1;
    while (p < text.size() && !std::isspace(static_cast<unsigned char>(text[p])) && text[p] != '>' &&
           !(text[p] == '/' && p > lt + 1)) {
      ++p;
    }
    tag.name = text.substr(lt + 1, p - lt - 1);
    while (true) {
      while (p < text.size() && std::isspace(static_cast<unsigned char>(text[p]))) ++p;
      if (p >= text.size()) throw InputError(file, tag.line, tag.name, "unterminated tag");
      if (text[p] == '>') break;
      if (text[p] == '/') {
        ++p;
        continue;
      }
      const size_t eq = text.find('=', p);
      if (eq == std::string::npos) throw InputError(file, tag.line, tag.name, "attribute without a value");
      std::string key(Trim(std::string_view(text).substr(p, eq - p)));
      size_t q = eq + 1;
      while (q < text.size() && std::isspace(static_cast<unsigned char>(text[q]))) ++q;
      if (q >= text.size() || (text[q] != '"' && text[q] != '\'')) {
        throw InputError(file, tag.line, key, "attribute value must be quoted");
      }
      const size_t close = text.find(text[q], q + 1);
      if (close == std::string::npos) throw InputError(file, tag.line, key, "unterminated attribute value");
      tag.attributes[key] = text.substr(q + 1, close - q - 1);
      p = close + 1;
    }
    count_lines(lt, p);
    i = p + 1;
    tags.push_back(std::move(tag));
  }
  return tags;
}

double Component(std::string_view token, const std::map<std::string, double>& params, const SourceLocation& where) {
  bool negate = false;
  if (!token.empty() && (token[0] == '-' || token[0] == '+')) {
    std::string_view rest = token.substr(1);
    if (!rest.empty() && (std::isalpha(static_cast<unsigned char>(rest[0])) || rest[0] == '_')) {
      negate = token[0] == '-';
      token = rest;
    }
  }
  if (!token.empty() && (std::isalpha(static_cast<unsigned char>(token[0])) || token[0] == '_')) {
    auto it = params.find(std::string(token));
    if (it == params.end()) throw InputError(where, fmt::format("unknown parameter '{}'", token));
    return negate ? -it->second : it->second;
  }
  return ParseDouble(token, where, "a number or a parameter name");
}

}  // namespace

VskTemplate ParseVsk(const std::string& text, const std::string& file) {
  const std::vector<Tag> tags = ScanTags(text, file);
  if (std::none_of(tags.begin(), tags.end(), [](const Tag& t) { return t.name == "KinematicModel"; })) {
    throw InputError(file, 1, "KinematicModel", "not a Vicon VSK (no <KinematicModel>)");
  }
  VskTemplate vsk;
  std::map<std::string, double> params;
  for (const Tag& t : tags) {
    if (t.name != "Parameter") continue;
    auto name = t.attributes.find("NAME");
    auto value = t.attributes.find("VALUE");
    if (name == t.attributes.end()) throw InputError(file, t.line, "Parameter", "no NAME");
    // A parameter without VALUE (a prior) is left out: markers that need it fail by name.
    if (value == t.attributes.end()) continue;
    params[name->second] = ParseDouble(value->second, {file, t.line, name->second});
  }
  vsk.num_parameters = static_cast<int>(params.size());
  vsk.markers.source = file;
  bool in_marker_set = false;
  for (const Tag& t : tags) {
    if (t.name == "Segment" && t.attributes.count("NAME")) vsk.segments.push_back(t.attributes.at("NAME"));
    if (t.name == "MarkerSet") {
      in_marker_set = true;
      if (t.attributes.count("NAME")) vsk.markers.name = t.attributes.at("NAME");
    }
    if (t.name == "/MarkerSet") in_marker_set = false;
    if (t.name != "Marker" || !in_marker_set) continue;
    auto get = [&](const char* key) -> const std::string& {
      auto it = t.attributes.find(key);
      if (it == t.attributes.end()) throw InputError(file, t.line, std::string("Marker ") + key, "missing");
      return it->second;
    };
    MarkerSetEntry e;
    e.label = get("NAME");
    e.source_segment = get("SEGMENT");
    e.segment = ModelSegmentOfViconSegment(e.source_segment);
    const auto parts = SplitWhitespace(get("POSITION"));
    if (parts.size() != 3) throw InputError(file, t.line, e.label, "POSITION needs 3 components");
    for (int k = 0; k < 3; ++k) {
      e.offset_m[k] = 0.001 * Component(parts[static_cast<size_t>(k)], params, {file, t.line, e.label});
    }
    if (vsk.markers.Find(e.label) >= 0) throw InputError(file, t.line, e.label, "marker listed twice");
    vsk.markers.markers.push_back(std::move(e));
  }
  if (vsk.markers.markers.empty()) throw InputError(file, 0, "MarkerSet", "no <Marker> in a <MarkerSet>");
  return vsk;
}

VskTemplate ReadVsk(const std::string& path) { return ParseVsk(ReadFileToString(path), path); }

}  // namespace swarmcap
