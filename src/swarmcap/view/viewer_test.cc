#include "swarmcap/view/viewer.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "swarmcap/synth/synthesize.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"
#include "swarmcap/view/embedded.h"

namespace swarmcap::view {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string TempDir(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("swarmcap_view_test_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  return p.string();
}

std::string WriteText(const std::string& name, const std::string& text) {
  const std::string dir = TempDir(name);
  fs::create_directories(dir);
  const std::string path = dir + "/frames.csv";
  std::ofstream(path) << text;
  return path;
}

// 5 frames of the built-in walk, 4 views, with camera 0 given a strong lens
// distortion and its detections re-projected through it (no noise).
Take DistortedTake() {
  SynthOptions o;
  o.motion = "builtin:walk";
  o.frame_end = 5;
  Take take = Synthesize(o);
  Camera& c = take.rig.cameras[0];
  c.dist << -0.25, 0.08, 0.002, -0.003, 0.0;
  for (int f = 0; f < take.info.num_frames; ++f) {
    const Eigen::Matrix3Xd& m = take.truth->positions[f];
    Eigen::Matrix2Xd& px = take.detections.Mutable(f, 0);
    px.resize(2, m.cols());
    for (int k = 0; k < m.cols(); ++k) {
      Eigen::Vector2d p;
      EXPECT_TRUE(c.Project(m.col(k), &p));
      px.col(k) = p;
    }
  }
  return take;
}

Eigen::Vector3d At(const json& a, int i, double s) {
  return {a[i].get<double>() * s, a[i + 1].get<double>() * s, a[i + 2].get<double>() * s};
}

double DistanceToSegment(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d d = b - a;
  const double t = std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0);
  return (a + t * d - p).norm();
}

TEST(ReadFrameQualityCsv, ReadsColumnsByNameWithAndWithoutStatus) {
  const std::string with = WriteText(
      "with", "frame,fitness,evaluations,ms,support,reproj_px,status\n0,1.5,100,2.0,19,0.4,ok\n"
              "2,9.25,100,2.0,3,7.5,lost\r\n\n1,3.0,100,2.0,10,2.0,uncertain\n");
  const FrameQuality q = ReadFrameQualityCsv(with, 4);
  EXPECT_TRUE(q.has_fitness);
  EXPECT_TRUE(q.has_status);
  ASSERT_EQ(q.status.size(), 4u);
  EXPECT_EQ(q.status[0], "ok");
  EXPECT_EQ(q.status[1], "uncertain");
  EXPECT_EQ(q.status[2], "lost");
  EXPECT_EQ(q.status[3], "");  // no row
  EXPECT_DOUBLE_EQ(q.fitness[2], 9.25);
  EXPECT_TRUE(std::isnan(q.fitness[3]));

  const FrameQuality old = ReadFrameQualityCsv(WriteText("old", "frame,fitness,evaluations,ms\n0,1,2,3\n"), 1);
  EXPECT_TRUE(old.has_fitness);
  EXPECT_FALSE(old.has_status);
  EXPECT_DOUBLE_EQ(old.fitness[0], 1.0);
}

TEST(ReadFrameQualityCsv, BadFilesNameFileLineAndColumn) {
  struct Case {
    const char* text;
    const char* needle;
  } cases[] = {
      {"fitness,ms\n1,2\n", ":1: field 'frame'"},
      {"frame,fitness\n0,1\n7,1\n", ":3: field 'frame'"},
      {"frame,fitness\n0,1\n0,2\n", ":3: field 'frame'"},
      {"frame,fitness\n0,abc\n", ":2: field 'fitness'"},
      {"frame,fitness\n0\n", ":2:"},
      {"frame,frame\n0,0\n", ":1: field 'frame'"},
  };
  int i = 0;
  for (const Case& c : cases) {
    const std::string path = WriteText("bad" + std::to_string(i++), c.text);
    try {
      ReadFrameQualityCsv(path, 3);
      ADD_FAILURE() << "no error for " << c.text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(path + c.needle), std::string::npos) << e.what();
    }
  }
}

TEST(BuildViewerData, RaysPassThroughTheMarkersTheyDetectDistortionIncluded) {
  const Take take = DistortedTake();
  ViewerInput in;
  in.take = &take;
  const json d = BuildViewerData(in);
  const double s = d["scale_m"].get<double>();
  ASSERT_EQ(d["rays"].size(), 5u);
  const Camera& c = take.rig.cameras[0];
  double worst = 0.0, worst_pinhole = 0.0;
  for (int f = 0; f < 5; ++f) {
    const json& ends = d["rays"][f][0];
    const Eigen::Matrix3Xd& m = take.truth->positions[f];
    ASSERT_EQ(static_cast<int>(ends.size()), 3 * kNumMarkers);
    for (int k = 0; k < kNumMarkers; ++k) {
      // Detection k of view 0 is marker k's projection.
      worst = std::max(worst, DistanceToSegment(m.col(k), c.Center(), At(ends, 3 * k, s)));
      // The same pixel back-projected as if there were no distortion.
      const Eigen::Vector2d px = take.detections.At(f, 0).col(k);
      const Eigen::Vector3d dir =
          (c.R.transpose() * c.K.inverse() * Eigen::Vector3d(px.x(), px.y(), 1.0)).normalized();
      worst_pinhole = std::max(worst_pinhole, DistanceToSegment(m.col(k), c.Center(), c.Center() + 10.0 * dir));
    }
  }
  EXPECT_LT(worst, 0.5e-3);          // within 0.5 mm (rounding to 0.1 mm)
  EXPECT_GT(worst_pinhole, 20e-3);   // the distortion matters here
}

TEST(BuildViewerData, FrustumCornersProjectToTheImageCorners) {
  const Take take = DistortedTake();
  ViewerInput in;
  in.take = &take;
  const json d = BuildViewerData(in);
  const double s = d["scale_m"].get<double>();
  ASSERT_EQ(d["cameras"].size(), take.rig.cameras.size());
  for (size_t v = 0; v < take.rig.cameras.size(); ++v) {
    const Camera& c = take.rig.cameras[v];
    const json& cam = d["cameras"][v];
    EXPECT_EQ(cam["name"], c.name);
    EXPECT_LT((At(cam["centre"], 0, s) - c.Center()).norm(), 1e-4);
    const double corners[4][2] = {{0, 0}, {1.0 * c.width, 0}, {1.0 * c.width, 1.0 * c.height}, {0, 1.0 * c.height}};
    for (int i = 0; i < 4; ++i) {
      Eigen::Vector2d px;
      ASSERT_TRUE(c.Project(At(cam["corners"], 3 * i, s), &px));
      EXPECT_NEAR(px.x(), corners[i][0], 0.5) << "view " << v << " corner " << i;
      EXPECT_NEAR(px.y(), corners[i][1], 0.5) << "view " << v << " corner " << i;
    }
  }
}

TEST(BuildViewerData, MarkersStatusAndFitnessPerFrame) {
  const Take take = DistortedTake();
  MarkerTrack estimate;
  estimate.frames = {1, 3};
  estimate.positions = {take.truth->positions[1], take.truth->positions[3]};
  estimate.positions[1].col(kLHand).setConstant(std::numeric_limits<double>::quiet_NaN());
  FrameQuality q;
  q.has_fitness = q.has_status = true;
  q.fitness = {std::nan(""), 2.5, std::nan(""), 4.0, std::nan("")};
  q.status = {"", "ok", "", "lost", ""};
  ViewerInput in;
  in.take = &take;
  in.take_label = "the/take";
  in.estimate = &estimate;
  in.estimate_label = "the/estimate";
  in.quality = &q;
  const json d = BuildViewerData(in);
  EXPECT_EQ(d["format"], kViewerFormat);
  EXPECT_EQ(d["frames"], 5);
  EXPECT_EQ(d["take"], "the/take");
  EXPECT_EQ(d["bones"].size(), static_cast<size_t>(kNumBones));
  EXPECT_EQ(d["marker_names"][kRToe], "r_toe");
  const json& e = d["estimate_markers"];
  ASSERT_EQ(e.size(), 5u);
  EXPECT_TRUE(e[0].is_null());
  EXPECT_TRUE(e[2].is_null());
  ASSERT_EQ(e[1].size(), static_cast<size_t>(3 * kNumMarkers));
  const Eigen::Matrix3Xd& m1 = take.truth->positions[1];
  for (int k = 0; k < kNumMarkers; ++k) {
    for (int a = 0; a < 3; ++a) {
      EXPECT_EQ(e[1][3 * k + a].get<long long>(), std::llround(m1(a, k) / 1e-4));
    }
  }
  EXPECT_TRUE(e[3][3 * kLHand].is_null());
  EXPECT_FALSE(e[3][3 * kRHand].is_null());
  ASSERT_EQ(d["truth_markers"].size(), 5u);
  EXPECT_FALSE(d["truth_markers"][0].is_null());
  EXPECT_EQ(d["status"][3], "lost");
  EXPECT_TRUE(d["status"][0].is_null());
  EXPECT_DOUBLE_EQ(d["fitness"][1].get<double>(), 2.5);
  EXPECT_TRUE(d["fitness"][2].is_null());

  // Without an estimate or frames.csv: nulls, not empty arrays.
  ViewerInput bare;
  bare.take = &take;
  const json b = BuildViewerData(bare);
  EXPECT_TRUE(b["estimate_markers"].is_null());
  EXPECT_TRUE(b["status"].is_null());
  EXPECT_TRUE(b["fitness"].is_null());
}

// Assets with stand-ins for three.js: enough to check how the page is made.
PageAssets FakeAssets() {
  PageAssets a;
  a.page_html = embedded::kPageHtml;
  a.app_js = embedded::kAppJs;
  a.three_core_js = "export const REVISION = 'core';\n";
  a.three_module_js = "import { REVISION } from './three.core.js';\nexport * from \"./three.core.js\";\n";
  a.orbit_controls_js = "import { EventDispatcher } from 'three';\nexport class OrbitControls {}\n";
  a.three_version = "0.0.0";
  return a;
}

std::string Between(const std::string& text, const std::string& open, const std::string& close) {
  const size_t a = text.find(open);
  EXPECT_NE(a, std::string::npos) << open;
  const size_t b = text.find(close, a + open.size());
  EXPECT_NE(b, std::string::npos) << close;
  return text.substr(a + open.size(), b - a - open.size());
}

std::string DecodeDataUrl(const std::string& url) {
  const std::string prefix = "data:text/javascript;base64,";
  EXPECT_EQ(url.rfind(prefix, 0), 0u);
  static const std::string kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  unsigned bits = 0;
  int n = 0;
  for (char c : url.substr(prefix.size())) {
    if (c == '=') break;
    bits = (bits << 6) | static_cast<unsigned>(kAlphabet.find(c));
    n += 6;
    if (n >= 8) {
      n -= 8;
      out.push_back(static_cast<char>((bits >> n) & 0xff));
    }
  }
  return out;
}

TEST(MakeViewerPage, OnePageWithImportMapDataAndApp) {
  const Take take = DistortedTake();
  ViewerInput in;
  in.take = &take;
  in.take_label = "takes/</script><b>walk";  // must not end the data's <script> element
  const json data = BuildViewerData(in);
  const std::string page = MakeViewerPage(data, FakeAssets());
  EXPECT_NE(page.find(kPageGeneratorTag), std::string::npos);
  EXPECT_EQ(page.find("@DATA@"), std::string::npos);
  EXPECT_EQ(page.find("@IMPORTMAP@"), std::string::npos);
  EXPECT_EQ(page.find("@APP@"), std::string::npos);
  EXPECT_NE(page.find("<title>swarmcap view: takes/&lt;/script&gt;&lt;b&gt;walk</title>"), std::string::npos);
  // No network: nothing is fetched from an address.
  for (const char* scheme : {"http:", "https:", "//cdn", "src=\""}) EXPECT_EQ(page.find(scheme), std::string::npos) << scheme;

  const json imports = json::parse(Between(page, "<script type=\"importmap\">", "</script>"))["imports"];
  EXPECT_EQ(DecodeDataUrl(imports["three/core"]), "export const REVISION = 'core';\n");
  EXPECT_EQ(DecodeDataUrl(imports["three"]),
            "import { REVISION } from 'three/core';\nexport * from \"three/core\";\n");
  EXPECT_EQ(DecodeDataUrl(imports["three/addons/controls/OrbitControls.js"]),
            "import { EventDispatcher } from 'three';\nexport class OrbitControls {}\n");

  json back = json::parse(Between(page, "<script type=\"application/json\" id=\"swarmcap-data\">", "</script>"));
  EXPECT_EQ(back["three_version"], "0.0.0");
  back.erase("three_version");
  EXPECT_EQ(back, data);
  EXPECT_NE(Between(page, "<script type=\"module\">", "</script>").find("import * as THREE from 'three'"),
            std::string::npos);
}

TEST(WriteViewerFolder, WritesOnlyIntoNewEmptyOrOwnFolders) {
  const std::string page = MakeViewerPage(json{{"take", "t"}}, FakeAssets());
  const std::string fresh = TempDir("fresh") + "/a/b";
  WriteViewerFolder(fresh, page);
  EXPECT_TRUE(IsViewerPage(fresh + "/index.html"));
  WriteViewerFolder(fresh, page);  // ours: replaced

  const std::string empty = TempDir("empty");
  fs::create_directories(empty);
  WriteViewerFolder(empty, page);
  EXPECT_EQ(ReadFileToString(empty + "/index.html"), page);

  const std::string foreign = TempDir("foreign");
  fs::create_directories(foreign);
  std::ofstream(foreign + "/index.html") << "<html>mine</html>";
  EXPECT_THROW(WriteViewerFolder(foreign, page), UsageError);
  EXPECT_EQ(ReadFileToString(foreign + "/index.html"), "<html>mine</html>");

  const std::string other = TempDir("other");
  fs::create_directories(other);
  std::ofstream(other + "/notes.txt") << "x";
  EXPECT_THROW(WriteViewerFolder(other, page), UsageError);
  EXPECT_FALSE(fs::exists(other + "/index.html"));
  // --force: index.html is written, the user's file stays.
  WriteViewerFolder(other, page, OutputRule{"view", true});
  EXPECT_TRUE(IsViewerPage(other + "/index.html"));
  EXPECT_EQ(ReadFileToString(other + "/notes.txt"), "x");
}

}  // namespace
}  // namespace swarmcap::view
