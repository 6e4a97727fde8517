#include "swarmcap/body/marker_set.h"

#include <gtest/gtest.h>

#include <set>

#include "swarmcap/util/error.h"

namespace swarmcap {
namespace {

TEST(MarkerSet, BuiltinSetsHaveTheirCounts) {
  const std::pair<const char*, size_t> counts[] = {
      {"virtual19", 19}, {"plug-in-gait", 39}, {"cmu41", 41}, {"squat53", 53}};
  for (const auto& [name, n] : counts) {
    SCOPED_TRACE(name);
    const MarkerSet set = BuiltinMarkerSet(name);
    EXPECT_EQ(set.markers.size(), n);
    std::set<std::string> segments;
    for (const auto& m : set.markers) segments.insert(m.segment);
    EXPECT_GE(segments.size(), 10u);  // spread over the body, not all on one segment
  }
  EXPECT_THROW(BuiltinMarkerSet("nope"), UsageError);
}

TEST(MarkerSet, MirroredSidesAndFind) {
  const MarkerSet set = BuiltinMarkerSet("cmu41");
  const int l = set.Find("LKNE"), r = set.Find("TakeoMonday:RKNE");
  ASSERT_GE(l, 0);
  ASSERT_GE(r, 0);
  EXPECT_EQ(set.markers[l].segment, "l_hip");
  EXPECT_EQ(set.markers[r].segment, "r_hip");
  EXPECT_DOUBLE_EQ(set.markers[l].offset_m.x(), -set.markers[r].offset_m.x());
  EXPECT_EQ(set.Find("XYZ"), -1);
}

TEST(MarkerSet, JsonRoundTripAndErrors) {
  const MarkerSet a = BuiltinMarkerSet("squat53");
  const MarkerSet b = ParseMarkerSetJson(MarkerSetToJson(a), "set.json");
  ASSERT_EQ(a.markers.size(), b.markers.size());
  for (size_t i = 0; i < a.markers.size(); ++i) {
    EXPECT_EQ(a.markers[i].label, b.markers[i].label);
    EXPECT_EQ(a.markers[i].segment, b.markers[i].segment);
    EXPECT_EQ(a.markers[i].offset_m, b.markers[i].offset_m);
  }
  EXPECT_THROW(ParseMarkerSetJson("{", "bad.json"), InputError);
  EXPECT_THROW(ParseMarkerSetJson(R"({"format":"other","markers":[]})", "bad.json"), InputError);
  try {
    ParseMarkerSetJson(R"({"format":"swarmcap-markerset","markers":[{"label":"A","segment":"tail"}]})", "seg.json");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("seg.json"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("'A'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ParseMarkerSetJson(R"({"format":"swarmcap-markerset","markers":[{"label":"A"},{"label":"A"}]})", "d.json"),
               InputError);
  EXPECT_THROW(
      ParseMarkerSetJson(R"({"format":"swarmcap-markerset","markers":[{"label":"A","offset":[1,2]}]})", "o.json"),
      InputError);
}

TEST(MarkerSet, ViconSegments) {
  EXPECT_EQ(ModelSegmentOfViconSegment("LeftUpLeg"), "l_hip");
  EXPECT_EQ(ModelSegmentOfViconSegment("Spine1"), "pelvis");
  EXPECT_EQ(ModelSegmentOfViconSegment("Head"), "neck");
  EXPECT_EQ(ModelSegmentOfViconSegment("Tail"), "");
}

}  // namespace
}  // namespace swarmcap
