// Knowing when tracking fails (quality.h, TrackTake's lost / recovered
// handling) and the floor at the detections' quality (FitTakeToDetections,
// detection_labels.csv).
#include "swarmcap/track/quality.h"

#include <unistd.h>

#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>

#include "swarmcap/body/kinematics.h"
#include "swarmcap/eval/metrics.h"
#include "swarmcap/synth/synthesize.h"
#include "swarmcap/track/oracle_fit.h"
#include "swarmcap/track/track_output.h"
#include "swarmcap/track/tracker.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap {
namespace {

namespace fs = std::filesystem;

std::string TempDir(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("swarmcap_quality_test_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  return p.string();
}

Take MakeTake(double duration_s, double noise_mm = 0.0, double dr = 1.0, double fp = 0.0) {
  SynthOptions o;
  o.motion = "builtin:walk";
  o.builtin_duration_s = duration_s;
  o.noise_mm = noise_mm;
  o.detection_rate = dr;
  o.false_positives_pct = fp;
  o.seed = 2;
  return Synthesize(o);
}

TEST(DetectionLabels, SynthLabelsEveryDetectionWithItsMarker) {
  const Take take = MakeTake(0.4, 0.0, 0.9, 20.0);
  ASSERT_TRUE(take.detection_labels.has_value());
  const DetectionLabels& l = *take.detection_labels;
  int true_ones = 0, false_ones = 0;
  for (int f = 0; f < take.detections.num_frames(); ++f) {
    for (int v = 0; v < take.detections.num_views(); ++v) {
      const Eigen::Matrix2Xd& d = take.detections.At(f, v);
      ASSERT_EQ(static_cast<Eigen::Index>(l.At(f, v).size()), d.cols());
      for (Eigen::Index k = 0; k < d.cols(); ++k) {
        const int m = l.At(f, v)[k];
        if (m < 0) {
          ++false_ones;
          continue;
        }
        ++true_ones;
        // No noise: the detection is the marker's projection.
        Eigen::Vector2d px;
        ASSERT_TRUE(take.rig.cameras[v].Project(take.truth->positions[f].col(m), &px));
        EXPECT_LT((px - d.col(k)).norm(), 1e-6);
      }
    }
  }
  EXPECT_GT(true_ones, 0);
  EXPECT_GT(false_ones, 0);
}

TEST(DetectionLabels, RoundTripThroughTheTakeFolderAndStrictReader) {
  const Take take = MakeTake(0.3, 0.0, 0.9, 20.0);
  const std::string dir = TempDir("labels");
  WriteTake(take, dir);
  ASSERT_TRUE(fs::exists(dir + "/detection_labels.csv"));
  const Take back = ReadTake(dir);
  EXPECT_FALSE(back.detection_labels.has_value());  // the tracker's view of a take never has them
  const DetectionLabels l = ReadDetectionLabelsCsv(dir + "/detection_labels.csv", dir + "/detections.csv",
                                                   take.info.num_frames, take.detections.num_views());
  EXPECT_EQ(l.labels, take.detection_labels->labels);
  // ReadTake does not need the file.
  fs::remove(dir + "/detection_labels.csv");
  EXPECT_NO_THROW(ReadTake(dir));
  // Bad files name the line and field.
  WriteFileAtomically(dir + "/detection_labels.csv", "row,marker\n0,l_knee\n0,pelvis\n");
  try {
    ReadDetectionLabelsCsv(dir + "/detection_labels.csv", dir + "/detections.csv", take.info.num_frames,
                           take.detections.num_views());
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.where().line, 3);
    EXPECT_EQ(e.where().field, "row");
  }
  WriteFileAtomically(dir + "/detection_labels.csv", "row,marker\n0,elbow\n");
  EXPECT_THROW(ReadDetectionLabelsCsv(dir + "/detection_labels.csv", dir + "/detections.csv", take.info.num_frames,
                                      take.detections.num_views()),
               InputError);
  fs::remove_all(dir);
}

TEST(DetectionFloor, FitsTheLabelledDetectionsAtTheNoiseLevel) {
  for (double noise : {0.0, 10.0}) {
    const Take take = MakeTake(0.6, noise, 0.9, 20.0);
    const BodyModel model = BuildTakeBodyModel(take);
    const OracleFitResult floor = FitTakeToDetections(take, *take.detection_labels, model);
    const OracleFitResult oracle = FitTakeToTruth(take, model);
    const EvalResult e = Evaluate(*take.truth, floor.markers, EvalOptions{});
    const EvalResult o = Evaluate(*take.truth, oracle.markers, EvalOptions{});
    SCOPED_TRACE(noise);
    // Never better than fitting the truth itself, and close to it on clean
    // detections; noisy ones cost accuracy but stay near the noise level.
    EXPECT_GE(e.mean_mm, o.mean_mm - 0.05);
    if (noise == 0.0) {
      EXPECT_LT(e.mean_mm, o.mean_mm + 1.0);
    } else {
      EXPECT_GT(e.mean_mm, o.mean_mm + 1.0);
      EXPECT_LT(e.mean_mm, noise);
    }
  }
}

TEST(Quality, TruthPoseIsSupportedAndEmptyViewsAreLost) {
  const Take take = MakeTake(0.2);
  const BodyModel model = BuildTakeBodyModel(take);
  FrameObservations obs;
  obs.SetRig(take.rig);
  obs.SetFrame(take.detections, 0);
  const FrameQuality q = AssessFrame(model, obs, take.truth->positions[0], QualityOptions{});
  EXPECT_EQ(q.support, 1.0);
  EXPECT_LT(q.reproj_px, 0.5);  // the source markers vs the model's: a fraction of a pixel
  EXPECT_TRUE(q.unsupported.empty());
  EXPECT_FALSE(q.lost);
  // A pose 1 m away matches nothing.
  Eigen::Matrix3Xd away = take.truth->positions[0];
  away.row(0).array() += 1.0;
  const FrameQuality far = AssessFrame(model, obs, away, QualityOptions{});
  EXPECT_TRUE(far.lost);
  EXPECT_LT(far.support, 0.2);
  Detections empty(1, take.detections.num_views());
  obs.SetFrame(empty, 0);
  const FrameQuality none = AssessFrame(model, obs, take.truth->positions[0], QualityOptions{});
  EXPECT_TRUE(none.lost);
  EXPECT_EQ(none.support, 0.0);
  EXPECT_TRUE(std::isnan(none.reproj_px));
  EXPECT_EQ(none.unsupported.size(), 5u);  // every limb
}

// The acceptance test of issue 10: every detection removed for frames
// 40-59 of a 75-frame walk. Those frames are flagged (>= 18 of 20), at most
// 2 other frames are, and within 5 frames of the detections' return the
// error is back under 2 x the floor (fit --from-detections on the full take).
TEST(Quality, DetectionsRemovedForTwentyFramesAreFlaggedAndRecovered) {
  Take take = MakeTake(3.0);
  ASSERT_EQ(take.detections.num_frames(), 75);
  const BodyModel model = BuildTakeBodyModel(take);
  const OracleFitResult floor_fit = FitTakeToDetections(take, *take.detection_labels, model);
  const EvalResult floor = Evaluate(*take.truth, floor_fit.markers, EvalOptions{});
  for (int f = 40; f < 60; ++f) {
    for (int v = 0; v < take.detections.num_views(); ++v) take.detections.Mutable(f, v).resize(2, 0);
  }
  TrackerOptions o;
  o.particles = {40, 40, 40, 40, 40, 20};  // half the base budget: the test stays short
  const TrackResult r = TrackTake(take, model, o);
  const EvalResult e = Evaluate(*take.truth, r.markers, EvalOptions{});
  int flagged_gap = 0, flagged_other = 0;
  for (const FrameEstimate& f : r.frames) {
    const bool flagged = f.status != "tracked";
    if (f.frame >= 40 && f.frame < 60) {
      flagged_gap += flagged;
      EXPECT_TRUE(f.held) << f.frame;
      EXPECT_EQ(f.status, "lost") << f.frame;
    } else {
      flagged_other += flagged;
    }
  }
  EXPECT_GE(flagged_gap, 18);
  EXPECT_LE(flagged_other, 2);
  EXPECT_EQ(r.frames[60].status, "recovered");
  ASSERT_FALSE(r.reinits.empty());
  EXPECT_EQ(r.reinits[0].frame, 60);
  const double limit = 2.0 * floor.mean_mm;
  int back = -1;
  for (int f = 60; f < 75 && back < 0; ++f) {
    if (e.per_frame[f].mean_mm < limit) back = f;
  }
  EXPECT_GE(back, 60);
  EXPECT_LE(back, 65) << "floor " << floor.mean_mm << " mm";
  // And it stays there.
  for (int f = std::max(back, 60); f < 75; ++f) EXPECT_LT(e.per_frame[f].mean_mm, 2.5 * limit) << f;
  // The summary lists the non-tracked ranges.
  const nlohmann::json q = QualityJson(o, r);
  EXPECT_EQ(q["counts"]["lost"].get<int>(), 20);
  EXPECT_EQ(q["counts"]["recovered"].get<int>(), 1);
  ASSERT_GE(q["non_tracked"].size(), 2u);
}

// The tracker never reads detection_labels.csv: deleting it changes nothing.
TEST(Quality, TrackerOutputDoesNotDependOnTheLabels) {
  const Take take = MakeTake(0.32, 5.0, 0.9, 20.0);
  const std::string dir = TempDir("nolabels"), out_a = TempDir("out_a"), out_b = TempDir("out_b");
  WriteTake(take, dir);
  TrackerOptions o;
  o.particles = {20, 20, 20, 20, 20, 10};
  o.iterations = {5, 5, 5, 5, 5, 5};
  TrackTakeToFolder(dir, out_a, o);
  fs::remove(dir + "/detection_labels.csv");
  TrackTakeToFolder(dir, out_b, o);
  for (const char* f : {"poses.csv", "markers.csv"}) {
    EXPECT_EQ(ReadFileToString(out_a + "/" + f), ReadFileToString(out_b + "/" + f)) << f;
  }
  fs::remove_all(dir);
  fs::remove_all(out_a);
  fs::remove_all(out_b);
}

// A truth.csv with only frame 0 is enough for --init truth, and the run is
// evaluated on that frame instead of failing after the work.
TEST(Quality, PartialTruthIsTrackedAndEvaluatedOnItsFrames) {
  Take take = MakeTake(0.32);
  const std::string dir = TempDir("partial"), out = TempDir("partial_out");
  MarkerTrack first;
  first.frames = {0};
  first.positions = {take.truth->positions[0]};
  take.truth = first;
  WriteTake(take, dir);
  TrackerOptions o;
  o.particles = {20, 20, 20, 20, 20, 10};
  o.iterations = {5, 5, 5, 5, 5, 5};
  const TrackReport r = TrackTakeToFolder(dir, out, o);
  ASSERT_TRUE(r.eval.has_value());
  EXPECT_EQ(r.eval->per_frame.size(), 1u);
  EXPECT_EQ(r.result.frames.size(), static_cast<size_t>(take.info.num_frames));
  EXPECT_TRUE(fs::exists(out + "/frames.csv"));
  const std::string frames = ReadFileToString(out + "/frames.csv");
  EXPECT_EQ(frames.rfind("frame,fitness,evaluations,ms,support,reproj_px,status,unsupported\n", 0), 0u);
  fs::remove_all(dir);
  fs::remove_all(out);
}

}  // namespace
}  // namespace swarmcap
