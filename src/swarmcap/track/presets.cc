#include "swarmcap/track/presets.h"

namespace swarmcap {
namespace {

ConfigPreset MakePreset(const char* name, const char* description, int particles, int iterations) {
  ConfigPreset p;
  p.name = name;
  p.description = description;
  for (int s = 0; s < kNumPartitions - 1; ++s) p.stages[s] = {particles, iterations};
  p.stages[kNumPartitions - 1] = {30, 10};  // the head: always 30 x 10 (Tables I, III)
  return p;
}

}  // namespace

const std::vector<ConfigPreset>& ConfigPresets() {
  static const std::vector<ConfigPreset> presets = {
      MakePreset("base", "the paper's Table I: stages 1-5 80 particles x 10 iterations, head 30 x 10", 80, 10),
      MakePreset("config1", "Table III config1: stages 1-5 20 x 40, head 30 x 10", 20, 40),
      MakePreset("config2", "Table III config2: stages 1-5 40 x 20, head 30 x 10", 40, 20),
      MakePreset("config3", "Table III config3: stages 1-5 400 x 2, head 30 x 10", 400, 2),
  };
  return presets;
}

const ConfigPreset* FindConfigPreset(std::string_view name) {
  for (const ConfigPreset& p : ConfigPresets()) {
    if (p.name == name) return &p;
  }
  return nullptr;
}

std::string ConfigPresetNames() {
  std::string out;
  for (const ConfigPreset& p : ConfigPresets()) {
    if (!out.empty()) out += ", ";
    out += p.name;
  }
  return out;
}

}  // namespace swarmcap
