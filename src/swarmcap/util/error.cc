#include "swarmcap/util/error.h"

#include <cstdio>
#include <cstdlib>

namespace swarmcap {
namespace {
std::string Format(const SourceLocation& where, const std::string& message) {
  std::string out = where.file.empty() ? std::string("<input>") : where.file;
  if (where.line > 0) out += ":" + std::to_string(where.line);
  out += ": ";
  if (!where.field.empty()) out += "field '" + where.field + "': ";
  out += message;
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
