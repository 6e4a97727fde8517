// Error types of swarmcap (see STYLE.md "Three kinds of error").
//  - Programmer bugs: SWARMCAP_CHECK aborts with a message.
//  - Bad input: InputError, thrown at the API boundary, names file, line, field.
//  - Bad usage of the command line: UsageError (exit code 2).
// Algorithm outcomes (lost track, no convergence) are never thrown.
#pragma once

#include <stdexcept>
#include <string>

namespace swarmcap {

// Where in an input something was found. line is 1-based, 0 when unknown.
struct SourceLocation {
  std::string file;
  int line = 0;
  std::string field;  // a field or key name; may be empty
};

// Malformed or inconsistent input data (a file, a calibration, sizes that
// do not match). what() reads "FILE:LINE: field 'F': MESSAGE".
class InputError : public std::runtime_error {
 public:
  InputError(const SourceLocation& where, const std::string& message);
  InputError(const std::string& file, int line, const std::string& field,
             const std::string& message)
      : InputError(SourceLocation{file, line, field}, message) {}

  const SourceLocation& where() const { return where_; }
  const std::string& message() const { return message_; }

 private:
  SourceLocation where_;
  std::string message_;
};

// A bad command-line argument or combination of options.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

[[noreturn]] void CheckFailed(const char* expr, const char* file, int line,
                              const std::string& message);

}  // namespace swarmcap

// Aborts with a message when `cond` is false. For programmer errors only.
#define SWARMCAP_CHECK(cond)                                             \
  do {                                                                   \
    if (!(cond)) ::swarmcap::CheckFailed(#cond, __FILE__, __LINE__, ""); \
  } while (0)
#define SWARMCAP_CHECK_MSG(cond, msg)                                       \
  do {                                                                      \
    if (!(cond)) ::swarmcap::CheckFailed(#cond, __FILE__, __LINE__, (msg)); \
  } while (0)
