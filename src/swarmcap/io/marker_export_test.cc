#include "swarmcap/io/marker_export.h"

#include <gtest/gtest.h>

#include <cmath>

#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap {
namespace {

MarkerTable SmallTable() {
  MarkerTable t;
  t.names = {"a", "b"};
  t.first_frame = 4;
  t.fps = 100.0;
  Eigen::Matrix3Xd p(3, 2);
  p << 0.1, 1.0, 0.2, 2.0, 0.3, 3.0;
  t.positions = {p, p * 2.0};
  t.positions[1].col(1).setConstant(std::nan(""));  // b missing in row 1
  return t;
}

TEST(MarkerExport, TrcWithAGapRoundTrips) {
  const MarkerTable t = SmallTable();
  for (const char* units : {"mm", "m"}) {
    const std::string text = TrcToString(t, units, "/x/y.trc");
    const auto lines = SplitLines(text);
    ASSERT_EQ(lines.size(), 7u);
    EXPECT_EQ(lines[0], "PathFileType\t4\t(X/Y/Z)\ty.trc\tswarmcap");
    EXPECT_TRUE(StartsWith(lines[6], "6\t0.05000000\t"));  // Frame# = frame + 1
    EXPECT_EQ(lines[6].substr(lines[6].size() - 3), "\t\t\t");  // b: three empty fields
    const MarkerTable r = ParseTrc(text, "y.trc");
    EXPECT_EQ(r.names, t.names);
    EXPECT_EQ(r.first_frame, 4);
    EXPECT_EQ(r.fps, 100.0);
    ASSERT_EQ(r.rows(), 2);
    EXPECT_NEAR((r.positions[0] - t.positions[0]).cwiseAbs().maxCoeff(), 0.0, 1e-9);
    EXPECT_TRUE(std::isnan(r.positions[1](0, 1)));
    EXPECT_NEAR(r.positions[1](2, 0), 0.6, 1e-9);
  }
}

TEST(MarkerExport, TrcErrorsNameLineAndField) {
  std::string text = TrcToString(SmallTable(), "mm", "y.trc");
  const std::string bad_units = [&] {
    std::string s = text;
    s.replace(s.find("\tmm\t"), 4, "\tft\t");
    return s;
  }();
  try {
    ParseTrc(bad_units, "u.trc");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("u.trc:3: field 'Units'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ParseTrc(text + "7\t0.02\t1\n", "short.trc"), InputError);  // a short row
  EXPECT_THROW(ParseTrc("nothing\n", "x.trc"), InputError);
  std::string bad_number = text;
  bad_number.replace(bad_number.find("\n6\t"), 3, "\nx\t");  // Frame# not a number
  try {
    ParseTrc(bad_number, "n.trc");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("n.trc:7: field 'Frame#'"), std::string::npos) << e.what();
  }
}

TEST(MarkerExport, CsvAndC3d) {
  const MarkerTable t = SmallTable();
  const auto lines = SplitLines(WideCsvToString(t));
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0], "frame,time,a_x,a_y,a_z,b_x,b_y,b_z");
  EXPECT_EQ(lines[0], WideCsvHeader(t));
  // Frame 4 at 100 fps: 0.04 s in the take.
  EXPECT_TRUE(StartsWith(lines[1], "4,0.04000000,0.1000000000,0.2000000000,0.3000000000,1.0"));
  EXPECT_EQ(lines[2].substr(lines[2].size() - 3), ",,,");
  const C3dData c = C3dFromMarkerTable(t, "mm");
  EXPECT_EQ(c.first_frame, 5);
  EXPECT_EQ(c.num_points, 2);
  EXPECT_FLOAT_EQ(c.xyz[0], 100.0f);
  EXPECT_TRUE(c.Missing(1, 1));
  EXPECT_FALSE(c.Missing(1, 0));
  const C3dData r = ParseC3d(C3dToBytes(c), "t.c3d");
  EXPECT_EQ(r.labels, t.names);
  EXPECT_EQ(r.xyz, c.xyz);
}

TEST(MarkerExport, TrackGridFillsGapsAndBoundsTheSpan) {
  MarkerTrack track;
  track.frames = {2, 5};
  track.positions = {Eigen::Matrix3Xd::Zero(3, kNumMarkers), Eigen::Matrix3Xd::Ones(3, kNumMarkers)};
  const MarkerTable t = MarkerTableFromTrack(track, 25.0, "m.csv");
  ASSERT_EQ(t.rows(), 4);
  EXPECT_EQ(t.first_frame, 2);
  EXPECT_TRUE(std::isnan(t.positions[1](0, 0)));
  EXPECT_EQ(t.positions[3](0, 0), 1.0);
  track.frames = {0, 2000000000};
  EXPECT_THROW(MarkerTableFromTrack(track, 25.0, "m.csv"), InputError);
}

TEST(MarkerExport, ASubjectsTrackKeepsItsNames) {
  MarkerTrack track;
  track.names = {"LFHD", "RFHD", "C7"};
  track.frames = {0, 2};
  track.positions = {Eigen::Matrix3Xd::Zero(3, 3), Eigen::Matrix3Xd::Ones(3, 3)};
  const MarkerTable t = MarkerTableFromTrack(track, 100.0, "m.csv");
  EXPECT_EQ(t.names, track.names);
  ASSERT_EQ(t.rows(), 3);
  EXPECT_EQ(t.positions[1].cols(), 3);
  EXPECT_TRUE(std::isnan(t.positions[1](0, 2)));
  const C3dData c = C3dFromMarkerTable(t, "mm");
  EXPECT_EQ(c.num_points, 3);
  EXPECT_EQ(c.labels, track.names);
  EXPECT_EQ(c.xyz[3 * c.Index(2, 2)], 1000.0f);
  EXPECT_TRUE(c.Missing(1, 0));
}

}  // namespace
}  // namespace swarmcap
