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
// Reads a .bvh, an .asf (its skeleton, one frame) or an .amc; an AMC without
// options.skeleton_path takes its subject's ASF from beside it
// (FindSubjectAsf).
MotionClip ReadMotion(const std::string& path, const MotionReadOptions& options = {});

// The subject skeleton of an AMC file: in the AMC's folder, the .asf whose
// stem starts the AMC's stem followed by '_' (the longest such; cmu_s02.asf
// for cmu_s02_walk_t01.amc, 02.asf for 02_01.amc), else the folder's only
// .asf. InputError (field "--skeleton") when there is none or several fit.
std::string FindSubjectAsf(const std::string& amc_path);

}  // namespace swarmcap
