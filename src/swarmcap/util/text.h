// Line-oriented text reading with precise error locations, shared by every
// reader (BVH, ASF/AMC, CSV, calibration files).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "swarmcap/util/error.h"

namespace swarmcap {

// Reads a whole file; throws InputError naming the file when it cannot.
std::string ReadFileToString(const std::string& path);

// Writes `contents` to `path` atomically: a temporary file beside it is
// written, flushed and renamed, so a failure never leaves half a file.
void WriteFileAtomically(const std::string& path, const std::string& contents);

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

}  // namespace swarmcap
