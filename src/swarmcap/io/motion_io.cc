#include "swarmcap/io/motion_io.h"

#include <fmt/format.h>

#include <filesystem>

#include "swarmcap/io/asf_amc.h"
#include "swarmcap/io/bvh.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap {

double MetresPerUnit(std::string_view units) {
  const std::string u = ToLower(Trim(units));
  if (u == "m") return 1.0;
  if (u == "cm") return 0.01;
  if (u == "mm") return 0.001;
  if (u == "inch") return 0.0254;
  if (u == "cmu") return 0.0254 / 0.45;  // CMU ASF: length 0.45 -> 1/0.45 inch
  throw UsageError(fmt::format("unknown units '{}' (valid: m, cm, mm, inch, cmu)", units));
}

MotionClip ReadMotion(const std::string& path, const MotionReadOptions& options) {
  const std::string ext = ToLower(std::filesystem::path(path).extension().string());
  if (ext == ".bvh") return ReadBvh(path, options);
  if (ext == ".amc") {
    if (options.skeleton_path.empty()) {
      throw InputError(path, 0, "--skeleton",
                       "an AMC file holds no skeleton: pass its subject's ASF with --skeleton");
    }
    return ReadAmc(path, options.skeleton_path, options);
  }
  if (ext == ".asf") return ReadAsfAsClip(path, options);
  throw InputError(path, 0, "",
                   fmt::format("unknown motion file extension '{}' (expected .bvh, .amc or .asf)",
                               ext.empty() ? std::string("(none)") : ext));
}

}  // namespace swarmcap
