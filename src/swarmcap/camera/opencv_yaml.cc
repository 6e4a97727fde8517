#include "swarmcap/camera/opencv_yaml.h"

#include <fmt/format.h>

#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap {

const OpenCvYamlValue* OpenCvYaml::Find(std::string_view key) const {
  for (const auto& [k, v] : entries) {
    if (k == key) return &v;
  }
  return nullptr;
}

namespace {

struct Token {
  std::string text;
  int line;
};

class Parser {
 public:
  Parser(const std::string& text, const std::string& file) : file_(file) {
    lines_ = SplitLines(text);
    for (std::string& l : lines_) l = StripComment(l);
  }

  OpenCvYaml Parse() {
    OpenCvYaml out;
    out.file = file_;
    size_t i = 0;
    while (i < lines_.size() && Trim(lines_[i]).empty()) ++i;
    if (i == lines_.size() || !StartsWith(Trim(lines_[i]), "%YAML")) {
      throw InputError(file_, i == lines_.size() ? 0 : static_cast<int>(i) + 1, "",
                       "expected the OpenCV FileStorage header '%YAML:1.0'");
    }
    ++i;
    while (i < lines_.size()) {
      const std::string_view line = lines_[i];
      const std::string_view trimmed = Trim(line);
      if (trimmed.empty() || trimmed == "---") {
        ++i;
        continue;
      }
      const int line_no = static_cast<int>(i) + 1;
      if (trimmed == "...") break;  // end of document
      if (Indent(line) > 0) {
        throw Error(line_no, "", "unexpected indented line, expected 'key: value'");
      }
      const size_t colon = FindColon(trimmed);
      if (colon == std::string_view::npos) {
        throw Error(line_no, "", fmt::format("expected 'key: value', got '{}'", trimmed));
      }
      std::string key(Trim(trimmed.substr(0, colon)));
      if (key.empty() || key.find_first_of(" \t\"'{}[],") != std::string::npos) {
        throw Error(line_no, key, "expected a plain key before ':'");
      }
      if (out.Find(key)) throw Error(line_no, key, "key appears twice");
      const std::string_view rest = Trim(trimmed.substr(colon + 1));
      OpenCvYamlValue value;
      value.line = line_no;
      ++i;
      if (StartsWith(rest, "!!opencv-matrix")) {
        if (!Trim(rest.substr(15)).empty()) {
          throw Error(line_no, key, "unexpected text after '!!opencv-matrix'");
        }
        ParseMatrix(key, &i, &value);
      } else if (StartsWith(rest, "!!")) {
        throw Error(line_no, key, fmt::format("unsupported YAML tag '{}'", rest));
      } else if (StartsWith(rest, "[")) {
        value.kind = OpenCvYamlValue::Kind::kList;
        for (Token& t : GatherFlow(key, rest, line_no, &i)) {
          value.items.push_back(Unquote(t.text, t.line, key));
        }
      } else if (StartsWith(rest, "{") || StartsWith(rest, "&") || StartsWith(rest, "*") ||
                 StartsWith(rest, "|") || StartsWith(rest, ">")) {
        throw Error(line_no, key, "unsupported YAML construct (flow maps, anchors, block scalars)");
      } else if (rest.empty() && NextIsIndented(i)) {
        ParseBlockList(key, &i, &value);
      } else {
        value.kind = OpenCvYamlValue::Kind::kScalar;
        value.scalar = Unquote(rest, line_no, key);
      }
      out.entries.emplace_back(std::move(key), std::move(value));
    }
    return out;
  }

 private:
  InputError Error(int line, const std::string& field, const std::string& message) const {
    return InputError(file_, line, field, message);
  }

  static std::string StripComment(const std::string& line) {
    char quote = 0;
    for (size_t k = 0; k < line.size(); ++k) {
      const char c = line[k];
      if (quote) {
        if (c == quote) quote = 0;
      } else if (c == '"' || c == '\'') {
        quote = c;
      } else if (c == '#' && (k == 0 || line[k - 1] == ' ' || line[k - 1] == '\t')) {
        return line.substr(0, k);
      }
    }
    return line;
  }

  static int Indent(std::string_view line) {
    int n = 0;
    while (n < static_cast<int>(line.size()) && (line[n] == ' ' || line[n] == '\t')) ++n;
    return n;
  }

  // The ':' that ends a key (followed by a space or the end of the line),
  // outside quotes.
  static size_t FindColon(std::string_view s) {
    char quote = 0;
    for (size_t k = 0; k < s.size(); ++k) {
      const char c = s[k];
      if (quote) {
        if (c == quote) quote = 0;
      } else if (c == '"' || c == '\'') {
        quote = c;
      } else if (c == ':' && (k + 1 == s.size() || s[k + 1] == ' ' || s[k + 1] == '\t')) {
        return k;
      }
    }
    return std::string_view::npos;
  }

  bool NextIsIndented(size_t i) const {
    while (i < lines_.size() && Trim(lines_[i]).empty()) ++i;
    return i < lines_.size() && Indent(lines_[i]) > 0;
  }

  std::string Unquote(std::string_view s, int line, const std::string& key) const {
    s = Trim(s);
    if (s.empty() || (s[0] != '"' && s[0] != '\'')) return std::string(s);
    const char q = s[0];
    if (s.size() < 2 || s.back() != q) throw Error(line, key, fmt::format("unterminated quote in {}", s));
    std::string out;
    for (size_t k = 1; k + 1 < s.size(); ++k) {
      if (q == '"' && s[k] == '\\' && k + 2 < s.size()) {
        out += s[++k];
      } else {
        out += s[k];
      }
    }
    return out;
  }

  // The comma-separated items of a flow list that starts with '[' in `rest`
  // (on line `line_no`) and may continue over the following lines (*i is the
  // next unread line and is advanced past the closing ']').
  std::vector<Token> GatherFlow(const std::string& key, std::string_view rest, int line_no,
                                size_t* i) const {
    std::vector<Token> tokens;
    std::string current;
    int current_line = line_no;
    char quote = 0;
    bool closed = false;
    std::string_view text = rest.substr(1);
    int line = line_no;
    auto finish_token = [&](bool at_close) {
      std::string t(Trim(current));
      if (t.empty()) {
        if (!(at_close && tokens.empty())) throw Error(line, key, "empty item in a [ ... ] list");
      } else {
        tokens.push_back({t, current_line});
      }
      current.clear();
    };
    while (true) {
      for (size_t k = 0; k < text.size(); ++k) {
        const char c = text[k];
        if (closed) {
          if (c != ' ' && c != '\t') {
            throw Error(line, key, fmt::format("unexpected text after ']': '{}'", text.substr(k)));
          }
          continue;
        }
        if (quote) {
          if (c == quote) quote = 0;
          current += c;
        } else if (c == '"' || c == '\'') {
          quote = c;
          current += c;
        } else if (c == ',') {
          finish_token(false);
        } else if (c == ']') {
          finish_token(true);
          closed = true;
        } else if (c == '[' || c == '{') {
          throw Error(line, key, "nested lists are not supported");
        } else {
          if (Trim(current).empty()) current_line = line;
          current += c;
        }
      }
      if (closed) return tokens;
      if (quote) throw Error(line, key, "unterminated quote");
      current += ' ';
      if (*i >= lines_.size()) throw Error(line_no, key, "the '[' list is never closed by ']'");
      line = static_cast<int>(*i) + 1;
      text = lines_[*i];
      ++*i;
      if (Indent(text) == 0 && !Trim(text).empty()) {
        throw Error(line, key, "the '[' list is not closed by ']' before the next key");
      }
    }
  }

  void ParseBlockList(const std::string& key, size_t* i, OpenCvYamlValue* value) const {
    value->kind = OpenCvYamlValue::Kind::kList;
    while (*i < lines_.size()) {
      const std::string_view line = lines_[*i];
      const std::string_view trimmed = Trim(line);
      if (trimmed.empty()) {
        ++*i;
        continue;
      }
      if (Indent(line) == 0) break;
      const int line_no = static_cast<int>(*i) + 1;
      if (trimmed[0] != '-' || (trimmed.size() > 1 && trimmed[1] != ' ' && trimmed[1] != '\t')) {
        throw Error(line_no, key,
                    "expected a '- item' line (nested maps are not supported)");
      }
      const std::string_view item = Trim(trimmed.substr(1));
      if (StartsWith(item, "[") || StartsWith(item, "{") || StartsWith(item, "-") ||
          FindColon(item) != std::string_view::npos) {
        throw Error(line_no, key, "list items must be scalars");
      }
      value->items.push_back(Unquote(item, line_no, key));
      ++*i;
    }
  }

  void ParseMatrix(const std::string& key, size_t* i, OpenCvYamlValue* value) const {
    value->kind = OpenCvYamlValue::Kind::kMatrix;
    int rows_line = 0, cols_line = 0, data_line = 0;
    std::vector<Token> data;
    bool has_dt = false;
    while (*i < lines_.size()) {
      const std::string_view line = lines_[*i];
      const std::string_view trimmed = Trim(line);
      if (trimmed.empty()) {
        ++*i;
        continue;
      }
      if (Indent(line) == 0) break;
      const int line_no = static_cast<int>(*i) + 1;
      ++*i;
      const size_t colon = FindColon(trimmed);
      if (colon == std::string_view::npos) {
        throw Error(line_no, key, fmt::format("expected rows, cols, dt or data, got '{}'", trimmed));
      }
      const std::string_view name = Trim(trimmed.substr(0, colon));
      const std::string_view rest = Trim(trimmed.substr(colon + 1));
      const SourceLocation where{file_, line_no, key + "." + std::string(name)};
      if (name == "rows") {
        if (rows_line) throw Error(line_no, key, "'rows' given twice");
        rows_line = line_no;
        value->rows = static_cast<int>(ParseInt(rest, where, "a positive integer"));
        if (value->rows <= 0 || value->rows > 100000) throw InputError(where, "expected a positive integer");
      } else if (name == "cols") {
        if (cols_line) throw Error(line_no, key, "'cols' given twice");
        cols_line = line_no;
        value->cols = static_cast<int>(ParseInt(rest, where, "a positive integer"));
        if (value->cols <= 0 || value->cols > 100000) throw InputError(where, "expected a positive integer");
      } else if (name == "dt") {
        value->dt = Unquote(rest, line_no, key);
        if (value->dt.size() != 1 || std::string_view("ucwsifd").find(value->dt[0]) == std::string_view::npos) {
          throw InputError(where, fmt::format("expected an OpenCV type code (d, f, i, ...), got '{}'", rest));
        }
        has_dt = true;
      } else if (name == "data") {
        if (data_line) throw Error(line_no, key, "'data' given twice");
        data_line = line_no;
        if (!StartsWith(rest, "[")) throw InputError(where, "expected '[' to open the data list");
        data = GatherFlow(key, rest, line_no, i);
      } else {
        throw Error(line_no, key, fmt::format("unexpected '{}' in an opencv-matrix", name));
      }
    }
    if (!rows_line) throw Error(value->line, key, "the opencv-matrix has no 'rows'");
    if (!cols_line) throw Error(value->line, key, "the opencv-matrix has no 'cols'");
    if (!has_dt) throw Error(value->line, key, "the opencv-matrix has no 'dt'");
    if (!data_line) throw Error(value->line, key, "the opencv-matrix has no 'data'");
    const size_t expected = static_cast<size_t>(value->rows) * static_cast<size_t>(value->cols);
    if (data.size() != expected) {
      throw Error(data_line, key,
                  fmt::format("expected rows x cols = {} x {} = {} values in data, got {}",
                              value->rows, value->cols, expected, data.size()));
    }
    value->data.reserve(expected);
    for (const Token& t : data) {
      value->data.push_back(ParseDouble(t.text, {file_, t.line, key}, "a number"));
    }
  }

  std::string file_;
  std::vector<std::string> lines_;
};

}  // namespace

OpenCvYaml ParseOpenCvYaml(const std::string& text, const std::string& file) {
  return Parser(text, file).Parse();
}

OpenCvYaml ReadOpenCvYaml(const std::string& path) {
  return ParseOpenCvYaml(ReadFileToString(path), path);
}

}  // namespace swarmcap
