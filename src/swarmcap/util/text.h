// Line-oriented text reading with precise error locations, shared by every
// reader (BVH, ASF/AMC, CSV, calibration files).
#pragma once

#include <cstdio>
#include <exception>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "swarmcap/util/error.h"

namespace swarmcap {

// Limits of every reader (docs/FORMATS.md, "Limits"): a file larger than
// max_bytes or with a line longer than max_line_bytes is refused before it
// is parsed, so no input can make a reader allocate without bound.
struct ReadLimits {
  long long max_bytes = 1LL << 30;      // 1 GiB
  long long max_line_bytes = 1LL << 20;  // 1 MiB
};

// Reads a whole regular file; throws InputError naming the file when it
// cannot, when it is a folder, a device, a FIFO or a socket (refused without
// opening it, so nothing blocks), when it exceeds `limits`, or when it is
// UTF-16/UTF-32 text (named by its byte-order mark). A UTF-8 byte-order mark
// is removed, so every reader sees the text after it.
std::string ReadFileToString(const std::string& path, const ReadLimits& limits = {});

// `text` as it may be echoed in a message: bytes that are not printable
// UTF-8 written as \xNN (\n, \r, \t as such), cut after max_chars
// characters with "... (N bytes)" appended, in single quotes.
std::string QuoteInput(std::string_view text, size_t max_chars = 60);
// An nlohmann::json exception's what() without its "[json.exception.x.N] "
// prefix (the text a user is shown; the library's name and code are not).
std::string JsonErrorText(const std::exception& e);

// The same escaping without quotes; *cut (optional) says whether it was cut.
std::string EscapeForTerminal(std::string_view text, size_t max_chars, bool* cut = nullptr);

// Writes `contents` to `path` atomically: a temporary file beside it is
// written, flushed and renamed, so a failure never leaves half a file.
void WriteFileAtomically(const std::string& path, const std::string& contents);

// A file written piece by piece (an output too long to hold in memory):
// text appended to buffer() goes to the file whenever it passes 1 MiB, and
// Close() writes the rest and checks every write. The caller makes it
// atomic by writing into a staging folder (io/output_folder.h): a file
// never closed is never committed. InputError naming `path` on failure.
class TextFileWriter {
 public:
  explicit TextFileWriter(const std::string& path);
  ~TextFileWriter();
  TextFileWriter(const TextFileWriter&) = delete;
  TextFileWriter& operator=(const TextFileWriter&) = delete;
  std::string* buffer() { return &buffer_; }
  // Writes the buffer out when it holds 1 MiB or more.
  void Flush(bool force = false);
  void Close();

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
  std::string buffer_;
};

// Splits on '\n', strips a trailing '\r' from every line (CRLF or LF).
std::vector<std::string> SplitLines(const std::string& text);

// Splits on spaces and tabs, dropping empty tokens.
std::vector<std::string_view> SplitWhitespace(std::string_view line);

// Splits on a delimiter, keeping empty fields.
std::vector<std::string_view> SplitDelimited(std::string_view line, char delim);

std::string_view Trim(std::string_view s);
std::string ToLower(std::string_view s);
bool StartsWith(std::string_view s, std::string_view prefix);

// Parses a complete token as a finite double (or int). On failure throws
// InputError(where, "expected WHAT, got 'TOKEN'"). Non-finite values
// (nan, inf) are rejected unless allow_nonfinite.
double ParseDouble(std::string_view token, const SourceLocation& where,
                   const char* what = "a number", bool allow_nonfinite = false);
long ParseInt(std::string_view token, const SourceLocation& where,
              const char* what = "an integer");

// The two sides of a `--frames A:B` argument, each an integer or empty
// (nullopt). UsageError "--frames expects A:B, got ..." without a ':', and
// "--frames: expected a frame number, got ..." for a side that is not an
// integer. The caller checks the range.
struct FrameRangeArg {
  std::optional<long> begin, end;
};
FrameRangeArg SplitFrameRangeArg(const std::string& text);

}  // namespace swarmcap
