#include "swarmcap/util/text.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

namespace swarmcap {

std::string ReadFileToString(const std::string& path, const ReadLimits& limits) {
  if (path.empty()) throw InputError("(empty file name)", 0, "", "no file given");
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) {
    const int err = errno;
    throw InputError(path, 0, "", err == ENOENT ? std::string("no such file") : std::string("cannot open file: ") + std::strerror(err));
  }
  if (S_ISDIR(st.st_mode)) throw InputError(path, 0, "", "is a folder, not a file");
  if (!S_ISREG(st.st_mode)) throw InputError(path, 0, "", "is not a regular file (a device, FIFO or socket); refused");
  if (st.st_size > limits.max_bytes) {
    throw InputError(path, 0, "", "is " + std::to_string(st.st_size) + " bytes, more than the limit of " +
                                      std::to_string(limits.max_bytes) + " bytes");
  }
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw InputError(path, 0, "", std::string("cannot open file: ") + std::strerror(errno));
  std::string text;
  text.reserve(static_cast<size_t>(st.st_size));
  char buf[65536];
  while (true) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int err = errno;
      ::close(fd);
      throw InputError(path, 0, "", std::string("read error: ") + std::strerror(err));
    }
    if (n == 0) break;
    text.append(buf, static_cast<size_t>(n));
    if (static_cast<long long>(text.size()) > limits.max_bytes) {
      ::close(fd);
      throw InputError(path, 0, "", "grew past the limit of " + std::to_string(limits.max_bytes) + " bytes");
    }
  }
  ::close(fd);
  if (StartsWith(text, "\xEF\xBB\xBF")) text.erase(0, 3);  // UTF-8 byte-order mark
  if (StartsWith(text, std::string_view("\xFF\xFE\0\0", 4)) || StartsWith(text, std::string_view("\0\0\xFE\xFF", 4))) {
    throw InputError(path, 1, "", "is UTF-32 text (byte-order mark); save it as UTF-8");
  }
  if (StartsWith(text, "\xFF\xFE") || StartsWith(text, "\xFE\xFF")) {
    throw InputError(path, 1, "", "is UTF-16 text (byte-order mark); save it as UTF-8");
  }
  long long line_start = 0;
  int line = 1;
  for (size_t i = 0; i <= text.size(); ++i) {
    if (i == text.size() || text[i] == '\n') {
      if (static_cast<long long>(i) - line_start > limits.max_line_bytes) {
        throw InputError(path, line, "", "line is longer than the limit of " +
                                             std::to_string(limits.max_line_bytes) + " bytes");
      }
      line_start = static_cast<long long>(i) + 1;
      ++line;
    }
  }
  return text;
}

std::string EscapeForTerminal(std::string_view text, size_t max_chars, bool* cut) {
  std::string out;
  size_t chars = 0, i = 0;
  static const char* const kHex = "0123456789abcdef";
  auto hex = [&](unsigned char c) {
    out += "\\x";
    out += kHex[c >> 4];
    out += kHex[c & 15];
  };
  while (i < text.size() && chars < max_chars) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    ++chars;
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c < 0x20 || c == 0x7f) {
      hex(c);
    } else if (c < 0x80) {
      out += static_cast<char>(c);
    } else {
      // A well-formed UTF-8 sequence passes whole; any other byte is escaped.
      const size_t len = (c & 0xE0) == 0xC0 ? 2 : (c & 0xF0) == 0xE0 ? 3 : (c & 0xF8) == 0xF0 ? 4 : 0;
      bool ok = len > 0 && c >= 0xC2 && c <= 0xF4 && i + len <= text.size();
      for (size_t k = 1; ok && k < len; ++k) ok = (static_cast<unsigned char>(text[i + k]) & 0xC0) == 0x80;
      if (ok) {
        out.append(text.substr(i, len));
        i += len;
        continue;
      }
      hex(c);
    }
    ++i;
  }
  if (cut) *cut = i < text.size();
  return out;
}

std::string JsonErrorText(const std::exception& e) {
  std::string s = e.what();
  if (StartsWith(s, "[json.exception.")) {
    const size_t close = s.find("] ");
    if (close != std::string::npos) s.erase(0, close + 2);
  }
  return s;
}

std::string QuoteInput(std::string_view text, size_t max_chars) {
  bool cut = false;
  std::string out = "'" + EscapeForTerminal(text, max_chars, &cut) + "'";
  if (cut) out += "... (" + std::to_string(text.size()) + " bytes)";
  return out;
}

void WriteFileAtomically(const std::string& path, const std::string& contents) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(path, 0, "", "cannot open file for writing");
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.flush();
    if (!out) {
      std::remove(tmp.c_str());
      throw InputError(path, 0, "", "write error");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw InputError(path, 0, "", "cannot rename temporary file into place");
  }
}

TextFileWriter::TextFileWriter(const std::string& path) : path_(path) {
  file_ = std::fopen(path.c_str(), "wb");
  if (!file_) throw InputError(path, 0, "", "cannot open file for writing");
}

TextFileWriter::~TextFileWriter() {
  if (file_) std::fclose(file_);
}

void TextFileWriter::Flush(bool force) {
  SWARMCAP_CHECK(file_ != nullptr);
  if (!force && buffer_.size() < (1u << 20)) return;
  if (!buffer_.empty() && std::fwrite(buffer_.data(), 1, buffer_.size(), file_) != buffer_.size()) {
    throw InputError(path_, 0, "", "write error");
  }
  buffer_.clear();
}

void TextFileWriter::Close() {
  Flush(true);
  const bool ok = std::fflush(file_) == 0;
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!ok || !closed) throw InputError(path_, 0, "", "write error");
}

std::vector<std::string> SplitLines(const std::string& text) {
  std::vector<std::string> lines;
  size_t start = 0;
  while (start <= text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(std::move(line));
    if (end == text.size()) break;
    start = end + 1;
  }
  if (!lines.empty() && lines.back().empty()) lines.pop_back();
  return lines;
}

std::vector<std::string_view> SplitWhitespace(std::string_view line) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
    if (j > i) out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

std::vector<std::string_view> SplitDelimited(std::string_view line, char delim) {
  std::vector<std::string_view> out;
  size_t start = 0;
  while (true) {
    size_t end = line.find(delim, start);
    if (end == std::string_view::npos) {
      out.push_back(line.substr(start));
      break;
    }
    out.push_back(line.substr(start, end - start));
    start = end + 1;
  }
  return out;
}

std::string_view Trim(std::string_view s) {
  size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

std::string ToLower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

bool StartsWith(std::string_view s, std::string_view prefix) {
  return s.substr(0, prefix.size()) == prefix;
}

double ParseDouble(std::string_view token, const SourceLocation& where,
                   const char* what, bool allow_nonfinite) {
  std::string t(Trim(token));
  if (t.empty()) throw InputError(where, std::string("expected ") + what + ", got an empty value");
  errno = 0;
  char* end = nullptr;
  double v = std::strtod(t.c_str(), &end);
  if (end != t.c_str() + t.size() || errno == ERANGE) {
    throw InputError(where, std::string("expected ") + what + ", got " + QuoteInput(t));
  }
  if (!allow_nonfinite && !std::isfinite(v)) {
    throw InputError(where, std::string("expected ") + what + " (finite), got " + QuoteInput(t));
  }
  return v;
}

long ParseInt(std::string_view token, const SourceLocation& where, const char* what) {
  std::string t(Trim(token));
  if (t.empty()) throw InputError(where, std::string("expected ") + what + ", got an empty value");
  errno = 0;
  char* end = nullptr;
  long v = std::strtol(t.c_str(), &end, 10);
  if (end != t.c_str() + t.size() || errno == ERANGE) {
    throw InputError(where, std::string("expected ") + what + ", got " + QuoteInput(t));
  }
  return v;
}

FrameRangeArg SplitFrameRangeArg(const std::string& text) {
  const size_t colon = text.find(':');
  if (colon == std::string::npos) throw UsageError("--frames expects A:B, got " + QuoteInput(text));
  const SourceLocation where{"--frames", 0, ""};
  FrameRangeArg r;
  try {
    const std::string a = text.substr(0, colon), b = text.substr(colon + 1);
    if (!a.empty()) r.begin = ParseInt(a, where, "a frame number");
    if (!b.empty()) r.end = ParseInt(b, where, "a frame number");
  } catch (const InputError& e) {
    throw UsageError(std::string("--frames: ") + e.message());
  }
  return r;
}

}  // namespace swarmcap
