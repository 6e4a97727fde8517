#include "swarmcap/io/vsk.h"

#include <gtest/gtest.h>

#include "swarmcap/util/error.h"
#include "tests/testing.h"

namespace swarmcap {
namespace {

TEST(Vsk, SmallTemplate) {
  const VskTemplate v = ReadVsk(testing::TestData("vsk/small.vsk"));
  EXPECT_EQ(v.markers.name, "Small");
  EXPECT_EQ(v.segments, (std::vector<std::string>{"Hips", "Head"}));
  EXPECT_EQ(v.num_parameters, 4);  // the prior-only one has no VALUE
  ASSERT_EQ(v.markers.markers.size(), 3u);
  const auto& lfhd = v.markers.markers[0];
  EXPECT_EQ(lfhd.label, "LFHD");
  EXPECT_EQ(lfhd.source_segment, "Head");
  EXPECT_EQ(lfhd.segment, "neck");
  EXPECT_NEAR(lfhd.offset_m.x(), 0.0705, 1e-12);
  EXPECT_NEAR(lfhd.offset_m.y(), 0.200, 1e-12);
  EXPECT_NEAR(v.markers.markers[2].offset_m.x(), -0.120, 1e-12);  // -HipWidth
  EXPECT_EQ(v.markers.markers[2].segment, "pelvis");
}

TEST(Vsk, BrokenTemplatesNameLineAndMarker) {
  try {
    ReadVsk(testing::TestData("broken/vsk/unknown_param.vsk"));
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown_param.vsk:21: field 'RASI'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("Missing_Param"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ParseVsk("<Other/>", "x.vsk"), InputError);
  EXPECT_THROW(ParseVsk("<KinematicModel><MarkerSet><Marker NAME=\"A\" SEGMENT=\"Head\" POSITION=\"1 2\"/>"
                        "</MarkerSet></KinematicModel>", "y.vsk"),
               InputError);
  EXPECT_THROW(ParseVsk("<KinematicModel><MarkerSet><Marker NAME=\"A", "z.vsk"), InputError);
}

TEST(VskReal, SquatSubjectTemplate) {
  SWARMCAP_REQUIRE_SHARED_MARKERS(dir);
  const VskTemplate v = ReadVsk(dir + "/nimble_SehoonVSK3.vsk");
  ASSERT_EQ(v.markers.markers.size(), 53u);
  int mapped = 0;
  for (const auto& m : v.markers.markers) mapped += !m.segment.empty();
  EXPECT_EQ(mapped, 53);
  const int c7 = v.markers.Find("C7");
  ASSERT_GE(c7, 0);
  EXPECT_EQ(v.markers.markers[c7].source_segment, "Spine1");
  EXPECT_NEAR(v.markers.markers[c7].offset_m.y(), 0.349948, 1e-9);  // C7_Thorax_Y
  // Every label of the squat's VSK is in the built-in squat53 set.
  const MarkerSet builtin = BuiltinMarkerSet("squat53");
  for (const auto& m : v.markers.markers) {
    const int i = builtin.Find(m.label);
    ASSERT_GE(i, 0) << m.label;
    EXPECT_EQ(builtin.markers[i].segment, m.segment) << m.label;
  }
}

}  // namespace
}  // namespace swarmcap
