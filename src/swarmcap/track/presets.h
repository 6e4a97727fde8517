// The particle budgets of the six-stage search, as named presets (the
// paper's Tables I and III). Data, not code: a preset is a table of
// (particles, iterations) per stage.
//
//   preset    stages 1-5 (torso, arms, legs)   stage 6 (head)
//   base      80 particles x 10 iterations     30 x 10
//   config1   20 x 40                          30 x 10
//   config2   40 x 20                          30 x 10
//   config3   400 x 2                          30 x 10
//
// Every preset spends the same 800 evaluations per stage on stages 1-5
// (Table III keeps the total fixed); the head always gets 30 x 10.
#pragma once

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "swarmcap/body/body_model.h"

namespace swarmcap {

struct StageBudget {
  int particles = 0;   // >= 1
  int iterations = 0;  // >= 1
  long evaluations() const { return static_cast<long>(particles) * iterations; }
};

// One budget per stage, in stage order (torso, left_arm, right_arm,
// left_leg, right_leg, head).
using StageBudgets = std::array<StageBudget, kNumPartitions>;

struct ConfigPreset {
  std::string name;
  std::string description;
  StageBudgets stages;
};

// Every preset, base first.
const std::vector<ConfigPreset>& ConfigPresets();
// The preset called `name`; nullptr when there is none.
const ConfigPreset* FindConfigPreset(std::string_view name);
// "base, config1, config2, config3".
std::string ConfigPresetNames();

}  // namespace swarmcap
