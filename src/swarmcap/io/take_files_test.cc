#include "swarmcap/io/take_files.h"

#include <cmath>
#include <filesystem>
#include <functional>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "swarmcap/util/text.h"
#include "tests/testing.h"

namespace swarmcap {
namespace {

namespace fs = std::filesystem;

std::string TempPath(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / "swarmcap_take_files_test";
  fs::create_directories(dir);
  return (dir / name).string();
}

TEST(TakeFiles, ReadsMarkersInAnyOrderSortedWithAbsentAsNan) {
  const MarkerTrack t = ReadMarkerCsv(testing::TestData("take/markers.csv"));
  ASSERT_EQ(t.size(), 2);
  EXPECT_EQ(t.frames[0], 0);
  EXPECT_EQ(t.frames[1], 1);
  ASSERT_EQ(t.positions[0].cols(), kNumMarkers);
  EXPECT_DOUBLE_EQ(t.positions[0](2, 0), 0.1);  // frame 0 pelvis z
  EXPECT_DOUBLE_EQ(t.positions[1](2, 0), 0.2);  // frame 1 pelvis z
  EXPECT_DOUBLE_EQ(t.positions[0](0, 18), -0.05);
  EXPECT_TRUE(std::isnan(t.positions[1](0, 18)));  // r_toe absent in frame 1
  EXPECT_TRUE(std::isnan(t.positions[0](1, 5)));
}

TEST(TakeFiles, MarkerFrameRangeChecked) {
  EXPECT_NO_THROW(ReadMarkerCsv(testing::TestData("take/markers.csv"), 2));
  try {
    ReadMarkerCsv(testing::TestData("take/markers.csv"), 1);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.where().line, 2);
    EXPECT_EQ(e.where().field, "frame");
  }
}

TEST(TakeFiles, MarkerRoundTripKeepsMicrometres) {
  MarkerTrack t;
  t.frames = {3, 7};
  for (int i = 0; i < 2; ++i) {
    Eigen::Matrix3Xd p = MarkerTrack::AbsentFrame();
    for (int m = 0; m < kNumMarkers; m += (i + 1)) {
      p.col(m) << 0.1234567 + 1e-6 * m, -1.0000013 * i, 1e-6 * (m + 1);
    }
    t.positions.push_back(p);
  }
  const std::string path = TempPath("markers.csv");
  WriteMarkerCsv(path, t);
  const MarkerTrack r = ReadMarkerCsv(path);
  ASSERT_EQ(r.frames, t.frames);
  for (int i = 0; i < 2; ++i) {
    for (int m = 0; m < kNumMarkers; ++m) {
      for (int k = 0; k < 3; ++k) {
        const double a = t.positions[i](k, m), b = r.positions[i](k, m);
        if (std::isnan(a)) {
          EXPECT_TRUE(std::isnan(b));
        } else {
          EXPECT_NEAR(a, b, 1e-8) << i << " " << m << " " << k;
        }
      }
    }
  }
  // 1e-6 m differences survive.
  EXPECT_NE(r.positions[0](0, 0), r.positions[0](0, 1));
}

TEST(TakeFiles, PoseReadAndRoundTrip) {
  const PoseTrack t = ReadPoseCsv(testing::TestData("take/poses.csv"));
  ASSERT_EQ(t.size(), 3);
  EXPECT_EQ(t.frames, (std::vector<int>{0, 1, 2}));
  ASSERT_EQ(t.q[2].size(), 3);
  EXPECT_DOUBLE_EQ(t.q[2][2], 3.14159);
  EXPECT_DOUBLE_EQ(t.q[1][0], 1e-3);
  EXPECT_THROW(ReadPoseCsv(testing::TestData("take/poses.csv"), 45), InputError);
  EXPECT_NO_THROW(ReadPoseCsv(testing::TestData("take/poses.csv"), 3, 3));
  EXPECT_THROW(ReadPoseCsv(testing::TestData("take/poses.csv"), 3, 2), InputError);

  PoseTrack w;
  for (int f = 0; f < 4; ++f) {
    w.frames.push_back(f * 2);
    w.q.push_back(Eigen::VectorXd::LinSpaced(45, -3.1 + f, 2.9 + 1e-9 * f));
  }
  const std::string path = TempPath("poses.csv");
  WritePoseCsv(path, w);
  EXPECT_TRUE(StartsWith(ReadFileToString(path), "frame,q0,q1,"));
  const PoseTrack r = ReadPoseCsv(path, 45);
  ASSERT_EQ(r.frames, w.frames);
  for (int i = 0; i < 4; ++i) EXPECT_LT((r.q[i] - w.q[i]).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_TRUE(r.names.empty());  // an old q-numbered header
}

TEST(TakeFiles, PoseHeaderCarriesParameterNames) {
  PoseTrack w;
  w.names = {"root_tx", "root_ty", "l_knee_rx"};
  w.frames = {3, 4};
  w.q = {Eigen::Vector3d(0.1, 0.2, 0.3), Eigen::Vector3d(0.4, 0.5, 0.6)};
  const std::string path = TempPath("named_poses.csv");
  WritePoseCsv(path, w);
  EXPECT_TRUE(StartsWith(ReadFileToString(path), "frame,root_tx,root_ty,l_knee_rx\n"));
  const PoseTrack r = ReadPoseCsv(path, 3);
  EXPECT_EQ(r.names, w.names);
  EXPECT_EQ(r.frames, w.frames);
  EXPECT_DOUBLE_EQ(r.q[1][2], 0.6);
  // A bad value names its column by the parameter's name.
  const std::string bad = TempPath("named_bad.csv");
  WriteFileAtomically(bad, "frame,root_tx,l_knee_rx\n0,1,x\n");
  try {
    ReadPoseCsv(bad);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.where().field, "l_knee_rx");
    EXPECT_EQ(e.where().line, 2);
  }
  // A name twice, or one with odd characters: the header is refused.
  for (const char* header : {"frame,a,b,a\n", "frame,a,b c\n", "frame,q0,q2\n"}) {
    WriteFileAtomically(bad, header);
    EXPECT_THROW(ReadPoseCsv(bad), InputError) << header;
  }
}

TEST(TakeFiles, DetectionsReadCrlfAndEmptySlots) {
  const Detections d = ReadDetectionsCsv(testing::TestData("take/detections.csv"), 3, 2);
  EXPECT_EQ(d.num_frames(), 3);
  EXPECT_EQ(d.num_views(), 2);
  EXPECT_EQ(d.TotalCount(), 3);
  ASSERT_EQ(d.At(0, 1).cols(), 2);
  EXPECT_DOUBLE_EQ(d.At(0, 1)(0, 0), 100.5);
  EXPECT_DOUBLE_EQ(d.At(0, 1)(1, 0), 200.25);
  EXPECT_DOUBLE_EQ(d.At(0, 1)(0, 1), 300.0);
  EXPECT_EQ(d.At(0, 0).cols(), 0);
  EXPECT_EQ(d.At(1, 1).cols(), 0);
  EXPECT_DOUBLE_EQ(d.At(2, 0)(1, 0), 2.5);
  // frame 2 is out of range when the take has 2 frames.
  EXPECT_THROW(ReadDetectionsCsv(testing::TestData("take/detections.csv"), 2, 2), InputError);
}

TEST(TakeFiles, DetectionsRoundTrip) {
  Detections d(2, 3);
  d.Mutable(0, 2).resize(2, 2);
  d.Mutable(0, 2) << 1.234567, 703.999999, 0.000001, 575.5;
  d.Mutable(1, 0).resize(2, 1);
  d.Mutable(1, 0) << 352.1, 288.2;
  const std::string path = TempPath("detections.csv");
  WriteDetectionsCsv(path, d);
  const Detections r = ReadDetectionsCsv(path, 2, 3);
  EXPECT_EQ(r.TotalCount(), 3);
  for (int f = 0; f < 2; ++f) {
    for (int v = 0; v < 3; ++v) {
      ASSERT_EQ(r.At(f, v).cols(), d.At(f, v).cols());
      if (d.At(f, v).cols() > 0) {
        EXPECT_LT((r.At(f, v) - d.At(f, v)).cwiseAbs().maxCoeff(), 1e-6 * 0.51);
      }
    }
  }
}

TEST(TakeFiles, MissingFileIsInputError) {
  EXPECT_THROW(ReadMarkerCsv(testing::TestData("take/no_such_file.csv")), InputError);
}

// Every file in tests/data/broken/take/ must be listed here and must give
// an InputError naming the file, the line and the field.
struct BrokenCase {
  const char* file;
  int line;
  const char* field;
  const char* message_part;
};

TEST(TakeFiles, EveryBrokenSampleNamesFileLineAndField) {
  const BrokenCase cases[] = {
      {"markers_bad_header.csv", 1, "z", "expected header"},
      {"markers_unknown_marker.csv", 3, "marker", "unknown marker 'l_foot'"},
      {"markers_negative_frame.csv", 3, "frame", "negative"},
      {"markers_nan.csv", 3, "y", "finite"},
      {"markers_wrong_field_count.csv", 3, "z", "expected 5 fields"},
      {"markers_duplicate.csv", 4, "marker", "already given on line 2"},
      {"detections_bad_header.csv", 1, "u", "expected header"},
      {"detections_view_out_of_range.csv", 3, "view", "out of range"},
      {"detections_non_numeric_u.csv", 3, "u", "'abc'"},
      {"detections_wrong_field_count.csv", 3, "(field 5)", "expected 4 fields"},
      {"poses_bad_header.csv", 1, "q1", "expected header"},
      {"poses_duplicate_frame.csv", 3, "frame", "already given on line 2"},
      {"poses_nonfinite.csv", 3, "q1", "finite"},
  };
  std::set<std::string> listed;
  for (const BrokenCase& c : cases) {
    SCOPED_TRACE(c.file);
    listed.insert(c.file);
    const std::string path = testing::TestData(std::string("broken/take/") + c.file);
    const std::string name(c.file);
    std::function<void()> read;
    if (StartsWith(name, "markers")) {
      read = [&] { ReadMarkerCsv(path); };
    } else if (StartsWith(name, "detections")) {
      read = [&] { ReadDetectionsCsv(path, 4, 4); };
    } else {
      read = [&] { ReadPoseCsv(path); };
    }
    try {
      read();
      ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
      EXPECT_EQ(e.where().file, path);
      EXPECT_EQ(e.where().line, c.line) << e.what();
      EXPECT_EQ(e.where().field, c.field) << e.what();
      EXPECT_NE(e.message().find(c.message_part), std::string::npos) << e.what();
      const std::string what = e.what();
      EXPECT_NE(what.find(c.file), std::string::npos);
      EXPECT_NE(what.find(":" + std::to_string(c.line) + ":"), std::string::npos);
    }
  }
  for (const auto& entry : fs::directory_iterator(testing::TestData("broken/take"))) {
    EXPECT_TRUE(listed.count(entry.path().filename().string()))
        << "unlisted broken sample " << entry.path();
  }
}

TEST(TakeFiles, EmptyFileAndHeaderOnly) {
  const std::string empty = TempPath("empty.csv");
  WriteFileAtomically(empty, "");
  try {
    ReadMarkerCsv(empty);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.where().line, 1);
    EXPECT_EQ(e.where().field, "header");
  }
  EXPECT_THROW(ReadPoseCsv(empty), InputError);
  const std::string header_only = TempPath("header_only.csv");
  WriteFileAtomically(header_only, "frame,view,u,v\n");
  const Detections d = ReadDetectionsCsv(header_only, 2, 2);
  EXPECT_EQ(d.TotalCount(), 0);
  WriteFileAtomically(header_only, "frame\n");
  EXPECT_THROW(ReadPoseCsv(header_only), InputError);
}

}  // namespace
}  // namespace swarmcap
