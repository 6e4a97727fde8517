#include "swarmcap/track/presets.h"

#include <gtest/gtest.h>

namespace swarmcap {
namespace {

TEST(ConfigPresets, HoldThePapersTables) {
  struct Row {
    const char* name;
    int particles, iterations;
  };
  const Row rows[] = {{"base", 80, 10}, {"config1", 20, 40}, {"config2", 40, 20}, {"config3", 400, 2}};
  ASSERT_EQ(ConfigPresets().size(), 4u);
  for (const Row& r : rows) {
    const ConfigPreset* p = FindConfigPreset(r.name);
    ASSERT_NE(p, nullptr) << r.name;
    EXPECT_EQ(p->name, r.name);
    for (int s = 0; s < kNumPartitions - 1; ++s) {
      EXPECT_EQ(p->stages[s].particles, r.particles) << r.name << " stage " << s + 1;
      EXPECT_EQ(p->stages[s].iterations, r.iterations) << r.name << " stage " << s + 1;
      // Table III keeps the evaluations of stages 1-5 equal to the base's.
      EXPECT_EQ(p->stages[s].evaluations(), 800);
    }
    EXPECT_EQ(p->stages[kNumPartitions - 1].particles, 30) << r.name;
    EXPECT_EQ(p->stages[kNumPartitions - 1].iterations, 10) << r.name;
  }
  EXPECT_EQ(ConfigPresets().front().name, "base");
}

TEST(ConfigPresets, UnknownNamesAreNotFound) {
  EXPECT_EQ(FindConfigPreset("config4"), nullptr);
  EXPECT_EQ(FindConfigPreset("Base"), nullptr);
  EXPECT_EQ(FindConfigPreset(""), nullptr);
  EXPECT_EQ(ConfigPresetNames(), "base, config1, config2, config3");
}

}  // namespace
}  // namespace swarmcap
