// Helpers shared by the tests: where the repository and the shared mocap
// clips are. Tests run with the repository root as working directory.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <string>

namespace swarmcap::testing {

inline std::string SourceDir() { return SWARMCAP_SOURCE_DIR; }

inline std::string TestData(const std::string& rel) {
  return SourceDir() + "/tests/data/" + rel;
}

// The shared real-mocap folder: $SWARMCAP_MOCAP_DIR, else ../shared/data/mocap
// beside the repository. Empty when it does not exist.
inline std::string SharedMocapDir() {
  if (const char* env = std::getenv("SWARMCAP_MOCAP_DIR")) {
    if (std::filesystem::is_directory(env)) return env;
  }
  std::string dir = SourceDir() + "/../shared/data/mocap";
  return std::filesystem::is_directory(dir) ? dir : std::string();
}

}  // namespace swarmcap::testing

// Skips the current test when the shared mocap folder is missing.
#define SWARMCAP_REQUIRE_SHARED_MOCAP(dir_var)                                \
  std::string dir_var = ::swarmcap::testing::SharedMocapDir();                \
  if (dir_var.empty()) {                                                      \
    GTEST_SKIP() << "../shared/data/mocap not found (set SWARMCAP_MOCAP_DIR)"; \
  }

namespace swarmcap::testing {

// The shared real-marker folder ../shared/data/markers (C3D files);
// $SWARMCAP_MARKERS_DIR overrides. Empty when it does not exist.
inline std::string SharedMarkersDir() {
  if (const char* env = std::getenv("SWARMCAP_MARKERS_DIR")) {
    if (std::filesystem::is_directory(env)) return env;
  }
  std::string dir = SourceDir() + "/../shared/data/markers";
  return std::filesystem::is_directory(dir) ? dir : std::string();
}

}  // namespace swarmcap::testing

// Skips the current test when the shared markers folder is missing.
#define SWARMCAP_REQUIRE_SHARED_MARKERS(dir_var)                                   \
  std::string dir_var = ::swarmcap::testing::SharedMarkersDir();                   \
  if (dir_var.empty()) {                                                           \
    GTEST_SKIP() << "../shared/data/markers not found (set SWARMCAP_MARKERS_DIR)"; \
  }
