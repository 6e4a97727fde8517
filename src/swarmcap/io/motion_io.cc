#include "swarmcap/io/motion_io.h"

#include <fmt/format.h>

#include <filesystem>
#include <vector>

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

std::string FindSubjectAsf(const std::string& amc_path) {
  namespace fs = std::filesystem;
  const fs::path amc(amc_path);
  const std::string stem = amc.stem().string();
  const fs::path folder = amc.has_parent_path() ? amc.parent_path() : fs::path(".");
  std::vector<fs::path> all, best;
  size_t best_length = 0;
  std::error_code ec;
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    if (ToLower(it->path().extension().string()) != ".asf" || !it->is_regular_file(ec)) continue;
    all.push_back(it->path());
    const std::string s = it->path().stem().string();
    // The subject's stem, then '_' (or nothing): cmu_s02 for cmu_s02_walk_t01, 02 for 02_01.
    const bool prefix = stem.size() >= s.size() && stem.compare(0, s.size(), s) == 0 &&
                        (stem.size() == s.size() || stem[s.size()] == '_');
    if (!prefix) continue;
    if (s.size() > best_length) best.clear(), best_length = s.size();
    if (s.size() == best_length) best.push_back(it->path());
  }
  if (best.empty() && all.size() == 1) best = all;
  if (best.size() == 1) return best.front().string();
  if (best.empty()) {
    throw InputError(amc_path, 0, "--skeleton",
                     "an AMC file holds no skeleton and no subject ASF was found beside it (a .asf whose name "
                     "starts the AMC's, or the folder's only .asf): pass it with --skeleton");
  }
  std::string names;
  for (const fs::path& p : best) names += (names.empty() ? "" : ", ") + p.filename().string();
  throw InputError(amc_path, 0, "--skeleton",
                   "several subject ASF files fit this AMC (" + names + "): pass one with --skeleton");
}

MotionClip ReadMotion(const std::string& path, const MotionReadOptions& options) {
  const std::string ext = ToLower(std::filesystem::path(path).extension().string());
  if (ext == ".bvh") return ReadBvh(path, options);
  if (ext == ".amc") {
    const std::string asf = options.skeleton_path.empty() ? FindSubjectAsf(path) : options.skeleton_path;
    return ReadAmc(path, asf, options);
  }
  if (ext == ".asf") return ReadAsfAsClip(path, options);
  throw InputError(path, 0, "",
                   fmt::format("unknown motion file extension '{}' (expected .bvh, .amc or .asf)",
                               ext.empty() ? std::string("(none)") : ext));
}

}  // namespace swarmcap
