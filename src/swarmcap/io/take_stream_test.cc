// The streaming readers of a take's per-frame files (take_stream.h) against
// the whole-file readers of take_files.h: the same frames, the same errors.
#include "swarmcap/io/take_stream.h"

#include <unistd.h>

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap {
namespace {
namespace fs = std::filesystem;

std::string TempFile(const std::string& name, const std::string& contents) {
  const fs::path p = fs::temp_directory_path() / ("swarmcap_take_stream_test_" + std::to_string(::getpid()) + "_" + name);
  WriteFileAtomically(p.string(), contents);
  return p.string();
}

template <typename Fn>
std::string Message(Fn&& fn) {
  try {
    fn();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(TakeStream, DetectionFramesEqualTheWholeFileReader) {
  // A BOM, CRLF line ends, a blank line, a frame without rows (1), a duplicate row, a last line without '\n'.
  const std::string path = TempFile("det.csv",
                                    "\xEF\xBB\xBF"
                                    "frame,view,u,v\r\n0,0,1.5,2.5\r\n0,1,3,4\r\n\r\n0,0,5,6\r\n2,1,7,8\r\n2,1,7,8\r\n"
                                    "3,0,9,10");
  const int n = 4, views = 2;
  DetectionsCsvStats stats;
  const Detections whole = ReadDetectionsCsv(path, n, views, &stats);
  const DetectionsScan scan = ScanDetectionsCsv(path, n, views);
  EXPECT_TRUE(scan.sorted);
  EXPECT_EQ(scan.stats.rows, stats.rows);
  EXPECT_EQ(scan.stats.duplicate_rows, 1);
  EXPECT_EQ(scan.stats.first_duplicate_line, stats.first_duplicate_line);
  EXPECT_EQ(scan.frames_without_detections, 1);
  EXPECT_EQ(scan.per_view, (std::vector<long>{3, 3}));
  DetectionsFrameReader reader(path, n, views);
  for (int f = 0; f < n; ++f) {
    const Detections& w = reader.Frame(f);
    EXPECT_EQ(w.first_frame(), f);
    EXPECT_EQ(w.num_frames(), n);
    for (int v = 0; v < views; ++v) EXPECT_EQ(w.At(f, v), whole.At(f, v)) << f << " " << v;
  }
  fs::remove(path);
}

TEST(TakeStream, RowsOutOfFrameOrderAreNotSorted) {
  const std::string path = TempFile("unsorted.csv", "frame,view,u,v\n1,0,1,2\n0,0,3,4\n");
  EXPECT_FALSE(ScanDetectionsCsv(path, 2, 1).sorted);
  const std::string truth = TempFile("unsorted_truth.csv", "frame,marker,x,y,z\n1,pelvis,0,0,0\n0,pelvis,0,0,0\n");
  EXPECT_FALSE(ScanMarkerCsv(truth, 2).sorted);
  fs::remove(path);
  fs::remove(truth);
}

TEST(TakeStream, MarkerFramesEqualTheWholeFileReader) {
  const std::string path =
      TempFile("truth.csv", "frame,marker,x,y,z\n0,pelvis,1,2,3\n0,l_knee,4,5,6\n\n3,pelvis,7,8,9\n");
  const MarkerTrack whole = ReadMarkerCsv(path, 5);
  const MarkerScan scan = ScanMarkerCsv(path, 5);
  EXPECT_TRUE(scan.sorted);
  EXPECT_EQ(scan.frames, 2);
  EXPECT_TRUE(scan.has_frame0);
  MarkerFrameReader reader(path, 5);
  int frame = 0, i = 0;
  Eigen::Matrix3Xd p;
  while (reader.Next(&frame, &p)) {
    ASSERT_LT(i, whole.size());
    EXPECT_EQ(frame, whole.frames[i]);
    for (Eigen::Index m = 0; m < p.cols(); ++m) {
      EXPECT_EQ(p.col(m).allFinite(), whole.positions[i].col(m).allFinite()) << m;
      if (p.col(m).allFinite()) {
        EXPECT_EQ(p.col(m), whole.positions[i].col(m)) << m;
      }
    }
    ++i;
  }
  EXPECT_EQ(i, whole.size());
  fs::remove(path);
}

// Every broken file: the scan's message is the whole-file reader's.
TEST(TakeStream, ScansGiveTheWholeFileReadersErrors) {
  const std::string broken = std::string(SWARMCAP_SOURCE_DIR) + "/tests/data/broken/take/";
  for (const char* f : {"detections_bad_header.csv", "detections_non_numeric_u.csv",
                        "detections_view_out_of_range.csv", "detections_wrong_field_count.csv"}) {
    const std::string path = broken + f;
    const std::string whole = Message([&] { ReadDetectionsCsv(path, 10, 4); });
    EXPECT_NE(whole, "(no error)") << f;
    EXPECT_EQ(Message([&] { ScanDetectionsCsv(path, 10, 4); }), whole) << f;
  }
  for (const char* f : {"markers_bad_header.csv", "markers_duplicate.csv", "markers_nan.csv",
                        "markers_negative_frame.csv", "markers_unknown_marker.csv", "markers_wrong_field_count.csv"}) {
    const std::string path = broken + f;
    const std::string whole = Message([&] { ReadMarkerCsv(path); });
    EXPECT_NE(whole, "(no error)") << f;
    // A duplicate in another frame's rows is out of frame order: the take is then read whole.
    bool sorted = true;
    const std::string scan = Message([&] { sorted = ScanMarkerCsv(path).sorted; });
    if (sorted) {
      EXPECT_EQ(scan, whole) << f;
    } else {
      EXPECT_EQ(scan, "(no error)") << f;
    }
  }
  // The file-level limits: empty, a folder, UTF-16, a line over 1 MiB.
  const std::string empty = TempFile("empty.csv", "");
  EXPECT_EQ(Message([&] { ScanDetectionsCsv(empty, 1, 1); }), Message([&] { ReadDetectionsCsv(empty, 1, 1); }));
  EXPECT_EQ(Message([&] { ScanMarkerCsv(broken); }), Message([&] { ReadMarkerCsv(broken); }));
  const std::string utf16 = TempFile("utf16.csv", std::string("\xFF\xFE" "f\0r\0", 6));
  EXPECT_EQ(Message([&] { ScanDetectionsCsv(utf16, 1, 1); }), Message([&] { ReadDetectionsCsv(utf16, 1, 1); }));
  const std::string longline = TempFile("long.csv", "frame,view,u,v\n" + std::string(2 << 20, '1') + "\n");
  EXPECT_EQ(Message([&] { ScanDetectionsCsv(longline, 1, 1); }), Message([&] { ReadDetectionsCsv(longline, 1, 1); }));
  for (const std::string& p : {empty, utf16, longline}) fs::remove(p);
}

}  // namespace
}  // namespace swarmcap
