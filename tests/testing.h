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

// A shared data folder: $ENV_VAR, else ../shared/data/SUB beside the
// repository. Empty when it does not exist.
inline std::string SharedDataDir(const char* env_var, const std::string& sub) {
  if (const char* env = std::getenv(env_var)) {
    if (std::filesystem::is_directory(env)) return env;
  }
  std::string dir = SourceDir() + "/../shared/data/" + sub;
  return std::filesystem::is_directory(dir) ? dir : std::string();
}

// The shared real-mocap folder (BVH, ASF/AMC clips): $SWARMCAP_MOCAP_DIR.
inline std::string SharedMocapDir() { return SharedDataDir("SWARMCAP_MOCAP_DIR", "mocap"); }

}  // namespace swarmcap::testing

// Skips the current test when the shared mocap folder is missing.
#define SWARMCAP_REQUIRE_SHARED_MOCAP(dir_var)                                \
  std::string dir_var = ::swarmcap::testing::SharedMocapDir();                \
  if (dir_var.empty()) {                                                      \
    GTEST_SKIP() << "../shared/data/mocap not found (set SWARMCAP_MOCAP_DIR)"; \
  }

namespace swarmcap::testing {

// The shared real-marker folder (C3D files): $SWARMCAP_MARKERS_DIR.
inline std::string SharedMarkersDir() { return SharedDataDir("SWARMCAP_MARKERS_DIR", "markers"); }

}  // namespace swarmcap::testing

// Skips the current test when the shared markers folder is missing.
#define SWARMCAP_REQUIRE_SHARED_MARKERS(dir_var)                                   \
  std::string dir_var = ::swarmcap::testing::SharedMarkersDir();                   \
  if (dir_var.empty()) {                                                           \
    GTEST_SKIP() << "../shared/data/markers not found (set SWARMCAP_MARKERS_DIR)"; \
  }
