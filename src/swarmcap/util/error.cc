#include "swarmcap/util/error.h"

#include <cstdio>
#include <cstdlib>
#include <string_view>

namespace swarmcap {
namespace {
std::string Format(const SourceLocation& where, const std::string& message) {
  std::string out;
  out.reserve(where.file.size() + where.field.size() + message.size() + 32);
  out.append(where.file.empty() ? std::string_view("<input>") : std::string_view(where.file));
  if (where.line > 0) {
    out.push_back(':');
    out.append(std::to_string(where.line));
  }
  out.append(": ");
  if (!where.field.empty()) {
    out.append("field '");
    out.append(where.field);
    out.append("': ");
  }
  out.append(message);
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
