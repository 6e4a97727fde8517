// `swarmcap label` run as a user runs it: a C3D's points labelled with a
// subject calibrated from it, the outputs other tools read, points.csv
// input, errors and the output rule.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "swarmcap/io/c3d.h"
#include "swarmcap/subject/point_files.h"
#include "swarmcap/subject/subject.h"
#include "tests/cli_testing.h"
#include "tests/recording_fixture.h"
#include "tests/testing.h"

namespace swarmcap {
namespace {

namespace fs = std::filesystem;
using testing::FreshTempPath;
using testing::RunCli;

// A recording of frames 101..220 moving every joint, two unlabelled ghosts
// that wander 20-40 cm from the body, and a gap in LKNE.
std::string WriteRecording(const std::string& dir) {
  const Subject subject = SubjectFromMarkerSet(BuiltinMarkerSet("plug-in-gait"), "builtin");
  const int n = static_cast<int>(subject.markers.size());
  const int lkne = subject.FindMarker("LKNE");
  testing::TestRecording r;
  r.extra_labels = {"*1", "*2"};
  r.extra_mm = [n](int f, int e) {
    const int m = n + e;
    return Eigen::Vector3d(400.0 * std::cos(0.03 * f + m), 900.0 + 300.0 * e, 350.0 * std::sin(0.02 * f + m));
  };
  r.missing = [lkne](int f, int m) { return m == lkne && f >= 50 && f < 70; };
  return testing::WriteTestRecording(dir, r);
}

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

long DataRows(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  long n = -1;  // the header
  while (std::getline(in, line)) n += !line.empty();
  return n;
}

TEST(LabelCliTest, LabelsAC3dAndWritesWhatOtherToolsRead) {
  const std::string dir = FreshTempPath("label_cli_", "c3d");
  const std::string c3d = WriteRecording(dir);
  ASSERT_EQ(RunCli("subject --c3d " + c3d + " --frames 101:201 --out " + dir + "/subject --quiet").code, 0);
  const std::string out = dir + "/labelled";
  const auto r = RunCli("label --c3d " + c3d + " --subject " + dir + "/subject --out " + out);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("F1"), std::string::npos) << r.out;
  const nlohmann::json s = ReadJson(out + "/summary.json");
  EXPECT_GT(s["score"]["f1"].get<double>(), 0.999) << s.dump(2);
  // labels.csv: a row for every point of points.csv (the C3D's points as rows).
  const long rows = DataRows(out + "/points.csv");
  EXPECT_EQ(rows, 120L * 41 - 20);  // 39 markers + 2 ghosts, the 20-frame gap
  EXPECT_EQ(DataRows(out + "/labels.csv"), rows);
  EXPECT_EQ(DataRows(out + "/point_labels.csv"), rows);
  // markers.c3d: the subject's labels, frames as the input's.
  const C3dData labelled = ReadC3d(out + "/markers.c3d");
  EXPECT_EQ(labelled.num_points, 39);
  EXPECT_EQ(labelled.num_frames, 120);
  EXPECT_NE(std::find(labelled.labels.begin(), labelled.labels.end(), "LFHD"), labelled.labels.end());
  EXPECT_NE(DataRows(out + "/markers.csv"), 0);
  // The written take's points.csv, scored by its point_labels.csv beside it:
  // the same labelling.
  const auto again = RunCli("label --points " + out + "/points.csv --subject " + dir + "/subject --out " + dir +
                            "/from_points --quiet");
  ASSERT_EQ(again.code, 0) << again.out;
  EXPECT_NEAR(ReadJson(dir + "/from_points/summary.json")["score"]["f1"].get<double>(),
              s["score"]["f1"].get<double>(), 1e-9);
  // The same points in a Z-up world (a take of synth --markers in a Z-up
  // rig): take.json's placement.rig_up_axis beside points.csv says so.
  const std::string zup = dir + "/zup_take";
  fs::create_directories(zup);
  {
    std::ifstream in(out + "/points.csv");
    std::ofstream o(zup + "/points.csv");
    std::string line;
    std::getline(in, line);
    o << line << "\n";
    while (std::getline(in, line)) {
      if (line.empty()) continue;
      std::stringstream ss(line);
      std::string f, x, y, z;
      std::getline(ss, f, ',');
      std::getline(ss, x, ',');
      std::getline(ss, y, ',');
      std::getline(ss, z, ',');
      o << f << "," << x << "," << -std::stod(z) << "," << y << "\n";  // (x, y, z) -> (x, -z, y): up is +z
    }
  }
  fs::copy_file(out + "/point_labels.csv", zup + "/point_labels.csv");
  std::ofstream(zup + "/take.json") << R"({"placement": {"rig_up_axis": "+z"}})";
  const auto zr = RunCli("label --points " + zup + "/points.csv --subject " + dir + "/subject --out " + dir +
                         "/from_zup --quiet");
  ASSERT_EQ(zr.code, 0) << zr.out;
  EXPECT_NE(zr.out.find("up axis is +z"), std::string::npos) << zr.out;
  EXPECT_NEAR(ReadJson(dir + "/from_zup/summary.json")["score"]["f1"].get<double>(), s["score"]["f1"].get<double>(),
              1e-3);
  // frames.csv: a row per frame, each tracked here.
  EXPECT_EQ(DataRows(dir + "/from_zup/frames.csv"), 120);
  EXPECT_EQ(ReadJson(dir + "/from_zup/summary.json")["quality"]["counts"]["tracked"].get<int>(), 120);
  // The wrong up axis: every frame is flagged and the terminal says so.
  const auto wrong = RunCli("label --points " + zup + "/points.csv --up +y --subject " + dir + "/subject --out " +
                            dir + "/wrong_up --quiet");
  ASSERT_EQ(wrong.code, 0) << wrong.out;
  EXPECT_NE(wrong.out.find("frames not labelled with confidence"), std::string::npos) << wrong.out;
  const nlohmann::json w = ReadJson(dir + "/wrong_up/summary.json");
  EXPECT_GT(w["quality"]["counts"]["uncertain"].get<int>() + w["quality"]["counts"]["lost"].get<int>(), 60)
      << w.dump(2);
  // With drop-outs, ghosts and noise added: still labelled.
  const auto noisy = RunCli("label --c3d " + c3d + " --subject " + dir +
                            "/subject --detection-rate 0.9 --false-positives 20 --noise-mm 5 --out " + dir +
                            "/noisy --quiet");
  ASSERT_EQ(noisy.code, 0) << noisy.out;
  EXPECT_GT(ReadJson(dir + "/noisy/summary.json")["score"]["f1"].get<double>(), 0.97);
  // Into a folder of the user's: refused, nothing written.
  const std::string mine = dir + "/mine";
  fs::create_directories(mine);
  std::ofstream(mine + "/notes.txt") << "keep";
  const auto refused = RunCli("label --c3d " + c3d + " --subject " + dir + "/subject --out " + mine);
  EXPECT_EQ(refused.code, 2) << refused.out;
  EXPECT_FALSE(fs::exists(mine + "/labels.csv"));
  fs::remove_all(dir);
}

// swarmcap eval --labels scores a labels.csv as label scores itself, per
// marker too; --take finds the true labels by the rows; broken files exit 3
// naming the file, line and field.
TEST(LabelCliTest, EvalScoresLabelsAsLabelDoes) {
  const std::string dir = FreshTempPath("label_cli_", "eval");
  const std::string c3d = WriteRecording(dir);
  ASSERT_EQ(RunCli("subject --c3d " + c3d + " --frames 101:201 --out " + dir + "/subject --quiet").code, 0);
  const std::string out = dir + "/noisy";
  ASSERT_EQ(RunCli("label --c3d " + c3d + " --subject " + dir +
                   "/subject --detection-rate 0.9 --false-positives 40 --noise-mm 12 --out " + out + " --quiet")
                .code,
            0);
  const nlohmann::json s = ReadJson(out + "/summary.json")["score"];
  ASSERT_LT(s["f1"].get<double>(), 1.0);  // something to count
  const auto r = RunCli("eval --labels " + out + "/labels.csv --true-labels " + out + "/point_labels.csv --json");
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json e = nlohmann::json::parse(r.out)["labels"];
  for (const char* k : {"precision", "recall", "f1"}) EXPECT_EQ(e[k].get<double>(), s[k].get<double>()) << k;
  for (const char* k : {"true_positives", "false_positives", "false_negatives"}) {
    EXPECT_EQ(e[k].get<long>(), s[k].get<long>()) << k;
  }
  EXPECT_EQ(e["per_marker"], s["per_marker"]);
  long tp = 0;
  for (const auto& [name, m] : e["per_marker"].items()) tp += m["true_positives"].get<long>();
  EXPECT_EQ(tp, e["true_positives"].get<long>());
  EXPECT_EQ(e["observations"].get<long>(), DataRows(out + "/points.csv"));
  // The label folder as a take: points.csv's rows, point_labels.csv by default.
  const auto t = RunCli("eval --take " + out + " --labels " + out + "/labels.csv");
  ASSERT_EQ(t.code, 0) << t.out;
  char f1[32];
  std::snprintf(f1, sizeof f1, "F1 %.4f", s["f1"].get<double>());
  EXPECT_NE(t.out.find(f1), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("worst markers"), std::string::npos) << t.out;
  // A take with detections of another count: the rows say which file.
  std::ofstream(out + "/detections.csv") << "frame,view,u,v\n0,0,1,2\n0,1,3,4\n";
  std::ofstream(out + "/detection_labels.csv") << "row,marker\n1,LFHD\n0,\n";
  std::ofstream(dir + "/two.csv") << "row,marker\n0,LFHD\n1,LFHD\n";
  const auto d = RunCli("eval --take " + out + " --labels " + dir + "/two.csv --json");
  ASSERT_EQ(d.code, 0) << d.out;
  const nlohmann::json dj = nlohmann::json::parse(d.out)["labels"];
  EXPECT_EQ(dj["true_positives"].get<long>(), 1);
  EXPECT_EQ(dj["false_positives"].get<long>(), 1);
  EXPECT_EQ(dj["precision"].get<double>(), 0.5);
  EXPECT_EQ(dj["recall"].get<double>(), 1.0);
  // --labels-of points: two rows do not cover points.csv.
  auto bad = RunCli("eval --take " + out + " --labels-of points --labels " + dir + "/two.csv");
  EXPECT_EQ(bad.code, 3) << bad.out;
  EXPECT_NE(bad.out.find("two.csv: field 'row'"), std::string::npos) << bad.out;
  // Broken label files: exit 3, file:line: field.
  std::ofstream(dir + "/dup.csv") << "row,marker\n0,LFHD\n0,LFHD\n";
  bad = RunCli("eval --labels " + dir + "/dup.csv --true-labels " + out + "/detection_labels.csv");
  EXPECT_EQ(bad.code, 3) << bad.out;
  EXPECT_NE(bad.out.find("dup.csv:3: field 'row': row 0 is labelled twice"), std::string::npos) << bad.out;
  std::ofstream(dir + "/far.csv") << "row,marker\n0,LFHD\n7,LFHD\n";
  bad = RunCli("eval --labels " + dir + "/far.csv --true-labels " + out + "/detection_labels.csv");
  EXPECT_EQ(bad.code, 3) << bad.out;
  EXPECT_NE(bad.out.find("far.csv:3: field 'row': row 7 is outside"), std::string::npos) << bad.out;
  std::ofstream(dir + "/cols.csv") << "row,marker,score\n0,LFHD,1\n";
  bad = RunCli("eval --labels " + dir + "/cols.csv --true-labels " + out + "/detection_labels.csv");
  EXPECT_EQ(bad.code, 3) << bad.out;
  EXPECT_NE(bad.out.find("cols.csv:1: field 'header'"), std::string::npos) << bad.out;
  // Usage: nothing to score, labels without truth, --labels-of without a take.
  EXPECT_EQ(RunCli("eval --json").code, 2);
  EXPECT_EQ(RunCli("eval --labels " + dir + "/two.csv").code, 2);
  EXPECT_EQ(RunCli("eval --labels " + dir + "/two.csv --true-labels " + dir + "/two.csv --labels-of points").code, 2);
  EXPECT_EQ(RunCli("eval --take " + out + " --labels " + dir + "/two.csv --labels-of pixels").code, 2);
  fs::remove_all(dir);
}

TEST(LabelCliTest, UsageAndInputErrors) {
  const std::string dir = FreshTempPath("label_cli_", "err");
  const std::string c3d = WriteRecording(dir);
  ASSERT_EQ(RunCli("subject --c3d " + c3d + " --out " + dir + "/subject --quiet").code, 0);
  const std::string subj = " --subject " + dir + "/subject";
  EXPECT_EQ(RunCli("label" + subj + " --out " + dir + "/o1").code, 2);  // no input
  EXPECT_EQ(RunCli("label --c3d " + c3d + " --points x.csv" + subj + " --out " + dir + "/o2").code, 2);
  EXPECT_EQ(RunCli("label --c3d " + c3d + subj + " --noise-mm -1 --out " + dir + "/o3").code, 2);
  EXPECT_EQ(RunCli("label --c3d " + c3d + subj + " --frames 1:5 --out " + dir + "/o4").code, 2);
  EXPECT_EQ(RunCli("label --c3d " + c3d + subj + " --up +w --out " + dir + "/o5").code, 2);
  // A bad points.csv: exit 3 naming the file, line and field; nothing written.
  std::ofstream(dir + "/points.csv") << "frame,x,y,z\n0,0.1,0.2,0.3\n0,0.1,oops,0.3\n";
  auto r = RunCli("label --points " + dir + "/points.csv" + subj + " --out " + dir + "/o6");
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("points.csv:3"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("'y'"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir + "/o6"));
  // A point_labels.csv that misses a row: exit 3.
  // A frame number past a take's frames: refused before anything grows to it.
  std::ofstream(dir + "/points.csv") << "frame,x,y,z\n0,0.1,0.2,0.3\n99999999,0.1,0.2,0.3\n";
  r = RunCli("label --points " + dir + "/points.csv" + subj + " --out " + dir + "/o8");
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("points.csv:3: field 'frame'"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir + "/o8"));
  std::ofstream(dir + "/points.csv") << "frame,x,y,z\n0,0.1,0.2,0.3\n0,0.1,0.2,0.4\n";
  std::ofstream(dir + "/point_labels.csv") << "row,marker\n0,LFHD\n";
  r = RunCli("label --points " + dir + "/points.csv" + subj + " --out " + dir + "/o7");
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("point_labels.csv"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir + "/o7"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace swarmcap
