#include "swarmcap/synth/synthesize.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "swarmcap/body/markers.h"
#include "swarmcap/io/take.h"
#include "swarmcap/util/text.h"
#include "tests/testing.h"

namespace swarmcap {
namespace {
namespace fs = std::filesystem;

std::string TempDir(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("swarmcap_synth_test_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  return p.string();
}

// For every detection, the distance (px) to the nearest projected truth
// marker, and which marker that is.
struct Match {
  double dist;
  int marker;
};
std::vector<Match> MatchDetections(const Take& take, int f, int v) {
  std::vector<Match> out;
  const Camera& cam = take.rig.cameras[v];
  const Eigen::Matrix2Xd& d = take.detections.At(f, v);
  for (int i = 0; i < d.cols(); ++i) {
    Match best{1e300, -1};
    for (int m = 0; m < kNumMarkers; ++m) {
      Eigen::Vector2d px;
      if (!cam.Project(take.truth->positions[f].col(m), &px)) continue;
      const double dist = (px - d.col(i)).norm();
      if (dist < best.dist) best = {dist, m};
    }
    out.push_back(best);
  }
  return out;
}

TEST(Synthesize, CleanTakeReprojectsExactlyThroughTheWrittenFiles) {
  SynthOptions o;
  o.motion = "builtin:walk";
  o.builtin_duration_s = 2.0;
  const std::string dir = TempDir("clean");
  WriteTake(Synthesize(o), dir);
  const Take take = ReadTake(dir);
  ASSERT_TRUE(take.truth.has_value());
  EXPECT_EQ(take.info.num_frames, 50);
  EXPECT_EQ(take.rig.num_cameras(), 4);
  EXPECT_EQ(take.info.views, (std::vector<std::string>{"cam00", "cam04", "cam08", "cam12"}));
  for (int f = 0; f < take.info.num_frames; ++f) {
    for (int v = 0; v < 4; ++v) {
      ASSERT_EQ(take.detections.At(f, v).cols(), kNumMarkers) << "frame " << f << " view " << v;
      std::vector<int> seen(kNumMarkers, 0);
      for (const Match& m : MatchDetections(take, f, v)) {
        EXPECT_LT(m.dist, 1e-6);
        seen[m.marker]++;
      }
      for (int m = 0; m < kNumMarkers; ++m) EXPECT_EQ(seen[m], 1);
    }
  }
  fs::remove_all(dir);
}

TEST(Synthesize, DetectionRateAndFalsePositivesHaveTheRequestedStatistics) {
  SynthOptions o;
  o.motion = "builtin:jog";
  o.builtin_duration_s = 8.0;  // 200 frames x 4 views
  o.detection_rate = 0.7;
  o.false_positives_pct = 40.0;
  o.seed = 11;
  const Take take = Synthesize(o);
  long true_det = 0, false_det = 0, cells = 0;
  for (int f = 0; f < take.info.num_frames; ++f) {
    for (int v = 0; v < 4; ++v) {
      ++cells;
      for (const Match& m : MatchDetections(take, f, v)) (m.dist < 1e-9 ? true_det : false_det)++;
    }
  }
  const double n = cells * kNumMarkers;
  const double rate = true_det / n;
  const double sigma_rate = std::sqrt(0.7 * 0.3 / n);
  EXPECT_NEAR(rate, 0.7, 4 * sigma_rate);
  const double fp_mean = 0.40 * kNumMarkers;  // Poisson mean per view per frame
  EXPECT_NEAR(static_cast<double>(false_det) / cells, fp_mean, 4 * std::sqrt(fp_mean / cells));
}

TEST(Synthesize, PixelAndMarkerNoiseHaveTheRequestedSigma) {
  // Pixel noise: residuals to the clean projection have sigma noise_px per axis.
  SynthOptions o;
  o.motion = "builtin:walk";
  o.builtin_duration_s = 4.0;
  o.noise_px = 0.8;
  o.seed = 5;
  Take take = Synthesize(o);
  double sum2 = 0;
  long count = 0;
  for (int f = 0; f < take.info.num_frames; ++f) {
    for (int v = 0; v < 4; ++v) {
      for (const Match& m : MatchDetections(take, f, v)) {
        sum2 += m.dist * m.dist;
        ++count;
      }
    }
  }
  ASSERT_GT(count, 5000);
  // E|r|^2 = 2 sigma^2 for 2D isotropic noise.
  EXPECT_NEAR(std::sqrt(sum2 / (2.0 * count)), 0.8, 0.03);

  // 3D noise: r^T (J J^T s^2)^-1 r is chi-square with 2 dof (mean 2), where
  // J is the projection's Jacobian at the marker.
  o.noise_px = 0.0;
  o.noise_mm = 4.0;
  take = Synthesize(o);
  double chi2 = 0;
  count = 0;
  const double s = 0.004;
  for (int f = 0; f < take.info.num_frames; ++f) {
    for (int v = 0; v < 4; ++v) {
      const Camera& cam = take.rig.cameras[v];
      const Eigen::Matrix2Xd& d = take.detections.At(f, v);
      for (int i = 0; i < d.cols(); ++i) {
        // Nearest marker.
        int best = -1;
        double best_d = 1e300;
        Eigen::Vector2d best_px = Eigen::Vector2d::Zero();
        for (int m = 0; m < kNumMarkers; ++m) {
          Eigen::Vector2d px;
          cam.Project(take.truth->positions[f].col(m), &px);
          if ((px - d.col(i)).norm() < best_d) best_d = (px - d.col(i)).norm(), best = m, best_px = px;
        }
        const Eigen::Vector3d x = take.truth->positions[f].col(best);
        Eigen::Matrix<double, 2, 3> jac;
        for (int k = 0; k < 3; ++k) {
          Eigen::Vector3d dx = Eigen::Vector3d::Zero();
          dx[k] = 1e-6;
          Eigen::Vector2d a, b;
          cam.Project(x + dx, &a);
          cam.Project(x - dx, &b);
          jac.col(k) = (a - b) / 2e-6;
        }
        const Eigen::Matrix2d cov = s * s * jac * jac.transpose();
        const Eigen::Vector2d r = d.col(i) - best_px;
        chi2 += r.dot(cov.ldlt().solve(r));
        ++count;
      }
    }
  }
  EXPECT_NEAR(chi2 / count, 2.0, 0.1);
}

std::string Slurp(const std::string& p) { return ReadFileToString(p); }

TEST(Synthesize, SameSeedGivesAByteIdenticalTake) {
  SynthOptions o;
  o.motion = "builtin:skip";
  o.builtin_duration_s = 1.0;
  o.detection_rate = 0.8;
  o.false_positives_pct = 20;
  o.noise_mm = 10;
  o.noise_px = 0.5;
  o.clutter = "body";
  o.seed = 99;
  const std::string a = TempDir("a"), b = TempDir("b"), c = TempDir("c");
  WriteTake(Synthesize(o), a);
  WriteTake(Synthesize(o), b);
  o.seed = 100;
  WriteTake(Synthesize(o), c);
  for (const char* f : {"take.json", "cameras.json", "detections.csv", "truth.csv", "subject.bvh"}) {
    EXPECT_EQ(Slurp(a + "/" + f), Slurp(b + "/" + f)) << f;
  }
  EXPECT_NE(Slurp(a + "/detections.csv"), Slurp(c + "/detections.csv"));
  for (const auto& d : {a, b, c}) fs::remove_all(d);
}

TEST(Synthesize, FrameRangeSelectsOutputFrames) {
  SynthOptions o;
  o.motion = "builtin:wave";
  o.builtin_duration_s = 2.0;
  const Take all = Synthesize(o);
  o.frame_begin = 10;
  o.frame_end = 20;
  const Take part = Synthesize(o);
  ASSERT_EQ(part.info.num_frames, 10);
  EXPECT_TRUE(part.truth->positions[0].isApprox(all.truth->positions[10], 1e-12));
  int b, e;
  ParseFrameRange("5:", &b, &e);
  EXPECT_EQ(b, 5);
  EXPECT_EQ(e, -1);
  EXPECT_THROW(ParseFrameRange("9:3", &b, &e), UsageError);
  EXPECT_THROW(ParseFrameRange("x:3", &b, &e), UsageError);
}

TEST(Synthesize, BadOptionsAreUsageErrors) {
  SynthOptions o;
  o.motion = "builtin:walk";
  o.detection_rate = 1.5;
  EXPECT_THROW(Synthesize(o), UsageError);
  o.detection_rate = 1.0;
  o.motion = "builtin:fly";
  EXPECT_THROW(Synthesize(o), UsageError);
}

TEST(Synthesize, WriteTakeRefusesToReplaceAForeignFolder) {
  const std::string dir = TempDir("foreign");
  fs::create_directories(dir);
  { std::ofstream(dir + "/precious.txt") << "keep me"; }
  SynthOptions o;
  o.motion = "builtin:walk";
  o.builtin_duration_s = 0.4;
  EXPECT_THROW(WriteTake(Synthesize(o), dir), UsageError);
  EXPECT_EQ(Slurp(dir + "/precious.txt"), "keep me");
  // No staging folder is left behind.
  for (const auto& e : fs::directory_iterator(fs::path(dir).parent_path())) {
    EXPECT_EQ(e.path().filename().string().find("." + fs::path(dir).filename().string() + ".partial"),
              std::string::npos);
  }
  fs::remove_all(dir);
}

// Every shared clip: a clean 4-view 25 fps take has 19 x 4 detections per
// frame, and truth.csv reprojected through cameras.json reproduces them.
TEST(Synthesize, EverySharedClipGivesACompleteCleanTake) {
  SWARMCAP_REQUIRE_SHARED_MOCAP(mocap);
  int clips = 0;
  for (const auto& e : fs::directory_iterator(mocap)) {
    const std::string path = e.path().string();
    const std::string ext = e.path().extension().string();
    if (ext != ".bvh" && ext != ".amc") continue;
    SynthOptions o;
    o.motion = path;
    if (ext == ".amc") {
      const std::string stem = e.path().stem().string();  // cmu_s02_walk_t01
      o.skeleton_path = mocap + "/" + stem.substr(0, stem.find('_', 4)) + ".asf";
    }
    const std::string dir = TempDir("clip");
    WriteTake(Synthesize(o), dir);
    const Take take = ReadTake(dir);
    ++clips;
    for (int f = 0; f < take.info.num_frames; ++f) {
      for (int v = 0; v < 4; ++v) {
        ASSERT_EQ(take.detections.At(f, v).cols(), kNumMarkers) << path << " frame " << f << " view " << v;
        for (const Match& m : MatchDetections(take, f, v)) ASSERT_LT(m.dist, 1e-6) << path;
      }
    }
    fs::remove_all(dir);
  }
  EXPECT_EQ(clips, 18);
}

}  // namespace
}  // namespace swarmcap
