// `swarmcap fit --subject` and `swarmcap track --subject` run as a user runs
// them: a small recording, its subject, a take of its markers, the floor
// and the tracking, and labels.csv against the take's true labels.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "swarmcap/io/c3d.h"
#include "swarmcap/subject/subject.h"
#include "tests/cli_testing.h"
#include "tests/recording_fixture.h"
#include "tests/testing.h"

namespace swarmcap {
namespace {

namespace fs = std::filesystem;
using testing::FreshTempPath;
using testing::RunCli;

// A recording of frames 1..160: standing, then swaying and swinging the
// limbs a little; one marker has a gap.
std::string WriteRecording(const std::string& dir) {
  testing::TestRecording r;
  r.first_frame = 1;
  r.num_frames = 160;
  r.amplitude = 0.25;
  r.rate = 0.03;
  r.period = 3;
  r.lean = 0.3;
  r.missing = [](int f, int m) { return m == 5 && f >= 120 && f < 130; };
  return testing::WriteTestRecording(dir, r);
}

std::vector<std::string> ReadLines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// Whether some row of a markers.csv names `marker`.
bool NamesMarker(const std::vector<std::string>& lines, const std::string& marker) {
  for (const std::string& l : lines) {
    if (l.find("," + marker + ",") != std::string::npos) return true;
  }
  return false;
}

// row -> marker of a `row,marker` file (header skipped).
std::map<int, std::string> ReadRowLabels(const std::string& path) {
  std::map<int, std::string> out;
  const std::vector<std::string> lines = ReadLines(path);
  for (size_t i = 1; i < lines.size(); ++i) {
    const size_t comma = lines[i].find(',');
    out[std::stoi(lines[i].substr(0, comma))] = lines[i].substr(comma + 1);
  }
  return out;
}

// Labelling F1 of `estimated` against `truth` (both row -> marker).
double F1(const std::map<int, std::string>& estimated, const std::map<int, std::string>& truth) {
  long tp = 0, fp = 0, fn = 0;
  for (const auto& [row, t] : truth) {
    const std::string e = estimated.count(row) ? estimated.at(row) : "";
    if (!e.empty() && e == t) ++tp;
    if (!e.empty() && e != t) ++fp;
    if (!t.empty() && e != t) ++fn;
  }
  return tp == 0 ? 0.0 : 2.0 * tp / (2.0 * tp + fp + fn);
}

class SubjectTrackCliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = FreshTempPath("subject_track_cli_", "suite");
    const std::string c3d = WriteRecording(dir_);
    ASSERT_EQ(RunCli("subject --c3d " + c3d + " --frames 1:101 --quiet --out " + dir_ + "/subject").code, 0);
    const auto r = RunCli("synth --markers " + c3d + " --frames 101:131 --seed 2 --out " + dir_ + "/take");
    ASSERT_EQ(r.code, 0) << r.out;
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static std::string dir_;
};
std::string SubjectTrackCliTest::dir_;

TEST_F(SubjectTrackCliTest, FitIsTheSubjectsFloor) {
  const std::string out = dir_ + "/fit";
  const auto r = RunCli("fit --take " + dir_ + "/take --subject " + dir_ + "/subject --json --out " + out, false);
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["frames"].get<int>(), 30);
  EXPECT_EQ(j["markers"].get<int>(), 39);
  EXPECT_LT(j["mean_mm"].get<double>(), 2.0);  // the subject was calibrated from the same motion
  EXPECT_GT(j["mean_mm"].get<double>(), 0.0);
  // markers.csv is named by the subject's labels.
  const std::vector<std::string> markers = ReadLines(out + "/markers.csv");
  ASSERT_GT(markers.size(), 1u);
  EXPECT_EQ(markers[0], "frame,marker,x,y,z");
  EXPECT_TRUE(NamesMarker(markers, "LFHD"));
  EXPECT_TRUE(NamesMarker(markers, "LTOE"));
  EXPECT_FALSE(NamesMarker(markers, "l_knee"));
  const nlohmann::json summary = nlohmann::json::parse(std::ifstream(out + "/summary.json"));
  EXPECT_EQ(summary["subject"]["markers_in_take"].get<int>(), 39);
  // The labelling floor: every detection labelled by the fit's projections,
  // scored against the take's true labels (in summary.json and --json).
  const std::map<int, std::string> truth = ReadRowLabels(dir_ + "/take/detection_labels.csv");
  const std::map<int, std::string> floor = ReadRowLabels(out + "/labels.csv");
  ASSERT_EQ(floor.size(), truth.size());
  const double f1 = F1(floor, truth);
  EXPECT_GT(f1, 0.97);
  EXPECT_NEAR(summary["label_floor"]["f1"].get<double>(), f1, 1e-9);
  EXPECT_NEAR(j["label_floor"]["f1"].get<double>(), f1, 1e-9);
  EXPECT_EQ(summary["labels"]["match_px"].get<double>(), 12.0);
  // joints.csv: the model's 14 joint centres of every frame, in the world of
  // markers.csv: the hip-knee distance is the subject's femur and LKNE, which
  // rides the femur, keeps its calibrated distance from the hip.
  const nlohmann::json subject = nlohmann::json::parse(std::ifstream(dir_ + "/subject/subject.json"));
  double femur = -1.0, lkne_offset = -1.0;
  for (const nlohmann::json& b : subject["bones"]) {
    if (b["joint"] == "l_knee") femur = b["length_m"].get<double>();
  }
  for (const nlohmann::json& m : subject["markers"]) {
    if (m["label"] == "LKNE") {
      ASSERT_EQ(m["segment"], "l_hip");
      lkne_offset = Eigen::Vector3d(m["offset"][0].get<double>(), m["offset"][1].get<double>(),
                                    m["offset"][2].get<double>()).norm();
    }
  }
  ASSERT_GT(femur, 0.0);
  ASSERT_GT(lkne_offset, 0.0);
  const std::vector<std::string> joints = ReadLines(out + "/joints.csv");
  ASSERT_EQ(joints.size(), 1u + 30u * 14u);
  EXPECT_EQ(joints[0], "frame,marker,x,y,z");
  std::map<std::pair<int, std::string>, Eigen::Vector3d> at;  // (frame, name) -> position
  for (const std::vector<std::string>* file : {&joints, &markers}) {
    for (size_t i = 1; i < file->size(); ++i) {
      std::stringstream row((*file)[i]);
      std::string frame, name, x, y, z;
      std::getline(row, frame, ',');
      std::getline(row, name, ',');
      std::getline(row, x, ',');
      std::getline(row, y, ',');
      std::getline(row, z, ',');
      at[{std::stoi(frame), name}] = Eigen::Vector3d(std::stod(x), std::stod(y), std::stod(z));
    }
  }
  for (int f = 0; f < 30; f += 7) {
    ASSERT_TRUE(at.count({f, "l_hip"}) && at.count({f, "l_knee"}) && at.count({f, "LKNE"})) << f;
    EXPECT_NEAR((at[{f, "l_knee"}] - at[{f, "l_hip"}]).norm(), femur, 1e-6) << f;
    EXPECT_NEAR((at[{f, "LKNE"}] - at[{f, "l_hip"}]).norm(), lkne_offset, 1e-6) << f;
  }
  EXPECT_EQ(summary["joints"]["file"], "joints.csv");
  EXPECT_EQ(RunCli("fit --take " + dir_ + "/take --subject " + dir_ + "/subject --match-px 0 --out " + dir_ + "/e0")
                .code,
            2);
  EXPECT_FALSE(fs::exists(dir_ + "/e0"));
}

TEST_F(SubjectTrackCliTest, TracksFromTruthAndFromTheSubjectsLabelling) {
  const std::map<int, std::string> truth = ReadRowLabels(dir_ + "/take/detection_labels.csv");
  ASSERT_FALSE(truth.empty());
  for (const char* init : {"truth", "auto"}) {
    const std::string out = dir_ + "/track_" + init;
    const auto r = RunCli("track --take " + dir_ + "/take --subject " + dir_ + "/subject --init " + init +
                              " --quiet --json --out " + out,
                          false);
    ASSERT_EQ(r.code, 0) << init << ": " << r.out;
    const nlohmann::json j = nlohmann::json::parse(r.out);
    EXPECT_LT(j["eval"]["mean_mm"].get<double>(), 12.0) << init;
    EXPECT_GT(j["eval"]["mmta_pct"].get<double>(), 99.0) << init;
    EXPECT_EQ(j["eval"]["markers"].get<int>(), 39);
    EXPECT_EQ(j["subject"]["markers"].get<int>(), 39);
    if (std::string(init) == "auto") {
      EXPECT_EQ(j["init"]["method"], "subject-labelling");
    }
    // The labeller's poses first (the default): kept without a search where
    // trusted, which on this clean take is most frames; the point prior off.
    EXPECT_EQ(j["proposals"]["mode"], "first");
    EXPECT_GT(j["proposals"]["triangulated_points_per_frame"].get<double>(), 30.0);
    const int frames = j["frames"].get<int>();
    EXPECT_GT(j["proposals"]["frames_not_searched"].get<int>(), frames / 2);
    EXPECT_GE(j["proposals"]["frames_won"].get<int>(), j["proposals"]["frames_not_searched"].get<int>());
    EXPECT_LE(j["proposals"]["frames_won"].get<int>(), frames);
    EXPECT_GE(j["proposals"]["labeller_ms_per_frame"].get<double>(), 0.0);
    EXPECT_EQ(j["motion_model"]["point_prior_weight"].get<double>(), 0.0);
    // labels.csv: every detection row once, in order, labelled like the truth.
    const std::vector<std::string> lines = ReadLines(out + "/labels.csv");
    ASSERT_EQ(lines.size(), truth.size() + 1);
    EXPECT_EQ(lines[0], "row,marker");
    const std::map<int, std::string> labels = ReadRowLabels(out + "/labels.csv");
    EXPECT_EQ(labels.size(), truth.size());
    // Clean detections: the labelled points' labels go to their detections.
    EXPECT_TRUE(j["labels"]["from_labelled_points"].get<bool>()) << init;
    EXPECT_GT(F1(labels, truth), 0.995) << init;
    EXPECT_TRUE(NamesMarker(ReadLines(out + "/markers.csv"), "LFHD"));
    EXPECT_TRUE(fs::exists(out + "/motion.bvh"));
    // joints.csv: the 14 joint centres of every tracked frame.
    EXPECT_EQ(ReadLines(out + "/joints.csv").size(), 1u + 30u * 14u);
    // `swarmcap eval` reads the subject's labels and gives track's own figures.
    const auto e = RunCli("eval --take " + dir_ + "/take --estimate " + out + "/markers.csv --json", false);
    ASSERT_EQ(e.code, 0) << e.out;
    const nlohmann::json ej = nlohmann::json::parse(e.out);
    EXPECT_NEAR(ej["mean_mm"].get<double>(), j["eval"]["mean_mm"].get<double>(), 1e-6);
    EXPECT_EQ(ej["markers"].get<int>(), 39);
    EXPECT_TRUE(ej["ignored_markers"].empty());
    // joints.csv against the fit's: the 14 joints; a truth of fewer joints
    // leaves the others out and says so.
    if (fs::exists(dir_ + "/fit/joints.csv")) {
      const auto jf = RunCli("eval --truth " + dir_ + "/fit/joints.csv --estimate " + out + "/joints.csv", false);
      ASSERT_EQ(jf.code, 0) << jf.out;
      EXPECT_NE(jf.out.find("14 markers"), std::string::npos) << jf.out;
      // An estimate of other markers than the truth's: a bad file, exit 3.
      const auto other = RunCli("eval --truth " + dir_ + "/fit/joints.csv --estimate " + out + "/markers.csv");
      EXPECT_EQ(other.code, 3) << other.out;
      EXPECT_NE(other.out.find("names none of the 14 markers"), std::string::npos) << other.out;
    }
    // markers.c3d: the tracked markers, labelled, in millimetres; LFHD of
    // the first tracked frame as markers.csv has it.
    const C3dData c3d = ReadC3d(out + "/markers.c3d");
    EXPECT_EQ(c3d.num_frames, 30);
    EXPECT_EQ(c3d.num_points, 39);
    EXPECT_EQ(c3d.units, "mm");
    EXPECT_EQ(c3d.first_frame, 1);  // take frame 0 (C3D frame = take frame + 1)
    const auto lfhd = std::find(c3d.labels.begin(), c3d.labels.end(), "LFHD");
    ASSERT_NE(lfhd, c3d.labels.end());
    for (const std::string& l : ReadLines(out + "/markers.csv")) {
      if (l.rfind("0,LFHD,", 0) != 0) continue;
      std::stringstream ss(l.substr(7));
      double x = 0;
      char comma = 0;
      ss >> x >> comma;
      EXPECT_NEAR(c3d.xyz[3 * c3d.Index(0, static_cast<int>(lfhd - c3d.labels.begin()))], 1000.0 * x, 1e-2);
    }
    EXPECT_FALSE(c3d.Missing(0, static_cast<int>(lfhd - c3d.labels.begin())));
  }
  // No refinement passes: the projections' labels alone (not better here).
  const std::string plain = dir_ + "/track_plain";
  ASSERT_EQ(RunCli("track --take " + dir_ + "/take --subject " + dir_ + "/subject --init truth --label-passes 0 "
                   "--quiet --out " + plain)
                .code,
            0);
  EXPECT_GT(F1(ReadRowLabels(plain + "/labels.csv"), truth), 0.97);
  EXPECT_EQ(RunCli("track --take " + dir_ + "/take --label-passes 1 --quiet --out " + dir_ + "/e7").code, 2);
  EXPECT_EQ(RunCli("track --take " + dir_ + "/take --subject " + dir_ + "/subject --label-passes 11 --quiet --out " +
                   dir_ + "/e8")
                .code,
            2);
  EXPECT_FALSE(fs::exists(dir_ + "/e8"));
}

// Labelling F1 of an estimate's labels.csv by `swarmcap eval` against the
// take's true labels of `rows` (detections or points).
double EvalF1(const std::string& take, const std::string& labels, const std::string& rows) {
  const auto r = RunCli("eval --take " + take + " --labels " + labels + " --labels-of " + rows + " --json", false);
  EXPECT_EQ(r.code, 0) << r.out;
  if (r.code != 0) return 0.0;
  return nlohmann::json::parse(r.out)["labels"]["f1"].get<double>();
}

long DataRows(const std::string& path) { return static_cast<long>(ReadLines(path).size()) - 1; }

TEST_F(SubjectTrackCliTest, TracksFromThe3dPoints) {
  // Clean points (the recorded markers), and with DR 0.9 and FP 20 %
  // applied to the points too (missing points and ghosts). (With 10 mm of
  // noise on top the tracker is not yet reliable: docs/FORMATS.md.)
  const std::string noisy = dir_ + "/take_noisy";
  const auto s = RunCli("synth --markers " + dir_ + "/trial.c3d --frames 101:131 --seed 3 --detection-rate 0.9 "
                        "--false-positives 20 --perturb-points --out " + noisy);
  ASSERT_EQ(s.code, 0) << s.out;
  // The labeller (the default, which starts itself: --init auto) and the
  // swarm (--init truth and auto).
  const std::vector<std::pair<std::string, std::string>> runs = {
      {"labeller", "auto"}, {"swarm", "truth"}, {"swarm", "auto"}};
  for (const std::string& take : {dir_ + "/take", noisy}) {
    const bool clean = take == dir_ + "/take";
    for (const auto& [solver, init] : runs) {
      const std::string out = take + "_points_" + solver + "_" + init;
      const std::string flags = solver == "labeller" ? "" : " --points-solver swarm --init " + init;
      const auto r = RunCli("track --take " + take + " --subject " + dir_ + "/subject --input points" + flags +
                                " --quiet --json --out " + out,
                            false);
      ASSERT_EQ(r.code, 0) << take << " " << solver << " " << init << ": " << r.out;
      const nlohmann::json j = nlohmann::json::parse(r.out);
      EXPECT_EQ(j["input"], "points");
      EXPECT_EQ(j["points_solver"]["name"], solver);
      EXPECT_EQ(j["likelihood_points"]["kernel_scale_m"].get<double>(), 0.01);
      EXPECT_LT(j["eval"]["mean_mm"].get<double>(), clean ? 6.0 : 12.0) << take << " " << solver << " " << init;
      // (The swarm on ghosts and missing points loses a hand now and then:
      // docs/FORMATS.md, known limit.)
      EXPECT_GT(j["eval"]["mmta_pct"].get<double>(), clean || solver == "labeller" ? 99.0 : 95.0)
          << take << " " << solver << " " << init;
      if (solver == "labeller") {
        EXPECT_EQ(j["algorithm"], "point-labeller");
        EXPECT_EQ(j["init"]["method"], "point-labeller-start");
        EXPECT_GE(j["points_solver"]["starts"].get<int>(), 1);
        // No noise on these points (the labeller's estimate is under 1 mm):
        // the automatic trajectory filter stays off.
        EXPECT_LT(j["points_solver"]["noise_estimate_mm"].get<double>(), 1.0);
        EXPECT_EQ(j["points_solver"]["filter_hz"].get<double>(), 0.0);
      } else if (init == "auto") {
        EXPECT_EQ(j["init"]["method"], "subject-labelling");
        EXPECT_GT(j["init"]["subject_labelling"]["points"].get<int>(), 30);
      }
      EXPECT_EQ(j["quality"]["counts"]["lost"].get<int>(), 0);
      EXPECT_GT(j["quality"]["support"]["median"].get<double>(), clean ? 0.99 : 0.85);
      // labels.csv numbers points.csv's rows, every one once, in order.
      const std::vector<std::string> lines = ReadLines(out + "/labels.csv");
      ASSERT_EQ(static_cast<long>(lines.size()) - 1, DataRows(take + "/points.csv"));
      EXPECT_EQ(lines[0], "row,marker");
      for (size_t i = 1; i < lines.size(); ++i) ASSERT_EQ(lines[i].substr(0, lines[i].find(',')), std::to_string(i - 1));
      EXPECT_EQ(j["labels"]["points"].get<long>(), DataRows(take + "/points.csv"));
      const double f1 = EvalF1(take, out + "/labels.csv", "points");
      EXPECT_GT(f1, clean ? 0.995 : 0.97) << take << " " << solver << " " << init;
      // The same by this test's own count against point_labels.csv.
      EXPECT_NEAR(F1(ReadRowLabels(out + "/labels.csv"), ReadRowLabels(take + "/point_labels.csv")), f1, 1e-9);
      EXPECT_TRUE(NamesMarker(ReadLines(out + "/markers.csv"), "LFHD"));
      EXPECT_TRUE(fs::exists(out + "/motion.bvh"));
    }
  }
  // With 10 mm of noise on the points the filter turns on (6 Hz) and the
  // labelled trajectories, low-passed, fit closer than unfiltered (the
  // recording's motion is slow beside the filter).
  const std::string noisier = dir_ + "/take_noise10";
  const auto n10 = RunCli("synth --markers " + dir_ + "/trial.c3d --frames 101:131 --seed 3 --noise-mm 10 "
                          "--perturb-points --out " + noisier);
  ASSERT_EQ(n10.code, 0) << n10.out;
  double mm[2] = {0.0, 0.0};
  for (int filtered = 0; filtered < 2; ++filtered) {
    const std::string out = noisier + (filtered ? "_auto" : "_off");
    const auto r = RunCli("track --take " + noisier + " --subject " + dir_ + "/subject --input points --quiet --json" +
                              (filtered ? "" : " --points-filter-hz 0") + " --out " + out,
                          false);
    ASSERT_EQ(r.code, 0) << r.out;
    const nlohmann::json j = nlohmann::json::parse(r.out);
    EXPECT_GT(j["points_solver"]["noise_estimate_mm"].get<double>(), 5.0);
    EXPECT_EQ(j["points_solver"]["filter_hz"].get<double>(), filtered ? 6.0 : 0.0);
    mm[filtered] = j["eval"]["mean_mm"].get<double>();
  }
  EXPECT_LT(mm[1], mm[0]);
}

TEST_F(SubjectTrackCliTest, BadInputIsACleanError) {
  const std::string take = dir_ + "/take", subject = dir_ + "/subject";
  // No subject there: exit 3 naming subject.json.
  auto r = RunCli("fit --take " + take + " --subject " + dir_ + "/nowhere --out " + dir_ + "/e1");
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("subject.json"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir_ + "/e1"));
  // A subject none of whose markers the take has: exit 3, nothing written.
  Subject other = ReadSubjectJson(subject + "/subject.json");
  for (SubjectMarker& m : other.markers) m.label = "X" + m.label;
  fs::create_directories(dir_ + "/other");
  std::ofstream(dir_ + "/other/subject.json") << SubjectToJson(other);
  for (const char* verb : {"fit", "track"}) {
    r = RunCli(std::string(verb) + " --take " + take + " --subject " + dir_ + "/other --out " + dir_ + "/e2");
    EXPECT_EQ(r.code, 3) << verb << ": " << r.out;
    EXPECT_NE(r.out.find("none of the subject's markers"), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(dir_ + "/e2"));
  }
  // Flags of the 19-marker fit: a usage error.
  r = RunCli("fit --take " + take + " --subject " + subject + " --from-detections --out " + dir_ + "/e3");
  EXPECT_EQ(r.code, 2) << r.out;
  r = RunCli("track --take " + take + " --subject " + subject + " --mapping m.json --out " + dir_ + "/e4");
  EXPECT_EQ(r.code, 2) << r.out;
  // A take of the 19 virtual markers needs no subject: a usage error.
  ASSERT_EQ(RunCli("synth --motion builtin:walk --duration-s 0.2 --seed 2 --out " + dir_ + "/take19").code, 0);
  r = RunCli("fit --take " + dir_ + "/take19 --subject " + subject + " --out " + dir_ + "/e5");
  EXPECT_EQ(r.code, 2) << r.out;
  // --init truth on a take without truth.csv: exit 3.
  fs::copy(take, dir_ + "/notruth", fs::copy_options::recursive);
  fs::remove(dir_ + "/notruth/truth.csv");
  r = RunCli("track --take " + dir_ + "/notruth --subject " + subject + " --init truth --out " + dir_ + "/e6");
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("truth.csv"), std::string::npos) << r.out;
  // --input points without --subject.
  r = RunCli("track --take " + take + " --input points --out " + dir_ + "/e7");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--subject"), std::string::npos) << r.out;
  // Usage errors of the point flags, the solvers and the proposals:
  // --input points with the epipolar likelihood or the smoother, point flags
  // without it, --points-solver only with --input points and only labeller
  // or swarm, --proposals only on detections and only first, labeller or none.
  const std::string track = "track --take " + take + " --subject " + subject;
  const std::vector<std::pair<std::string, std::string>> usage = {
      {" --input points --likelihood epipolar", "/e8"}, {" --input points --smooth offline", "/e9"},
      {" --point-gate-mm 50", "/e10"},                  {" --input points --point-kernel-mm 0", "/e11"},
      {" --points-solver swarm", "/e14"},               {" --input points --points-solver icp", "/e15"},
      {" --input points --proposals none", "/e16"},     {" --proposals some", "/e17"},
      {" --input points --points-filter-hz fast", "/e18"}, {" --input points --points-filter-hz -1", "/e19"}};
  for (const auto& [flags, out] : usage) {
    r = RunCli(track + flags + " --out " + dir_ + out);
    EXPECT_EQ(r.code, 2) << flags << ": " << r.out;
  }
  // A take without points.csv: exit 3.
  fs::copy(take, dir_ + "/nopoints", fs::copy_options::recursive);
  fs::remove(dir_ + "/nopoints/points.csv");
  r = RunCli("track --take " + dir_ + "/nopoints --subject " + subject + " --input points --out " + dir_ + "/e12");
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("points.csv"), std::string::npos) << r.out;
  // The labeller starts itself: --init truth needs the swarm.
  r = RunCli(track + " --input points --init truth --out " + dir_ + "/e13");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--points-solver swarm"), std::string::npos) << r.out;
  // Without proposals: the tracker alone, and summary.json says so.
  r = RunCli(track + " --proposals none --quiet --json --out " + dir_ + "/plain_tracker", false);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(nlohmann::json::parse(r.out)["proposals"]["mode"], "none");
  EXPECT_EQ(nlohmann::json::parse(r.out)["motion_model"]["point_prior_weight"].get<double>(), 1.0);
  // The labeller's poses offered after every frame's search; a point prior
  // given is kept with the proposals first.
  r = RunCli(track + " --proposals labeller --frames 0:20 --quiet --json --out " + dir_ + "/after_search", false);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(nlohmann::json::parse(r.out)["proposals"]["mode"], "labeller");
  EXPECT_EQ(nlohmann::json::parse(r.out)["proposals"]["frames_not_searched"].get<int>(), 0);
  // A filter keeps its particles from frame to frame: with it every frame
  // is searched, whatever --proposals says.
  r = RunCli(track + " --algorithm pf --frames 0:5 --quiet --json --out " + dir_ + "/filter", false);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(nlohmann::json::parse(r.out)["proposals"]["frames_not_searched"].get<int>(), 0);
  EXPECT_EQ(nlohmann::json::parse(r.out)["motion_model"]["point_prior_weight"].get<double>(), 1.0);
  r = RunCli(track + " --point-prior 0.5 --frames 0:20 --quiet --json --out " + dir_ + "/with_prior", false);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(nlohmann::json::parse(r.out)["motion_model"]["point_prior_weight"].get<double>(), 0.5);
  r = RunCli(track + " --points-filter-hz 6 --out " + dir_ + "/e20");
  EXPECT_EQ(r.code, 2) << r.out;  // 2-D detections: the filter is the 3-D labeller's
  for (const char* e : {"/e7", "/e8", "/e9", "/e10", "/e11", "/e12", "/e13", "/e14", "/e15", "/e16", "/e17", "/e18",
                        "/e19", "/e20"}) {
    EXPECT_FALSE(fs::exists(dir_ + e)) << e;
  }
}

}  // namespace
}  // namespace swarmcap
