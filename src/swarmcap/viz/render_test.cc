#include "swarmcap/viz/render.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "swarmcap/synth/synthesize.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"
#include "swarmcap/viz/draw.h"

namespace swarmcap::viz {
namespace {
namespace fs = std::filesystem;

std::string TempDir(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("swarmcap_render_test_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  return p.string();
}

// A tiny built-in take (2 s of walk at 25 fps, 4 views, model truth),
// synthesised once for every test.
const Take& TinyTake() {
  static const Take take = [] {
    SynthOptions o;
    o.motion = "builtin:walk";
    o.builtin_duration_s = 2.0;
    o.truth = "model";
    return Synthesize(o);
  }();
  return take;
}

// Writes the take and an estimate folder holding its truth as markers.csv.
struct Folders {
  std::string take, estimate;
};
Folders WriteInputs(const std::string& name, const MarkerTrack& estimate) {
  Folders f{TempDir(name + "_take"), TempDir(name + "_estimate")};
  WriteTake(TinyTake(), f.take);
  fs::create_directories(f.estimate);
  WriteMarkerCsv(f.estimate + "/markers.csv", estimate);
  return f;
}

cv::Vec3b Bgr(const cv::Scalar& s) {
  return {static_cast<uchar>(s[0]), static_cast<uchar>(s[1]), static_cast<uchar>(s[2])};
}

// How many of the markers that project well inside the image, outside the
// legend box, have exactly `color` at their (rounded) projected pixel.
struct PixelCount {
  int checked = 0;
  int matching = 0;
};
PixelCount CountColorAtMarkers(const cv::Mat& image, const Camera& camera, const Eigen::Matrix3Xd& markers,
                               const cv::Vec3b& color) {
  PixelCount c;
  const Eigen::Matrix2Xd px = ProjectSkeleton(camera, markers);
  for (int m = 0; m < px.cols(); ++m) {
    if (!px.col(m).allFinite() || !camera.InImage(px.col(m), 4.0)) continue;
    const int u = static_cast<int>(std::lround(px(0, m))), v = static_cast<int>(std::lround(px(1, m)));
    if (u < 260 && v < 130) continue;  // the legend box
    ++c.checked;
    if (image.at<cv::Vec3b>(v, u) == color) ++c.matching;
  }
  return c;
}

// How many detections (outside the legend) have a greenish pixel (the
// detection colour, anti-aliased) on their ring, right of the centre; a
// skeleton line drawn over the ring there may hide it.
PixelCount CountDetectionRings(const cv::Mat& image, const Eigen::Matrix2Xd& detections, const DrawStyle& style) {
  PixelCount n;
  for (int i = 0; i < detections.cols(); ++i) {
    const int u = static_cast<int>(std::lround(detections(0, i))) + style.detection_radius_px;
    const int v = static_cast<int>(std::lround(detections(1, i)));
    if ((u < 260 && v < 130) || u < 1 || v < 1 || u >= image.cols - 1 || v >= image.rows - 1) continue;
    ++n.checked;
    bool ring = false;
    for (int dv = -1; dv <= 1; ++dv) {
      for (int du = -1; du <= 1; ++du) {
        const cv::Vec3b p = image.at<cv::Vec3b>(v + dv, u + du);
        ring = ring || (p[1] >= 150 && p[0] < 100 && p[2] < 100);
      }
    }
    n.matching += ring ? 1 : 0;
  }
  return n;
}

TEST(Render, WritesEveryPictureWithTheCameraSizeAndTruthColourAtTheMarkers) {
  const Take& take = TinyTake();
  ASSERT_TRUE(take.truth.has_value());
  const Folders in = WriteInputs("ok", *take.truth);
  const std::string out = TempDir("ok_out");
  RenderOptions o;
  o.frames = {2, 11, 36};
  o.views = {0, 1, 2, 3};
  const RenderSummary s = RenderFolders(in.take, in.estimate, o, out);
  ASSERT_EQ(s.frames.size(), 3u);
  const Take read = ReadTake(in.take);  // the cameras as the renderer saw them
  const DrawStyle style;
  for (const RenderedFrame& f : s.frames) {
    EXPECT_NEAR(f.mean_error_mm, 0.0, 1e-6);  // the estimate is the truth
    ASSERT_EQ(f.view_files.size(), 4u);
    for (int v = 0; v < 4; ++v) {
      EXPECT_EQ(f.view_files[v], ViewFileName(f.frame, v));
      const cv::Mat image = cv::imread(out + "/" + f.view_files[v], cv::IMREAD_COLOR);
      ASSERT_FALSE(image.empty()) << f.view_files[v];
      const Camera& camera = read.rig.cameras[v];
      EXPECT_EQ(image.cols, 704);
      EXPECT_EQ(image.rows, 576);
      EXPECT_EQ(image.cols, camera.width);
      EXPECT_EQ(image.rows, camera.height);
      const PixelCount c = CountColorAtMarkers(image, camera, read.truth->positions[f.frame], Bgr(style.view_truth));
      EXPECT_GE(c.checked, 15) << f.view_files[v];
      EXPECT_EQ(c.matching, c.checked) << f.view_files[v];
      const PixelCount rings = CountDetectionRings(image, read.detections.At(f.frame, v), style);
      EXPECT_GE(rings.checked, 15) << f.view_files[v];
      EXPECT_GE(3 * rings.matching, 2 * rings.checked) << f.view_files[v];
      // The background is not the truth colour: the test can tell.
      EXPECT_NE(image.at<cv::Vec3b>(image.rows - 2, image.cols - 2), Bgr(style.view_truth));
    }
    const cv::Mat scene = cv::imread(out + "/" + f.scene_file, cv::IMREAD_COLOR);
    ASSERT_FALSE(scene.empty()) << f.scene_file;
    EXPECT_EQ(scene.cols, o.scene_width);
    EXPECT_EQ(scene.rows, o.scene_height);
    SceneCamera sc;
    const Eigen::Matrix3Xd& truth = read.truth->positions[f.frame];
    const Camera scene_camera = sc.MakeCamera(SceneTarget(&truth, &truth));
    const PixelCount c3 = CountColorAtMarkers(scene, scene_camera, truth, Bgr(style.scene_truth));
    EXPECT_GE(c3.checked, 15);
    EXPECT_EQ(c3.matching, c3.checked);  // no detections in the 3-D view
  }
  const nlohmann::json manifest = nlohmann::json::parse(ReadFileToString(out + "/render.json"));
  EXPECT_EQ(manifest["frames"].size(), 3u);
  EXPECT_EQ(manifest["frames"][1]["frame"], 11);
  EXPECT_EQ(manifest["views"], (std::vector<int>{0, 1, 2, 3}));
  fs::remove_all(in.take);
  fs::remove_all(in.estimate);
  fs::remove_all(out);
}

TEST(Render, EstimateIsDrawnInItsOwnColourAndItsErrorIsTheEvals) {
  const Take& take = TinyTake();
  MarkerTrack shifted = *take.truth;
  for (Eigen::Matrix3Xd& x : shifted.positions) x.row(0).array() += 0.3;  // 300 mm along x
  const std::string out = TempDir("shift_out");
  RenderOptions o;
  o.frames = {5};
  o.views = {1};
  const RenderSummary s = RenderTake(take, shifted, o, out);
  ASSERT_EQ(s.frames.size(), 1u);
  EXPECT_NEAR(s.frames[0].mean_error_mm, 300.0, 1e-6);
  const cv::Mat image = cv::imread(out + "/" + ViewFileName(5, 1), cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty());
  const DrawStyle style;
  const PixelCount est = CountColorAtMarkers(image, take.rig.cameras[1], shifted.positions[5], Bgr(style.view_estimate));
  EXPECT_GE(est.checked, 15);
  EXPECT_GE(est.matching, est.checked / 2);  // where the two skeletons cross, the truth is on top
  fs::remove_all(out);
}

TEST(Render, WithoutTruthTheErrorIsUndefined) {
  Take take = TinyTake();
  const MarkerTrack estimate = *take.truth;
  take.truth.reset();
  const std::string out = TempDir("notruth_out");
  RenderOptions o;
  o.frames = {0};
  o.views = {0};
  const RenderSummary s = RenderTake(take, estimate, o, out);
  EXPECT_TRUE(std::isnan(s.frames[0].mean_error_mm));
  EXPECT_TRUE(fs::exists(out + "/" + ViewFileName(0, 0)));
  EXPECT_TRUE(fs::exists(out + "/" + SceneFileName(0)));
  fs::remove_all(out);
}

// Runs RenderFolders, expects an InputError whose message names `file_part`
// and `field`, and that no output folder (nor a staging sibling) is left.
void ExpectInputErrorAndNoOutput(const Folders& in, const RenderOptions& o, const std::string& file_part,
                                 const std::string& field) {
  const std::string out = TempDir("bad_out");
  try {
    RenderFolders(in.take, in.estimate, o, out);
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_NE(e.where().file.find(file_part), std::string::npos) << e.what();
    EXPECT_EQ(e.where().field, field) << e.what();
  }
  EXPECT_FALSE(fs::exists(out));
  for (const auto& entry : fs::directory_iterator(fs::path(out).parent_path())) {
    EXPECT_EQ(entry.path().filename().string().find("." + fs::path(out).filename().string() + ".partial"),
              std::string::npos)
        << entry.path();
  }
}

TEST(Render, BadFrameViewOrEstimateIsAnInputErrorAndLeavesNoOutput) {
  const Take& take = TinyTake();
  MarkerTrack partial;  // the estimate of frames 0..9 only
  for (int i = 0; i < 10; ++i) {
    partial.frames.push_back(take.truth->frames[i]);
    partial.positions.push_back(take.truth->positions[i]);
  }
  const Folders in = WriteInputs("bad", partial);
  RenderOptions o;
  o.frames = {2, 50};  // the take has frames 0..49
  ExpectInputErrorAndNoOutput(in, o, "take.json", "frames");
  o.frames = {2, 11};  // 11 is not in the estimate
  ExpectInputErrorAndNoOutput(in, o, "markers.csv", "frame");
  o.frames = {2};
  o.views = {0, 4};  // the take has views 0..3
  ExpectInputErrorAndNoOutput(in, o, "take.json", "views");
  // A missing estimate file.
  o.views = {};
  fs::remove(in.estimate + "/markers.csv");
  try {
    RenderFolders(in.take, in.estimate, o, TempDir("bad_out"));
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_NE(e.where().file.find("markers.csv"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(TempDir("bad_out")));
  fs::remove_all(in.take);
  fs::remove_all(in.estimate);
}

TEST(Render, RefusesToReplaceAFolderThatIsNotARender) {
  const Take& take = TinyTake();
  const std::string out = TempDir("foreign_out");
  fs::create_directories(out);
  { std::ofstream(out + "/keep.txt") << "mine\n"; }
  RenderOptions o;
  o.frames = {1};
  o.views = {0};
  EXPECT_THROW(RenderTake(take, *take.truth, o, out), UsageError);
  EXPECT_TRUE(fs::exists(out + "/keep.txt"));
  EXPECT_FALSE(fs::exists(out + "/" + ViewFileName(1, 0)));
  // With force the render's files join the user's, which stay.
  o.force = true;
  RenderTake(take, *take.truth, o, out);
  EXPECT_TRUE(fs::exists(out + "/keep.txt"));
  EXPECT_TRUE(fs::exists(out + "/" + ViewFileName(1, 0)));
  o.force = false;
  // A previous render is replaced.
  fs::remove_all(out);
  RenderTake(take, *take.truth, o, out);
  o.frames = {3};
  RenderTake(take, *take.truth, o, out);
  EXPECT_TRUE(fs::exists(out + "/" + ViewFileName(3, 0)));
  EXPECT_FALSE(fs::exists(out + "/" + ViewFileName(1, 0)));
  fs::remove_all(out);
}

TEST(RenderOptions, RejectsEmptyRepeatedOrNegativeFramesAndViews) {
  RenderOptions o;
  std::string error;
  EXPECT_FALSE(o.IsValid(&error));
  o.frames = {1, 2};
  EXPECT_TRUE(o.IsValid(&error)) << error;
  o.frames = {1, 1};
  EXPECT_FALSE(o.IsValid(&error));
  o.frames = {-1};
  EXPECT_FALSE(o.IsValid(&error));
  o.frames = {1};
  o.views = {2, 2};
  EXPECT_FALSE(o.IsValid(&error));
  o.views = {0};
  o.scene_width = 4;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_THROW(RenderTake(TinyTake(), *TinyTake().truth, o, TempDir("never")), UsageError);
}

TEST(SkeletonBones, FormATreeOverTheNineteenMarkers) {
  // 18 bones over 19 markers, connected: every marker reaches the pelvis.
  std::vector<int> parent(kNumMarkers, -1);
  for (const auto& [a, b] : kSkeletonBones) {
    ASSERT_GE(a, 0);
    ASSERT_LT(b, kNumMarkers);
    EXPECT_EQ(parent[b], -1) << "marker " << b << " has two parents";
    parent[b] = a;
  }
  for (int m = 1; m < kNumMarkers; ++m) {
    int x = m, steps = 0;
    while (x != kPelvis && x >= 0 && steps++ < kNumMarkers) x = parent[x];
    EXPECT_EQ(x, kPelvis) << MarkerName(m);
  }
}

}  // namespace
}  // namespace swarmcap::viz
