// Running the swarmcap binary as a user runs it, for the tests of the
// command line (cli_test, c3d_cli_test, bvh_export_test). The including
// target defines SWARMCAP_BINARY (tests/CMakeLists.txt).
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

namespace swarmcap::testing {

struct CliResult {
  int code = -1;    // the exit status; -1 when it did not exit normally
  std::string out;  // stdout (+ stderr when merged)
};

// Runs a shell command line; out is what it prints on stdout.
inline CliResult RunShell(const std::string& cmd) {
  CliResult r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// Runs `swarmcap ARGS`; stderr merged into out, or dropped.
inline CliResult RunCli(const std::string& args, bool merge_stderr = true) {
  return RunShell(std::string(SWARMCAP_BINARY) + " " + args + (merge_stderr ? " 2>&1" : " 2>/dev/null"));
}

// A path in the temp folder, unique to this process and `prefix`, removed
// if it exists.
inline std::string FreshTempPath(const std::string& prefix, const std::string& name) {
  const std::filesystem::path p =
      std::filesystem::temp_directory_path() / (prefix + std::to_string(::getpid()) + "_" + name);
  std::filesystem::remove_all(p);
  return p.string();
}

}  // namespace swarmcap::testing
