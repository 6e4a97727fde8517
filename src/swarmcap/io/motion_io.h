// Reading mocap clips of any supported format, and BVH units.
#pragma once

#include <string>
#include <string_view>

#include "swarmcap/body/skeleton.h"

namespace swarmcap {

struct MotionReadOptions {
  // "" = guess from the skeleton's height (and family), else one of
  // m | cm | mm | inch | cmu (CMU's 1/0.45 inch = 0.05644 m). For ASF files
  // the file's own `:units length` is used unless this is set.
  std::string units;
  // The subject's ASF skeleton, required to read an AMC file.
  std::string skeleton_path;
  // AMC stores no frame rate; CMU's convention is 120 fps.
  double amc_fps = 120.0;
};

// Metres per file unit for a --units value; throws UsageError for an unknown one.
double MetresPerUnit(std::string_view units);

// Reads a BVH (.bvh), or an AMC (.amc, with options.skeleton_path), or an ASF
// alone (.asf: the skeleton with a single rest frame), by file extension.
// Throws InputError naming file, line and field on malformed input.
MotionClip ReadMotion(const std::string& path, const MotionReadOptions& options = {});

}  // namespace swarmcap
