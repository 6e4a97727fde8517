// Long takes in bounded memory (issue 12, part 7): the streaming
// `swarmcap track` (TrackTakeToFolder on a take in frame order) writes the
// files of the in-memory path byte for byte, and the offline smoother's
// windows.
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "swarmcap/body/kinematics.h"
#include "swarmcap/io/take.h"
#include "swarmcap/io/take_stream.h"
#include "swarmcap/synth/synthesize.h"
#include "swarmcap/track/oracle_fit.h"
#include "swarmcap/track/track_output.h"
#include "swarmcap/util/text.h"

namespace swarmcap {
namespace {
namespace fs = std::filesystem;

std::string TempDir(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("swarmcap_streaming_test_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  return p.string();
}

Take MakeTake(double duration_s) {
  SynthOptions o;
  o.motion = "builtin:walk";
  o.builtin_duration_s = duration_s;
  o.noise_px = 0.5;
  o.detection_rate = 0.9;
  o.false_positives_pct = 10.0;
  o.seed = 3;
  return Synthesize(o);
}

TrackerOptions CheapOptions() {
  TrackerOptions o;
  o.particles = {10, 10, 10, 10, 10, 5};
  o.iterations = {3, 3, 3, 3, 3, 3};
  return o;
}

// frames.csv without its ms column (a timing).
std::string WithoutMs(const std::string& frames_csv) {
  std::string out;
  for (const std::string& line : SplitLines(frames_csv)) {
    std::vector<std::string_view> f = SplitDelimited(line, ',');
    for (size_t i = 0; i < f.size(); ++i) {
      if (i == 3) continue;
      out += std::string(f[i]) + (i + 1 < f.size() ? "," : "");
    }
    out += "\n";
  }
  return out;
}

// summary.json without the timings.
nlohmann::json WithoutTimings(nlohmann::json j) {
  for (const char* k : {"ms_per_frame", "median_ms", "p95_ms", "stage_ms"}) j.erase(k);
  j["refine"].erase("ms");
  j["smooth"].erase("ms");
  j["smooth"].erase("ms_per_frame");
  j["init"].erase("ms");
  return j;
}

// The streaming path against the in-memory one (TrackLoadedTake +
// WriteTrackFiles), for each smoothing mode.
TEST(Streaming, TrackWritesTheInMemoryFilesByteForByte) {
  const Take take = MakeTake(1.2);
  const std::string dir = TempDir("take");
  WriteTake(take, dir);
  ASSERT_TRUE(ReadTakeHeader(dir).has_value());
  for (const std::string mode : {"off", "lag:3", "offline"}) {
    SCOPED_TRACE(mode);
    TrackerOptions o = CheapOptions();
    const SmootherOptions smooth = TrackSmootherOptions(o, mode);
    const std::string a = TempDir("memory"), b = TempDir("stream");
    const Take read = ReadTake(dir);
    const TrackReport ra = TrackLoadedTake(read, dir, o, "", {}, smooth);
    {
      OutputFolder out(a, OutputRule{"track"});
      WriteTrackFiles(out, ra.result, ra.motion, ra.summary);
      out.Commit();
    }
    const TrackReport rb = TrackTakeToFolder(dir, b, o, "", {}, smooth);
    for (const char* f : {"poses.csv", "markers.csv", "motion.bvh"}) {
      EXPECT_EQ(ReadFileToString(a + "/" + f), ReadFileToString(b + "/" + f)) << f;
    }
    EXPECT_EQ(WithoutMs(ReadFileToString(a + "/frames.csv")), WithoutMs(ReadFileToString(b + "/frames.csv")));
    const nlohmann::json sa = nlohmann::json::parse(ReadFileToString(a + "/summary.json"));
    const nlohmann::json sb = nlohmann::json::parse(ReadFileToString(b + "/summary.json"));
    EXPECT_EQ(WithoutTimings(sa).dump(), WithoutTimings(sb).dump());
    ASSERT_TRUE(rb.eval.has_value());
    EXPECT_EQ(rb.eval->mean_mm, ra.eval->mean_mm);
    EXPECT_EQ(rb.result.frames.size(), ra.result.frames.size());
    EXPECT_EQ(NonTrackedRanges(rb.result).size(), NonTrackedRanges(ra.result).size());
    fs::remove_all(a);
    fs::remove_all(b);
  }
  fs::remove_all(dir);
}

// Rows out of frame order cannot be streamed: the take is read whole, as before.
TEST(Streaming, RowsOutOfFrameOrderAreReadWhole) {
  const Take take = MakeTake(0.4);
  const std::string dir = TempDir("unsorted");
  WriteTake(take, dir);
  std::vector<std::string> lines = SplitLines(ReadFileToString(dir + "/detections.csv"));
  std::string text = lines[0] + "\n";
  for (size_t i = lines.size() - 1; i >= 1; --i) text += lines[i] + "\n";  // last frame first
  WriteFileAtomically(dir + "/detections.csv", text);
  EXPECT_FALSE(ReadTakeHeader(dir).has_value());
  const std::string out = TempDir("unsorted_out");
  const TrackReport r = TrackTakeToFolder(dir, out, CheapOptions());
  EXPECT_EQ(r.result.frames.size(), static_cast<size_t>(take.info.num_frames));
  EXPECT_GT(r.warnings.out_of_order_detections, 0);
  fs::remove_all(dir);
  fs::remove_all(out);
}

// A take longer than the offline window is solved window by window: every
// frame comes out once and in order, the objective goes down, and the
// result stays close to the one-problem solve; a take no longer than the
// window is the one-problem solve itself, bit for bit.
TEST(Streaming, OfflineSmootherSolvesALongTakeInWindows) {
  const Take take = MakeTake(1.6);  // 40 frames
  const BodyModel model = BuildTakeBodyModel(take);
  const TrackResult tracked = TrackTake(take, model, CheapOptions());
  SmootherOptions whole = TrackSmootherOptions(CheapOptions(), "offline");
  SmoothSummary sw;
  const PoseTrack one = SmoothTrackedPoses(model, take.rig, take.detections, take.info.fps, tracked.poses, whole, &sw);
  EXPECT_EQ(sw.solves, 1);

  SmootherOptions windowed = whole;
  windowed.offline_window = 16;
  windowed.offline_margin = 4;
  SmoothSummary s;
  const PoseTrack win =
      SmoothTrackedPoses(model, take.rig, take.detections, take.info.fps, tracked.poses, windowed, &s);
  ASSERT_EQ(win.size(), one.size());
  EXPECT_EQ(s.solves, 4);  // frames 0-11, 12-23, 24-35 final by windows of 16, then the last 4 + 4
  EXPECT_LT(s.cost_after, s.cost_before);
  EXPECT_NEAR(s.cost_before, sw.cost_before, 1e-6 * sw.cost_before);  // the same objective, summed in chunks
  EXPECT_LT(s.cost_after, 1.05 * sw.cost_after);
  BodyData a(model), b(model);
  double worst_mm = 0;
  for (int i = 0; i < win.size(); ++i) {
    EXPECT_EQ(win.frames[i], i);
    ForwardKinematics(model, win.q[i], &a);
    ForwardKinematics(model, one.q[i], &b);
    worst_mm = std::max(worst_mm, 1000.0 * (a.markers - b.markers).colwise().norm().maxCoeff());
  }
  EXPECT_LT(worst_mm, 20.0);

  SmootherOptions big = whole;
  big.offline_window = static_cast<int>(one.size());  // exactly one window
  big.offline_margin = 4;
  SmoothSummary sb;
  const PoseTrack same = SmoothTrackedPoses(model, take.rig, take.detections, take.info.fps, tracked.poses, big, &sb);
  for (int i = 0; i < same.size(); ++i) EXPECT_EQ(same.q[i], one.q[i]) << i;
  EXPECT_EQ(sb.cost_after, sw.cost_after);

  // The lag smoother's objective, summed in chunks past the window, is the same function.
  SmootherOptions lag = TrackSmootherOptions(CheapOptions(), "lag:3");
  SmoothSummary l1, l2;
  const PoseTrack lag_whole =
      SmoothTrackedPoses(model, take.rig, take.detections, take.info.fps, tracked.poses, lag, &l1);
  lag.offline_window = 7;
  lag.offline_margin = 2;
  const PoseTrack lag_chunks =
      SmoothTrackedPoses(model, take.rig, take.detections, take.info.fps, tracked.poses, lag, &l2);
  for (int i = 0; i < lag_whole.size(); ++i) EXPECT_EQ(lag_whole.q[i], lag_chunks.q[i]) << i;
  EXPECT_NEAR(l2.cost_before, l1.cost_before, 1e-9 * l1.cost_before);
  EXPECT_NEAR(l2.cost_after, l1.cost_after, 1e-9 * l1.cost_after);
}

}  // namespace
}  // namespace swarmcap
