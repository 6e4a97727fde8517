#include "swarmcap/body/markers.h"

#include <gtest/gtest.h>

#include "swarmcap/body/joint_mapping.h"

namespace swarmcap {
namespace {

TEST(Markers, NamesAndIndicesRoundTrip) {
  EXPECT_EQ(kNumMarkers, 19);
  EXPECT_EQ(MarkerIndex("pelvis"), 0);
  EXPECT_EQ(MarkerIndex("head_top"), kHeadTop);
  EXPECT_EQ(MarkerIndex("l_hand"), kLHand);
  EXPECT_EQ(MarkerIndex("r_toe"), 18);
  EXPECT_EQ(MarkerIndex("r_toes"), -1);
  EXPECT_EQ(MarkerIndex("Pelvis"), -1);
  for (int i = 0; i < kNumMarkers; ++i) EXPECT_EQ(MarkerIndex(MarkerName(i)), i);
}

TEST(Markers, MappingKeysFollowMarkerOrder) {
  for (int i = 0; i < kNumMarkers; ++i) {
    const std::string_view key = MarkerMappingKey(i);
    EXPECT_EQ(MappingKeyMarker(key), i);
    std::string name(key);
    if (IsEndKey(key)) name = name.substr(0, name.size() - 4);
    if (name == "head") name = "head_top";
    if (name.ends_with("_hand") || name.ends_with("_toe") || name == "head_top") {
      EXPECT_TRUE(IsEndKey(key)) << key;
    }
    EXPECT_EQ(MarkerIndex(name), i) << key;
  }
}

}  // namespace
}  // namespace swarmcap
