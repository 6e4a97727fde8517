#include "swarmcap/util/error.h"

#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "swarmcap/util/text.h"

namespace swarmcap {
namespace {
std::string Format(const SourceLocation& where, const std::string& message) {
  std::string out;
  out.reserve(where.file.size() + where.field.size() + message.size() + 32);
  // Every part may come from the input: escaped and bounded, so that no raw
  // byte or huge token reaches the terminal (readers quote what they echo
  // with QuoteInput, which cuts it to 60 characters).
  if (!where.file.empty()) {
    out.append(EscapeForTerminal(where.file, 300));
    if (where.line > 0) {
      out.push_back(':');
      out.append(std::to_string(where.line));
    }
    out.append(": ");
  }
  if (!where.field.empty()) {
    out.append("field '");
    out.append(EscapeForTerminal(where.field, 80));
    out.append("': ");
  }
  bool cut = false;
  out.append(EscapeForTerminal(message, 2000, &cut));
  if (cut) out.append("...");
  return out;
}
}  // namespace

InputError::InputError(const SourceLocation& where, const std::string& message)
    : std::runtime_error(Format(where, message)), where_(where), message_(message) {}

void CheckFailed(const char* expr, const char* file, int line,
                 const std::string& message) {
  std::fprintf(stderr, "swarmcap: check failed at %s:%d: %s %s\n", file, line,
               expr, message.c_str());
  std::abort();
}

}  // namespace swarmcap
