#include "swarmcap/camera/calibration_io.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <set>
#include <filesystem>
#include <fstream>
#include <functional>

#include <fmt/format.h>

#include "swarmcap/camera/opencv_yaml.h"
#include "swarmcap/geometry/rotation.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"
#include "tests/testing.h"

namespace swarmcap {
namespace {

namespace fs = std::filesystem;
using testing::TestData;

// ---------------------------------------------------------------------------
// The sample cameras of tests/data/calib/ and writers for the foreign
// formats (test-time helpers; SWARMCAP_WRITE_CALIB_SAMPLES=1 rewrites the
// checked-in files from them).

Rig SampleRig() {
  // Three cameras around a Y-up volume, with distortion (k3 = 0: Pose2Sim's
  // TOML stores 4 coefficients). Names out of alphabetical order on purpose.
  struct Spec {
    const char* name;
    Eigen::Vector3d centre, target;
    double fx, fy, cx, cy;
    double k1, k2, p1, p2;
  };
  const Spec specs[] = {
      {"2", {3.2, 1.9, 0.4}, {0.1, 1.0, 0.0}, 612.5, 611.75, 349.25, 291.5, -0.21, 0.065, 0.0012, -0.0007},
      {"10", {-1.5, 2.4, 3.1}, {0.0, 0.9, 0.2}, 580.0, 581.5, 355.0, 286.0, 0.05, -0.01, -0.0003, 0.0004},
      {"1", {-2.2, 1.2, -2.6}, {0.2, 1.1, -0.1}, 700.25, 699.5, 351.0, 289.25, -0.12, 0.02, 0.0, 0.0009},
  };
  Rig rig;
  for (const Spec& s : specs) {
    Camera c;
    c.name = s.name;
    c.width = 704;
    c.height = 576;
    c.K << s.fx, 0, s.cx, 0, s.fy, s.cy, 0, 0, 1;
    c.dist << s.k1, s.k2, s.p1, s.p2, 0.0;
    c.R = LookAtRotation(s.centre, s.target);
    c.t = -c.R * s.centre;
    rig.cameras.push_back(c);
  }
  return rig;
}

std::string Yaml(double x) { return fmt::format("{:.16e}", x); }

template <typename Matrix>
std::string YamlMatrix(const std::string& key, const Matrix& m) {
  std::string out = fmt::format("{}: !!opencv-matrix\n   rows: {}\n   cols: {}\n   dt: d\n   data: [ ",
                                key, m.rows(), m.cols());
  int n = 0;
  for (Eigen::Index a = 0; a < m.rows(); ++a) {
    for (Eigen::Index b = 0; b < m.cols(); ++b, ++n) {
      if (n) out += n % 4 == 0 ? ",\n       " : ", ";
      out += Yaml(m(a, b));
    }
  }
  return out + " ]\n";
}

// flow: names as a flow list, only Rot_ (no Rodrigues R_), a global
// image_size instead of W_/H_.
std::string IntriYaml(const Rig& rig, bool flow) {
  std::string out = "%YAML:1.0\n---\n";
  if (flow) {
    out += "names: [";
    for (int i = 0; i < rig.num_cameras(); ++i) out += fmt::format("{} \"{}\"", i ? "," : "", rig.cameras[i].name);
    out += " ]\n";
    out += fmt::format("image_size: [ {}, {} ]\n", rig.cameras[0].width, rig.cameras[0].height);
  } else {
    out += "names:\n";
    for (const Camera& c : rig.cameras) out += fmt::format("   - \"{}\"\n", c.name);
  }
  for (const Camera& c : rig.cameras) {
    out += YamlMatrix("K_" + c.name, c.K);
    out += YamlMatrix("dist_" + c.name, c.dist.transpose());
    if (!flow) out += fmt::format("W_{}: {}\nH_{}: {}\n", c.name, c.width, c.name, c.height);
  }
  return out;
}

std::string ExtriYaml(const Rig& rig, bool flow) {
  std::string out = "%YAML:1.0\n---\n";
  if (!flow) {
    out += "names:\n";
    for (const Camera& c : rig.cameras) out += fmt::format("   - \"{}\"\n", c.name);
  }
  for (const Camera& c : rig.cameras) {
    if (!flow) out += YamlMatrix("R_" + c.name, MatrixToRodrigues(c.R));
    out += YamlMatrix("Rot_" + c.name, c.R);
    out += YamlMatrix("T_" + c.name, c.t);
  }
  return out;
}

std::string Toml(double x) {
  std::string s = fmt::format("{:.17g}", x);
  if (s.find_first_of(".en") == std::string::npos) s += ".0";
  return s;
}

std::string Pose2SimToml(const Rig& rig) {
  std::string out;
  for (const Camera& c : rig.cameras) {
    const Eigen::Vector3d r = MatrixToRodrigues(c.R);
    out += fmt::format("[cam_{}]\nname = \"{}\"\nsize = [ {}, {}]\n", c.name, c.name, Toml(c.width), Toml(c.height));
    out += "matrix = [";
    for (int a = 0; a < 3; ++a) {
      out += fmt::format("{} [ {}, {}, {}]", a ? "," : "", Toml(c.K(a, 0)), Toml(c.K(a, 1)), Toml(c.K(a, 2)));
    }
    out += "]\n";
    out += fmt::format("distortions = [ {}, {}, {}, {}]\n", Toml(c.dist[0]), Toml(c.dist[1]), Toml(c.dist[2]),
                       Toml(c.dist[3]));
    out += fmt::format("rotation = [ {}, {}, {}]\n", Toml(r[0]), Toml(r[1]), Toml(r[2]));
    out += fmt::format("translation = [ {}, {}, {}]\n", Toml(c.t[0]), Toml(c.t[1]), Toml(c.t[2]));
    out += "fisheye = false\n\n";
  }
  out += "[metadata]\nadjusted = false\nerror = 0.0\n";
  return out;
}

TEST(CalibrationSamples, RewriteWhenAsked) {
  if (!std::getenv("SWARMCAP_WRITE_CALIB_SAMPLES")) GTEST_SKIP() << "set SWARMCAP_WRITE_CALIB_SAMPLES=1 to rewrite";
  const Rig rig = SampleRig();
  fs::create_directories(TestData("calib/easymocap_flow"));
  WriteCamerasJson(rig, TestData("calib/cameras.json"));
  WriteFileAtomically(TestData("calib/intri.yml"), IntriYaml(rig, false));
  WriteFileAtomically(TestData("calib/extri.yml"), ExtriYaml(rig, false));
  WriteFileAtomically(TestData("calib/easymocap_flow/intri.yml"), IntriYaml(rig, true));
  WriteFileAtomically(TestData("calib/easymocap_flow/extri.yml"), ExtriYaml(rig, true));
  WriteFileAtomically(TestData("calib/Calib_pose2sim.toml"), Pose2SimToml(rig));
}

// ---------------------------------------------------------------------------

void ExpectSameCameras(const Rig& a, const Rig& b, double tol) {
  ASSERT_EQ(a.num_cameras(), b.num_cameras());
  for (int i = 0; i < a.num_cameras(); ++i) {
    const Camera& x = a.cameras[i];
    const Camera& y = b.cameras[i];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.width, y.width) << x.name;
    EXPECT_EQ(x.height, y.height) << x.name;
    EXPECT_LE((x.K - y.K).cwiseAbs().maxCoeff(), tol) << x.name;
    EXPECT_LE((x.dist - y.dist).cwiseAbs().maxCoeff(), tol) << x.name;
    EXPECT_LE((x.R - y.R).cwiseAbs().maxCoeff(), tol) << x.name;
    EXPECT_LE((x.t - y.t).cwiseAbs().maxCoeff(), tol) << x.name;
  }
}

void ExpectSamePixels(const Rig& a, const Rig& b) {
  ASSERT_EQ(a.num_cameras(), b.num_cameras());
  int projected = 0;
  for (double x = -0.6; x <= 0.6; x += 0.3) {
    for (double y = 0.0; y <= 1.8; y += 0.45) {
      for (double z = -0.6; z <= 0.6; z += 0.4) {
        for (int i = 0; i < a.num_cameras(); ++i) {
          Eigen::Vector2d pa, pb;
          const bool ok_a = a.cameras[i].Project({x, y, z}, &pa);
          ASSERT_EQ(ok_a, b.cameras[i].Project({x, y, z}, &pb));
          if (!ok_a) continue;
          EXPECT_LT((pa - pb).norm(), 1e-6) << a.cameras[i].name;
          ++projected;
        }
      }
    }
  }
  EXPECT_GT(projected, 100);
}

TEST(CalibrationIo, SampleFilesOfEveryFormatDescribeTheSameCameras) {
  const Rig reference = SampleRig();
  CalibrationFormat format;
  const Rig json = ReadCalibration(TestData("calib/cameras.json"), &format);
  EXPECT_EQ(format, CalibrationFormat::kSwarmcapJson);
  ExpectSameCameras(json, reference, 1e-12);

  const Rig yaml = ReadCalibration(TestData("calib/intri.yml"), &format);
  EXPECT_EQ(format, CalibrationFormat::kEasyMocapYaml);
  const Rig yaml_flow = ReadCalibration(TestData("calib/easymocap_flow/extri.yml"));
  const Rig toml = ReadCalibration(TestData("calib/Calib_pose2sim.toml"), &format);
  EXPECT_EQ(format, CalibrationFormat::kPose2SimToml);
  for (const Rig* rig : {&yaml, &yaml_flow, &toml}) {
    ExpectSameCameras(*rig, json, 1e-12);
    ExpectSamePixels(*rig, json);
  }
}

TEST(CalibrationIo, GeneratorsMatchTheCheckedInSamples) {
  const Rig rig = SampleRig();
  EXPECT_EQ(ReadFileToString(TestData("calib/cameras.json")), CamerasJsonToString(rig));
  EXPECT_EQ(ReadFileToString(TestData("calib/intri.yml")), IntriYaml(rig, false));
  EXPECT_EQ(ReadFileToString(TestData("calib/extri.yml")), ExtriYaml(rig, false));
  EXPECT_EQ(ReadFileToString(TestData("calib/Calib_pose2sim.toml")), Pose2SimToml(rig));
}

TEST(CalibrationIo, FoldersAreRecognised) {
  const Rig json = ReadCalibration(TestData("calib/cameras.json"));
  CalibrationFormat format;
  // tests/data/calib holds several calibrations: an error that lists them
  // (calibration_check_test.cc); a folder with one is read.
  EXPECT_THROW(ReadCalibration(TestData("calib"), &format), InputError);
  ExpectSameCameras(ReadCalibration(TestData("calib/easymocap_flow"), &format), json, 1e-12);
  EXPECT_EQ(format, CalibrationFormat::kEasyMocapYaml);
}

TEST(CalibrationIo, JsonRoundTripIsExact) {
  RigPreset preset;
  preset.dist << -0.2, 0.05, 0.001, -0.002, 0.01;
  Rig rig = Pear16Rig(preset);
  for (const Camera& c : SampleRig().cameras) rig.cameras.push_back(c);
  rig.cameras[3].K(0, 1) = 0.25;  // skew survives too
  rig.cameras[5].name = "with \"quotes\" and \\ slash";
  const Rig back = ParseCamerasJson(CamerasJsonToString(rig), "memory");
  ExpectSameCameras(back, rig, 0.0);

  const std::string path = (fs::temp_directory_path() / "swarmcap_calib_roundtrip_cameras.json").string();
  WriteCamerasJson(rig, path);
  ExpectSameCameras(ReadCalibration(path), rig, 0.0);
  fs::remove(path);
}

TEST(CalibrationIo, WritingAnInvalidRigFailsAndLeavesNoFile) {
  Rig rig = SampleRig();
  rig.cameras[1].R(0, 0) = NAN;
  const std::string path = (fs::temp_directory_path() / "swarmcap_calib_invalid_cameras.json").string();
  fs::remove(path);
  try {
    WriteCamerasJson(rig, path);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.where().file, path);
    EXPECT_EQ(e.where().field, "cameras[1].R");
  }
  EXPECT_FALSE(fs::exists(path));
  rig = SampleRig();
  rig.cameras[2].name = rig.cameras[0].name;
  EXPECT_THROW(CamerasJsonToString(rig), InputError);
}

TEST(CalibrationIo, RodriguesMatchesAngleAxis) {
  for (const Eigen::Vector3d& v : {Eigen::Vector3d(0.1, -0.2, 0.3), Eigen::Vector3d(0, 0, 3.1),
                                   Eigen::Vector3d(1e-9, 0, 0), Eigen::Vector3d(-2.0, 1.0, 0.5)}) {
    const Eigen::Matrix3d r = RodriguesToMatrix(v);
    EXPECT_TRUE(r.isApprox(Eigen::AngleAxisd(v.norm(), v.normalized()).toRotationMatrix(), 1e-14));
    EXPECT_LT((MatrixToRodrigues(r) - v).norm(), 1e-12);
  }
  EXPECT_EQ(RodriguesToMatrix(Eigen::Vector3d::Zero()), Eigen::Matrix3d::Identity());
  // 90 degrees about Z maps X to Y.
  EXPECT_TRUE((RodriguesToMatrix({0, 0, kPi / 2}) * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY(), 1e-15));
}

TEST(CalibrationIo, EasyMocapImageSizeFallsBackToTwiceThePrincipalPoint) {
  const Rig rig = SampleRig();
  std::string intri = IntriYaml(rig, false);
  // Drop the W_/H_ lines.
  std::string stripped;
  for (const std::string& line : SplitLines(intri)) {
    if (!StartsWith(line, "W_") && !StartsWith(line, "H_")) stripped += line + "\n";
  }
  const Rig back = ParseEasyMocapCalibration(stripped, "intri.yml", ExtriYaml(rig, false), "extri.yml");
  ASSERT_EQ(back.num_cameras(), 3);
  EXPECT_EQ(back.cameras[0].width, 699);   // round(2 * 349.25)
  EXPECT_EQ(back.cameras[0].height, 583);  // round(2 * 291.5)
  EXPECT_EQ(back.cameras[1].width, 710);
}

TEST(CalibrationIo, EasyMocapChecksThatRotAgreesWithR) {
  Rig rig = SampleRig();
  std::string extri = ExtriYaml(rig, false);
  Rig other = rig;
  other.cameras[1].R = LookAtRotation({1, 2, 3}, {0, 1, 0});
  // Take R_ from `rig` and Rot_ from `other`.
  const std::string mixed = ExtriYaml(rig, false).substr(0, extri.find("Rot_10")) +
                            ExtriYaml(other, false).substr(ExtriYaml(other, false).find("Rot_10"));
  try {
    ParseEasyMocapCalibration(IntriYaml(rig, false), "intri.yml", mixed, "extri.yml");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.where().file, "extri.yml");
    EXPECT_EQ(e.where().field, "Rot_10");
    EXPECT_GT(e.where().line, 0);
  }
}

TEST(OpenCvYaml, ReadsTheSubset) {
  const std::string text =
      "%YAML 1.0\n"
      "---\n"
      "# a comment\n"
      "names: [ \"a\", 'b c',\n"
      "   d ]\n"
      "empty: []\n"
      "scalar: \"x # not a comment\"  # a comment\n"
      "M: !!opencv-matrix\n"
      "   rows: 2\n"
      "   cols: 3\n"
      "   dt: f\n"
      "   data: [ 1., -2.5e-1,\n"
      "\n"
      "     3, 4e2, 5, 6. ]\n"
      "list:\n"
      "  - one\n"
      "  - \"two\"\n";
  const OpenCvYaml y = ParseOpenCvYaml(text, "t.yml");
  ASSERT_EQ(y.entries.size(), 5u);
  EXPECT_EQ(y.Find("names")->items, (std::vector<std::string>{"a", "b c", "d"}));
  EXPECT_TRUE(y.Find("empty")->items.empty());
  EXPECT_EQ(y.Find("scalar")->scalar, "x # not a comment");
  const OpenCvYamlValue* m = y.Find("M");
  ASSERT_NE(m, nullptr);
  EXPECT_EQ(m->line, 8);
  EXPECT_EQ(m->rows, 2);
  EXPECT_EQ(m->cols, 3);
  EXPECT_EQ(m->data, (std::vector<double>{1, -0.25, 3, 400, 5, 6}));
  EXPECT_EQ(y.Find("list")->items, (std::vector<std::string>{"one", "two"}));
  EXPECT_EQ(y.Find("nope"), nullptr);
}

// ---------------------------------------------------------------------------
// The Qualisys calibration of the Pose2Sim demo.

TEST(CalibrationIo, QualisysQcaFromPose2SimDemo) {
  SWARMCAP_REQUIRE_SHARED_MOCAP(dir);
  const std::string path = dir + "/calib_pose2sim_4cam_qualisys.qca.txt";
  CalibrationFormat format;
  const Rig rig = ReadCalibration(path, &format);
  EXPECT_EQ(format, CalibrationFormat::kQualisysQca);
  ASSERT_EQ(rig.num_cameras(), 4);
  for (int i = 0; i < 4; ++i) {
    const Camera& c = rig.cameras[i];
    EXPECT_EQ(c.name, fmt::format("cam0{}", i + 1));
    EXPECT_EQ(c.width, 1088);  // portrait video: fov_video right = 1087
    EXPECT_EQ(c.height, 1920);
    EXPECT_NEAR(c.K(0, 0), 107599.671875 / 64, i == 0 ? 1e-9 : 20.0);
    EXPECT_GT(c.K(0, 2), 0.4 * c.width);
    EXPECT_LT(c.K(0, 2), 0.6 * c.width);
    EXPECT_GT(c.K(1, 2), 0.4 * c.height);
    EXPECT_LT(c.K(1, 2), 0.6 * c.height);
  }
  EXPECT_NEAR(rig.cameras[0].Center().x(), 1.4602323709212087, 1e-12);
  EXPECT_NEAR(rig.cameras[0].Center().z(), 1.8965058524092062, 1e-12);
  // The point closest to all four optical axes (least squares).
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const Camera& c : rig.cameras) {
    const Eigen::Vector3d d = c.ViewDirection();
    const Eigen::Matrix3d m = Eigen::Matrix3d::Identity() - d * d.transpose();
    a += m;
    b += m * c.Center();
  }
  const Eigen::Vector3d target = a.ldlt().solve(b);
  for (int i = 0; i < 4; ++i) {
    const Camera& c = rig.cameras[i];
    const Eigen::Vector3d v = target - c.Center();
    const double along = v.dot(c.ViewDirection());
    EXPECT_GT(along, 2.0) << c.name;  // in front, a few metres away
    EXPECT_LT(along, 6.0) << c.name;
    EXPECT_LT((v - along * c.ViewDirection()).norm(), 0.3) << c.name;  // axes meet
    Eigen::Vector2d px;
    ASSERT_TRUE(c.Project(target, &px)) << c.name;
    EXPECT_TRUE(c.InImage(px, 100)) << c.name << " " << px.transpose();
    // Image rows upright: world up (Z) points up in the image.
    Eigen::Vector2d above;
    ASSERT_TRUE(c.Project(target + Eigen::Vector3d(0, 0, 0.5), &above));
    EXPECT_LT(above.y(), px.y() - 50) << c.name;
    for (int j = i + 1; j < 4; ++j) {
      const double baseline = (c.Center() - rig.cameras[j].Center()).norm();
      EXPECT_GT(baseline, 1.5);
      EXPECT_LT(baseline, 8.0);
    }
  }
  // A person-sized box around the target is seen by every camera.
  for (double dz : {-0.5, 0.5}) {
    for (const Camera& c : rig.cameras) {
      Eigen::Vector2d px;
      ASSERT_TRUE(c.Project(target + Eigen::Vector3d(0.3, -0.3, dz), &px));
      EXPECT_TRUE(c.InImage(px)) << c.name;
    }
  }
}

// ---------------------------------------------------------------------------
// The broken corpus: each file fails with an InputError naming file and
// field (and the line where the format has lines).

struct BrokenCase {
  const char* path;   // under tests/data/broken/calib/
  const char* file;   // the file the error must name (suffix)
  const char* field;  // the field the error must name ("" = none)
  int line;           // the expected line, 0 = not checked
  const char* words;  // a part of the message
};

void PrintTo(const BrokenCase& c, std::ostream* os) { *os << c.path; }

class BrokenCalibration : public ::testing::TestWithParam<BrokenCase> {};

TEST_P(BrokenCalibration, NamesFileAndField) {
  const BrokenCase& c = GetParam();
  const std::string path = TestData(std::string("broken/calib/") + c.path);
  try {
    ReadCalibration(path);
    ADD_FAILURE() << c.path << ": no error";
  } catch (const InputError& e) {
    SCOPED_TRACE(e.what());
    const std::string file = e.where().file;
    EXPECT_TRUE(file.size() >= std::strlen(c.file) && file.substr(file.size() - std::strlen(c.file)) == c.file)
        << file;
    EXPECT_NE(std::string(e.what()).find(c.file), std::string::npos);
    EXPECT_EQ(e.where().field, c.field);
    if (c.line) {
      EXPECT_EQ(e.where().line, c.line);
    }
    EXPECT_NE(e.message().find(c.words), std::string::npos) << e.message();
  }
}

const BrokenCase kBroken[] = {
    {"json_missing_K.json", "json_missing_K.json", "cameras[0].K", 0, "missing"},
    {"json_K_8_numbers.json", "json_K_8_numbers.json", "cameras[1].K", 0, "expected 9 numbers, got 8"},
    {"json_R_not_orthonormal.json", "json_R_not_orthonormal.json", "cameras[0].R", 0, "orthonormal"},
    {"json_R_reflection.json", "json_R_reflection.json", "cameras[0].R", 0, "determinant"},
    {"json_nan.json", "json_nan.json", "", 12, "invalid JSON"},
    {"json_null_in_t.json", "json_null_in_t.json", "cameras[0].t[1]", 0, "got null"},
    {"json_string_in_dist.json", "json_string_in_dist.json", "cameras[0].dist[0]", 0, "got string"},
    {"json_width_not_integer.json", "json_width_not_integer.json", "cameras[0].width", 0, "positive integer"},
    {"json_negative_focal.json", "json_negative_focal.json", "cameras[0].K", 0, "focal"},
    {"json_wrong_format.json", "json_wrong_format.json", "format", 0, "swarmcap-cameras"},
    {"json_version_2.json", "json_version_2.json", "version", 0, "expected 1"},
    {"json_units_mm.json", "json_units_mm.json", "units", 0, "metres"},
    {"json_syntax_error.json", "json_syntax_error.json", "", 5, "invalid JSON"},
    {"json_duplicate_name.json", "json_duplicate_name.json", "cameras[1].name", 0, "twice"},
    {"json_no_cameras.json", "json_no_cameras.json", "cameras", 0, "no cameras"},
    {"yaml_matrix_8_values/intri.yml", "yaml_matrix_8_values/intri.yml", "K_1", 9, "got 8"},
    {"yaml_unclosed_data/intri.yml", "yaml_unclosed_data/intri.yml", "K_1", 0, "]"},
    {"yaml_bad_number/intri.yml", "yaml_bad_number/intri.yml", "dist_1", 15, "1.0x"},
    {"yaml_no_rows/intri.yml", "yaml_no_rows/intri.yml", "K_1", 5, "rows"},
    {"yaml_missing_T/extri.yml", "yaml_missing_T/extri.yml", "T_2", 0, "missing"},
    {"yaml_missing_K/intri.yml", "yaml_missing_K/intri.yml", "K_2", 0, "missing"},
    {"yaml_no_header/intri.yml", "yaml_no_header/intri.yml", "", 1, "%YAML"},
    {"yaml_rot_not_rotation/extri.yml", "yaml_rot_not_rotation/extri.yml", "Rot_1", 4, "rotation"},
    {"yaml_nested_map/intri.yml", "yaml_nested_map/intri.yml", "K_1", 6, "nested maps"},
    {"toml_missing_matrix.toml", "toml_missing_matrix.toml", "cam_2.matrix", 10, "missing 'matrix'"},
    {"toml_matrix_two_rows.toml", "toml_matrix_two_rows.toml", "cam_1.matrix", 4, "3 rows"},
    {"toml_rotation_string.toml", "toml_rotation_string.toml", "cam_1.rotation[2]", 6, "got a string"},
    {"toml_fisheye.toml", "toml_fisheye.toml", "cam_1.fisheye", 8, "not supported"},
    {"toml_syntax_error.toml", "toml_syntax_error.toml", "", 4, "invalid TOML"},
    {"toml_no_cameras.toml", "toml_no_cameras.toml", "", 0, "no camera"},
    {"toml_negative_focal.toml", "toml_negative_focal.toml", "cam_1.matrix", 1, "focal"},
    {"qca_missing_r22.qca.txt", "qca_missing_r22.qca.txt", "camera[0].transform.r22", 8, "missing attribute r22"},
    {"qca_bad_focal.qca.txt", "qca_bad_focal.qca.txt", "camera[0].intrinsic.focalLengthU", 9, "abc"},
    {"qca_no_intrinsic.qca.txt", "qca_no_intrinsic.qca.txt", "camera[0].intrinsic", 5, "missing <intrinsic>"},
    {"qca_unclosed.qca.txt", "qca_unclosed.qca.txt", "cameras", 4, "never closed"},
    {"qca_bad_rotation.qca.txt", "qca_bad_rotation.qca.txt", "camera[0].transform", 5, "orthonormal"},
    {"unknown_format.txt", "unknown_format.txt", "", 0, "unknown calibration format"},
};

INSTANTIATE_TEST_SUITE_P(Corpus, BrokenCalibration, ::testing::ValuesIn(kBroken));

TEST(BrokenCalibrationCorpus, EveryFileIsCovered) {
  std::set<std::string> covered;
  for (const BrokenCase& c : kBroken) covered.insert(fs::path(TestData(std::string("broken/calib/") + c.path)).lexically_normal().string());
  for (const auto& entry : fs::recursive_directory_iterator(TestData("broken/calib"))) {
    if (!entry.is_regular_file()) continue;
    const std::string p = entry.path().lexically_normal().string();
    const std::string name = entry.path().filename().string();
    // Partner files of a YAML pair need not be listed.
    if (name == "intri.yml" || name == "extri.yml") continue;
    EXPECT_TRUE(covered.count(p)) << p << " is not tested";
  }
}

// Truncated and corrupted variants of every sample file: each parses or
// throws InputError, and nothing else (no crash, no other exception).
TEST(CalibrationIo, CorruptedSamplesOnlyThrowInputError) {
  const std::string intri = ReadFileToString(TestData("calib/intri.yml"));
  const std::string extri = ReadFileToString(TestData("calib/extri.yml"));
  const std::string qca_text =
      "<?xml version='1.0'?>\n<calibration>\n <cameras>\n  <camera serial=\"c1\">\n"
      "   <fov_video bottom=\"575\" left=\"0\" right=\"703\" top=\"0\"/>\n"
      "   <transform r11=\"1\" r12=\"0\" r13=\"0\" r21=\"0\" r22=\"1\" r23=\"0\" r31=\"0\" "
      "r32=\"0\" r33=\"1\" x=\"0\" y=\"0\" z=\"4000\"/>\n"
      "   <intrinsic centerPointU=\"22528\" centerPointV=\"18432\" focalLengthU=\"38400\" "
      "focalLengthV=\"38400\" radialDistortion1=\"0\" radialDistortion2=\"0\" "
      "radialDistortion3=\"0\" tangentalDistortion1=\"0\" tangentalDistortion2=\"0\"/>\n"
      "  </camera>\n </cameras>\n</calibration>\n";
  ASSERT_EQ(ParseQualisysQca(qca_text, "q").num_cameras(), 1);
  struct Sample {
    std::string text;
    std::function<void(const std::string&)> parse;
  };
  const std::vector<Sample> samples = {
      {ReadFileToString(TestData("calib/cameras.json")), [](const std::string& t) { ParseCamerasJson(t, "j"); }},
      {intri, [&](const std::string& t) { ParseEasyMocapCalibration(t, "i", extri, "e"); }},
      {extri, [&](const std::string& t) { ParseEasyMocapCalibration(intri, "i", t, "e"); }},
      {ReadFileToString(TestData("calib/Calib_pose2sim.toml")), [](const std::string& t) { ParsePose2SimToml(t, "t"); }},
      {qca_text, [](const std::string& t) { ParseQualisysQca(t, "q"); }},
  };
  const char kJunk[] = {'\0', '[', ']', '{', '}', ',', ':', '"', '<', '>', '/', '-', '#', '\n', 'x', '9', '.', '='};
  uint64_t state = 12345;
  auto next = [&]() {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<size_t>(state >> 33);
  };
  int errors = 0, parsed = 0;
  for (const Sample& s : samples) {
    std::vector<std::string> variants;
    for (int k = 0; k < 60; ++k) variants.push_back(s.text.substr(0, next() % s.text.size()));
    for (int k = 0; k < 200; ++k) {
      std::string t = s.text;
      for (int m = 0; m < 1 + k % 3; ++m) t[next() % t.size()] = kJunk[next() % sizeof(kJunk)];
      variants.push_back(t);
    }
    for (const std::string& v : variants) {
      try {
        s.parse(v);
        ++parsed;
      } catch (const InputError&) {
        ++errors;
      } catch (const std::exception& e) {
        ADD_FAILURE() << "not an InputError: " << e.what() << "\n" << v;
      }
    }
  }
  EXPECT_GT(errors, 500);
  EXPECT_GT(parsed, 0);
}

TEST(CalibrationIo, MissingPathsAreInputErrors) {
  EXPECT_THROW(ReadCalibration(TestData("calib/nope.json")), InputError);
  EXPECT_THROW(ReadCalibration(TestData("broken")), InputError);  // a folder without a calibration
}

}  // namespace
}  // namespace swarmcap
