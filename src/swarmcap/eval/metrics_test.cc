#include "swarmcap/eval/metrics.h"

#include <cmath>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "swarmcap/util/text.h"

namespace swarmcap {
namespace {

namespace fs = std::filesystem;

std::string TempPath(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / "swarmcap_metrics_test";
  fs::create_directories(dir);
  return (dir / name).string();
}

// Distinct, body-sized marker positions (metres).
Eigen::Matrix3Xd TruthFrame(int frame) {
  Eigen::Matrix3Xd p(3, kNumMarkers);
  for (int m = 0; m < kNumMarkers; ++m) {
    p.col(m) << 0.05 * m + 0.01 * frame, 0.1 * (m % 7), 1.0 - 0.03 * m;
  }
  return p;
}

// A track of frames with the given per-frame truth.
MarkerTrack MakeTruth(const std::vector<int>& frames) {
  MarkerTrack t;
  for (int f : frames) {
    t.frames.push_back(f);
    t.positions.push_back(TruthFrame(f));
  }
  return t;
}

// Offsets marker m of `track`'s frame i by `mm` millimetres along the
// direction (3, 4, 0) / 5 (so both x and y change).
void Offset(MarkerTrack* track, int i, int m, double mm) {
  track->positions[i].col(m) += Eigen::Vector3d(0.6, 0.8, 0.0) * (mm / 1000.0);
}

// Frame 0: markers 0..9 off by 10 mm, 10..18 by 200 mm; frame 1: all 30 mm.
MarkerTrack TwoFrameEstimate() {
  MarkerTrack e = MakeTruth({0, 1});
  for (int m = 0; m < kNumMarkers; ++m) {
    Offset(&e, 0, m, m < 10 ? 10.0 : 200.0);
    Offset(&e, 1, m, 30.0);
  }
  return e;
}

constexpr double kTol = 1e-6;  // mm

TEST(Metrics, TwoFramesKnownOffsetsFrameAveraged) {
  const EvalResult r = Evaluate(MakeTruth({0, 1}), TwoFrameEstimate());
  EXPECT_EQ(r.num_frames, 2);
  EXPECT_EQ(r.num_markers, kNumMarkers);
  ASSERT_EQ(r.per_frame.size(), 2u);
  // Frame 0: (10 * 10 + 9 * 200) / 19 = 100 mm; 10 of 19 within 100 mm.
  EXPECT_NEAR(r.per_frame[0].mean_mm, 100.0, kTol);
  EXPECT_NEAR(r.per_frame[0].mmta_pct, 100.0 * 10 / 19, kTol);
  EXPECT_NEAR(r.per_frame[0].mmtp_mm, 10.0, kTol);
  EXPECT_EQ(r.per_frame[0].matched, 10);
  EXPECT_NEAR(r.per_frame[1].mean_mm, 30.0, kTol);
  EXPECT_NEAR(r.per_frame[1].mmta_pct, 100.0, kTol);
  EXPECT_NEAR(r.per_frame[1].mmtp_mm, 30.0, kTol);
  // mu = (100 + 30) / 2, population sigma = 35.
  EXPECT_NEAR(r.mean_mm, 65.0, kTol);
  EXPECT_NEAR(r.std_mm, 35.0, kTol);
  EXPECT_NEAR(r.mmta_pct, (100.0 * 10 / 19 + 100.0) / 2, kTol);
  EXPECT_NEAR(r.mmtp_mm, 20.0, kTol);
  EXPECT_EQ(r.frames_without_match, 0);
  EXPECT_EQ(r.truth_markers, 38);
  EXPECT_EQ(r.matched_markers, 29);
  EXPECT_EQ(r.missing_estimates, 0);
}

TEST(Metrics, TwoFramesKnownOffsetsPooled) {
  const EvalResult r = Evaluate(MakeTruth({0, 1}), TwoFrameEstimate());
  // Errors: 10 x 10, 9 x 200, 19 x 30 mm. Mean 2470 / 38 = 65.
  EXPECT_NEAR(r.pooled.mean_mm, 65.0, kTol);
  // Population variance: (10 * 55^2 + 9 * 135^2 + 19 * 35^2) / 38 = 5725.
  EXPECT_NEAR(r.pooled.std_mm, std::sqrt(5725.0), kTol);
  EXPECT_NEAR(r.pooled.mmta_pct, 100.0 * 29 / 38, kTol);
  EXPECT_NEAR(r.pooled.mmtp_mm, (100.0 + 570.0) / 29, kTol);
  // Per marker: pelvis (10 + 30) / 2, r_toe (200 + 30) / 2.
  ASSERT_EQ(r.per_marker_mean_mm.size(), static_cast<size_t>(kNumMarkers));
  EXPECT_EQ(r.marker_names[0], "pelvis");
  EXPECT_NEAR(r.per_marker_mean_mm[0], 20.0, kTol);
  EXPECT_NEAR(r.per_marker_mean_mm[18], 115.0, kTol);
}

TEST(Metrics, ThresholdChangesMatches) {
  EvalOptions o;
  o.threshold_mm = 250.0;
  const EvalResult r = Evaluate(MakeTruth({0, 1}), TwoFrameEstimate(), o);
  EXPECT_NEAR(r.mmta_pct, 100.0, kTol);
  EXPECT_NEAR(r.mmtp_mm, 65.0, kTol);
  o.threshold_mm = 20.0;
  const EvalResult s = Evaluate(MakeTruth({0, 1}), TwoFrameEstimate(), o);
  EXPECT_EQ(s.frames_without_match, 1);  // frame 1: all 30 mm
  EXPECT_NEAR(s.mmtp_mm, 10.0, kTol);     // only frame 0 has matches
  EXPECT_NEAR(s.mmta_pct, (100.0 * 10 / 19 + 0.0) / 2, kTol);
}

TEST(Metrics, MatchIsStrictlyCloserThanTheThreshold) {
  MarkerTrack truth, est;
  truth.frames = est.frames = {0};
  truth.positions = {Eigen::Matrix3Xd::Zero(3, kNumMarkers)};
  est.positions = {Eigen::Matrix3Xd::Zero(3, kNumMarkers)};
  est.positions[0].row(0).setConstant(0.1);  // 1000 * 0.1 == 100.0 exactly
  const EvalResult at = Evaluate(truth, est);
  ASSERT_EQ(at.per_frame[0].mean_mm, 100.0);
  EXPECT_EQ(at.per_frame[0].matched, 0);
  EvalOptions o;
  o.threshold_mm = 100.000001;
  EXPECT_EQ(Evaluate(truth, est, o).per_frame[0].matched, kNumMarkers);
}

TEST(Metrics, FrameWithoutMatch) {
  MarkerTrack truth = MakeTruth({4, 5, 6});
  MarkerTrack est = truth;
  for (int m = 0; m < kNumMarkers; ++m) {
    Offset(&est, 0, m, 5.0);
    Offset(&est, 1, m, 150.0);  // frame 5: nothing within 100 mm
    Offset(&est, 2, m, 15.0);
  }
  const EvalResult r = Evaluate(truth, est);
  EXPECT_EQ(r.frames_without_match, 1);
  EXPECT_EQ(r.per_frame[1].matched, 0);
  EXPECT_TRUE(std::isnan(r.per_frame[1].mmtp_mm));
  EXPECT_NEAR(r.per_frame[1].mmta_pct, 0.0, kTol);
  EXPECT_NEAR(r.mmtp_mm, 10.0, kTol);  // (5 + 15) / 2 over frames with matches
  EXPECT_NEAR(r.mmta_pct, 200.0 / 3, kTol);
  EXPECT_NEAR(r.mean_mm, (5.0 + 150.0 + 15.0) / 3, kTol);
  EXPECT_NEAR(r.pooled.mmtp_mm, 10.0, kTol);

  // No match at all: MMTP undefined (NaN) both ways.
  MarkerTrack far = truth;
  for (int i = 0; i < 3; ++i) {
    for (int m = 0; m < kNumMarkers; ++m) Offset(&far, i, m, 500.0);
  }
  const EvalResult n = Evaluate(truth, far);
  EXPECT_EQ(n.frames_without_match, 3);
  EXPECT_TRUE(std::isnan(n.mmtp_mm));
  EXPECT_TRUE(std::isnan(n.pooled.mmtp_mm));
  EXPECT_NEAR(n.mmta_pct, 0.0, kTol);
  EXPECT_NEAR(n.mean_mm, 500.0, kTol);
  const nlohmann::json j = EvalResultToJson(n);
  EXPECT_TRUE(j["mmtp_mm"].is_null());
  EXPECT_TRUE(j["pooled"]["mmtp_mm"].is_null());
}

TEST(Metrics, NanInTruthSkippedNanInEstimateIsAMiss) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  MarkerTrack truth = MakeTruth({0, 1});
  MarkerTrack est = truth;
  for (int m = 0; m < kNumMarkers; ++m) {
    Offset(&est, 0, m, 10.0);
    Offset(&est, 1, m, 20.0);
  }
  truth.positions[0].col(0).setConstant(nan);  // pelvis has no truth in frame 0
  est.positions[0](1, 1) = nan;                 // neck not estimated in frame 0
  const EvalResult r = Evaluate(truth, est);
  EXPECT_EQ(r.per_frame[0].num_truth, 18);
  EXPECT_EQ(r.per_frame[0].num_estimated, 17);
  EXPECT_EQ(r.per_frame[0].matched, 17);
  EXPECT_NEAR(r.per_frame[0].mean_mm, 10.0, kTol);  // the miss has no distance
  EXPECT_NEAR(r.per_frame[0].mmta_pct, 100.0 * 17 / 18, kTol);
  EXPECT_NEAR(r.mean_mm, 15.0, kTol);
  EXPECT_NEAR(r.std_mm, 5.0, kTol);
  EXPECT_NEAR(r.mmta_pct, (100.0 * 17 / 18 + 100.0) / 2, kTol);
  EXPECT_NEAR(r.mmtp_mm, 15.0, kTol);
  EXPECT_EQ(r.truth_markers, 37);
  EXPECT_EQ(r.estimated_markers, 36);
  EXPECT_EQ(r.missing_estimates, 1);
  EXPECT_NEAR(r.pooled.mean_mm, 550.0 / 36, kTol);
  EXPECT_NEAR(r.pooled.mmta_pct, 100.0 * 36 / 37, kTol);
  EXPECT_NEAR(r.pooled.mmtp_mm, 550.0 / 36, kTol);
  EXPECT_NEAR(r.per_marker_mean_mm[0], 20.0, kTol);  // frame 1 only
  EXPECT_NEAR(r.per_marker_mean_mm[1], 20.0, kTol);
  EXPECT_NEAR(r.per_marker_mean_mm[2], 15.0, kTol);
}

TEST(Metrics, FramesWithoutTruthOrEstimate) {
  MarkerTrack truth = MakeTruth({0, 1, 2});
  MarkerTrack est = truth;
  for (int m = 0; m < kNumMarkers; ++m) Offset(&est, 0, m, 40.0);
  truth.positions[1] = MarkerTrack::AbsentFrame();  // frame 1: no truth at all
  est.positions[2] = MarkerTrack::AbsentFrame();    // frame 2: tracker output nothing
  const EvalResult r = Evaluate(truth, est);
  EXPECT_EQ(r.frames_without_truth, 1);
  EXPECT_EQ(r.frames_without_estimate, 1);
  EXPECT_EQ(r.frames_without_match, 1);  // frame 2
  EXPECT_NEAR(r.mean_mm, 40.0, kTol);    // frame 0 only
  EXPECT_NEAR(r.std_mm, 0.0, kTol);
  EXPECT_NEAR(r.mmta_pct, 50.0, kTol);  // (100 + 0) / 2, frame 1 skipped
  EXPECT_NEAR(r.pooled.mmta_pct, 50.0, kTol);
  EXPECT_EQ(r.missing_estimates, kNumMarkers);
  EXPECT_TRUE(std::isnan(r.per_frame[1].mmta_pct));
  EXPECT_TRUE(std::isnan(r.per_frame[2].mean_mm));
}

TEST(Metrics, MissingFramesErrorOrAllowed) {
  const MarkerTrack truth = MakeTruth({0, 1, 2});
  MarkerTrack est = MakeTruth({1, 2, 3});
  Offset(&est, 0, 0, 19.0);  // frame 1, pelvis
  EvalOptions o;
  o.estimate_label = "est.csv";
  try {
    Evaluate(truth, est, o);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.where().file, "est.csv");
    EXPECT_EQ(e.where().field, "frame");
    EXPECT_NE(e.message().find("no estimate (0)"), std::string::npos) << e.what();
  }
  o.allow_missing = true;
  const EvalResult r = Evaluate(truth, est, o);
  EXPECT_EQ(r.num_frames, 2);
  EXPECT_EQ(r.missing_in_estimate, std::vector<int>{0});
  EXPECT_EQ(r.missing_in_truth, std::vector<int>{3});
  EXPECT_EQ(r.per_frame[0].frame, 1);
  EXPECT_NEAR(r.per_frame[0].mean_mm, 1.0, kTol);
  EXPECT_NEAR(r.mean_mm, 0.5, kTol);

  // Estimate has extra frames only: still an error without allow_missing.
  EXPECT_THROW(Evaluate(MakeTruth({1}), MakeTruth({1, 2})), InputError);
  // Nothing in common: an error even with allow_missing.
  EXPECT_THROW(Evaluate(MakeTruth({0}), MakeTruth({5}), o), InputError);
  // A duplicate frame.
  MarkerTrack dup = MakeTruth({0, 0});
  EXPECT_THROW(Evaluate(dup, MakeTruth({0})), InputError);
}

TEST(Metrics, FrameOrderDoesNotMatter) {
  MarkerTrack est = TwoFrameEstimate();
  std::swap(est.frames[0], est.frames[1]);
  std::swap(est.positions[0], est.positions[1]);
  const EvalResult r = Evaluate(MakeTruth({0, 1}), est);
  EXPECT_NEAR(r.per_frame[0].mean_mm, 100.0, kTol);
  EXPECT_NEAR(r.mean_mm, 65.0, kTol);
}

TEST(Metrics, OptionsValidation) {
  EvalOptions o;
  std::string error;
  EXPECT_TRUE(o.IsValid(&error));
  o.threshold_mm = 0;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("threshold_mm"), std::string::npos);
  o.threshold_mm = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(o.IsValid(nullptr));
  EXPECT_THROW(Evaluate(MakeTruth({0}), MakeTruth({0}), o), UsageError);
}

TEST(Metrics, JsonHasEveryKeyAndNullForNan) {
  MarkerTrack truth = MakeTruth({0, 1});
  truth.positions[0].col(3).setConstant(std::numeric_limits<double>::quiet_NaN());
  truth.positions[1].col(3).setConstant(std::numeric_limits<double>::quiet_NaN());
  const EvalResult r = Evaluate(truth, TwoFrameEstimate());
  const nlohmann::json j = EvalResultToJson(r);
  for (const char* key :
       {"frames", "markers", "mean_mm", "std_mm", "mmta_pct", "mmtp_mm", "pooled",
        "per_marker_mean_mm", "threshold_mm", "frames_without_match", "missing_in_estimate",
        "missing_in_truth", "counts"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  for (const char* key : {"mean_mm", "std_mm", "mmta_pct", "mmtp_mm"}) {
    EXPECT_TRUE(j["pooled"].contains(key)) << key;
  }
  EXPECT_EQ(j["frames"], 2);
  EXPECT_EQ(j["markers"], kNumMarkers);
  EXPECT_NEAR(j["mean_mm"].get<double>(), r.mean_mm, 1e-12);
  EXPECT_EQ(j["per_marker_mean_mm"].size(), static_cast<size_t>(kNumMarkers));
  EXPECT_TRUE(j["per_marker_mean_mm"]["l_shoulder"].is_null());  // never in the truth
  EXPECT_NEAR(j["per_marker_mean_mm"]["pelvis"].get<double>(), 20.0, kTol);
  EXPECT_TRUE(j["missing_in_estimate"].is_array());
  // The text is valid JSON with null (not NaN) and parses back.
  const std::string text = j.dump();
  EXPECT_EQ(text.find("NaN"), std::string::npos);
  EXPECT_EQ(text.find("nan"), std::string::npos);
  const nlohmann::json back = nlohmann::json::parse(text);
  EXPECT_TRUE(back["per_marker_mean_mm"]["l_shoulder"].is_null());
}

TEST(Metrics, TextSummaryInMillimetres) {
  const std::string text = EvalResultToText(Evaluate(MakeTruth({0, 1}), TwoFrameEstimate()));
  EXPECT_NE(text.find("2 frames"), std::string::npos) << text;
  EXPECT_NE(text.find("mean 65.00 mm"), std::string::npos) << text;
  EXPECT_NE(text.find("std 35.00 mm"), std::string::npos) << text;
  EXPECT_NE(text.find("MMTP 20.00 mm"), std::string::npos) << text;
  EXPECT_NE(text.find("pooled"), std::string::npos) << text;
}

TEST(Metrics, PerFrameCsv) {
  MarkerTrack truth = MakeTruth({7, 8});
  MarkerTrack est = truth;
  for (int m = 0; m < kNumMarkers; ++m) {
    Offset(&est, 0, m, 12.5);
    Offset(&est, 1, m, 300.0);
  }
  const std::string path = TempPath("per_frame.csv");
  WritePerFrameCsv(path, Evaluate(truth, est));
  const std::vector<std::string> lines = SplitLines(ReadFileToString(path));
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0], "frame,mean_mm,mmta_pct,mmtp_mm,matched");
  EXPECT_EQ(lines[1], "7,12.500000,100.000000,12.500000,19");
  EXPECT_EQ(lines[2], "8,300.000000,0.000000,nan,0");
}

TEST(Metrics, CsvRoundTripGivesTheSameResult) {
  MarkerTrack truth = MakeTruth({0, 1});
  truth.positions[1].col(5).setConstant(std::numeric_limits<double>::quiet_NaN());
  const MarkerTrack est = TwoFrameEstimate();
  const std::string tp = TempPath("truth.csv"), ep = TempPath("estimate.csv");
  WriteMarkerCsv(tp, truth);
  WriteMarkerCsv(ep, est);
  const EvalResult a = Evaluate(truth, est);
  const EvalResult b = Evaluate(ReadMarkerCsv(tp), ReadMarkerCsv(ep));
  EXPECT_NEAR(a.mean_mm, b.mean_mm, 1e-4);
  EXPECT_NEAR(a.std_mm, b.std_mm, 1e-4);
  EXPECT_NEAR(a.mmta_pct, b.mmta_pct, 1e-9);
  EXPECT_NEAR(a.pooled.mmtp_mm, b.pooled.mmtp_mm, 1e-4);
  EXPECT_EQ(a.truth_markers, b.truth_markers);
  EXPECT_EQ(b.truth_markers, 37);
}

}  // namespace
}  // namespace swarmcap
