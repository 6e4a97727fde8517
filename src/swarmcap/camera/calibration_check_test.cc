// Units and sanity of calibrations (calibration_check.h,
// ReadCalibrationChecked): a millimetre TOML is read as millimetres, a
// scene plausible in neither unit is refused, --calibration-units forces
// the unit, the EasyMocap pair is found by any names, several candidates in
// a folder are an error, and cameras that cannot see the volume are named.
#include "swarmcap/camera/calibration_check.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <regex>
#include <string>

#include <fmt/format.h>

#include "swarmcap/camera/calibration_io.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"
#include "tests/testing.h"

namespace swarmcap {
namespace {
namespace fs = std::filesystem;
using testing::TestData;

std::string TmpDir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("swarmcap_calcheck_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

// The sample TOML with every translation multiplied by `factor`.
std::string ScaledToml(double factor) {
  const std::string text = ReadFileToString(TestData("calib/Calib_pose2sim.toml"));
  const std::regex re(R"(translation = \[ *([-0-9.e]+), *([-0-9.e]+), *([-0-9.e]+)\])");
  std::string out;
  auto begin = std::sregex_iterator(text.begin(), text.end(), re);
  size_t last = 0;
  int n = 0;
  for (auto it = begin; it != std::sregex_iterator(); ++it) {
    out += text.substr(last, static_cast<size_t>(it->position()) - last);
    out += "translation = [ ";
    for (int k = 1; k <= 3; ++k) {
      out += fmt::format("{:.17g}", std::stod((*it)[k].str()) * factor);
      out += k < 3 ? ", " : "]";
    }
    last = static_cast<size_t>(it->position() + it->length());
    ++n;
  }
  out += text.substr(last);
  EXPECT_EQ(n, 3);
  return out;
}

void ExpectSameCentres(const Rig& a, const Rig& b, double tol) {
  ASSERT_EQ(a.num_cameras(), b.num_cameras());
  for (int i = 0; i < a.num_cameras(); ++i) {
    EXPECT_LE((a.cameras[i].Center() - b.cameras[i].Center()).norm(), tol) << a.cameras[i].name;
  }
}

TEST(CalibrationCheck, SampleRigHasAVolumeAtAPlausibleScale) {
  const Rig rig = ReadCalibration(TestData("calib/Calib_pose2sim.toml"));
  const RigScale s = MeasureRigScale(rig);
  EXPECT_TRUE(s.has_volume);
  EXPECT_TRUE(PlausibleSceneScaleM(s.Scale())) << s.Scale();
  EXPECT_TRUE(VolumeVisibilityWarnings(rig, s).empty());
}

TEST(CalibrationCheck, MillimetreTomlIsReadAsMillimetres) {
  const std::string dir = TmpDir("mm");
  const std::string path = dir + "/calib_mm.toml";
  WriteFileAtomically(path, ScaledToml(1000.0));
  const Rig metres = ReadCalibration(TestData("calib/Calib_pose2sim.toml"));
  // The raw reader takes the numbers as metres: kilometres away.
  EXPECT_GT(MeasureRigScale(ReadCalibration(path)).Scale(), 1000.0);
  CalibrationReport report;
  const Rig rig = ReadCalibrationChecked(path, {}, &report);
  ExpectSameCentres(rig, metres, 1e-9);
  EXPECT_DOUBLE_EQ(report.metres_per_unit, 1e-3);
  EXPECT_TRUE(StartsWith(report.units_source, "guessed: mm")) << report.units_source;
  EXPECT_TRUE(report.warnings.empty());
  // The metre file is left alone.
  CalibrationReport m;
  ExpectSameCentres(ReadCalibrationChecked(TestData("calib/Calib_pose2sim.toml"), {}, &m), metres, 0.0);
  EXPECT_DOUBLE_EQ(m.metres_per_unit, 1.0);
  // --calibration-units: mm on the mm file is the same; m keeps kilometres, with a warning.
  CalibrationReadOptions o;
  o.units = "mm";
  ExpectSameCentres(ReadCalibrationChecked(path, o), metres, 1e-9);
  o.units = "m";
  CalibrationReport forced;
  const Rig km = ReadCalibrationChecked(path, o, &forced);
  EXPECT_GT(MeasureRigScale(km).Scale(), 1000.0);
  ASSERT_FALSE(forced.warnings.empty());
  EXPECT_NE(forced.warnings[0].find("implausible scene scale"), std::string::npos) << forced.warnings[0];
  fs::remove_all(dir);
}

TEST(CalibrationCheck, ScenePlausibleInNoUnitIsRefusedNamingTheFlag) {
  const std::string dir = TmpDir("bad");
  for (double factor : {1e-3, 1e8}) {
    const std::string path = dir + "/calib.toml";
    WriteFileAtomically(path, ScaledToml(factor));
    try {
      ReadCalibrationChecked(path, {});
      ADD_FAILURE() << "accepted a scene scaled by " << factor;
    } catch (const InputError& e) {
      EXPECT_EQ(e.where().field, "units");
      EXPECT_NE(std::string(e.what()).find("--calibration-units"), std::string::npos) << e.what();
    }
    CalibrationReadOptions o;
    o.units = "m";
    EXPECT_NO_THROW(ReadCalibrationChecked(path, o));
  }
  CalibrationReadOptions bad;
  bad.units = "furlong";
  EXPECT_THROW(ReadCalibrationChecked(TestData("calib/Calib_pose2sim.toml"), bad), UsageError);
  fs::remove_all(dir);
}

TEST(CalibrationCheck, EasyMocapPairIsFoundByAnyNames) {
  const Rig reference = ReadCalibration(TestData("calib/intri.yml"));
  const std::string dir = TmpDir("easymocap");
  fs::copy_file(TestData("calib/intri.yml"), dir + "/lab3_intri.yml");
  fs::copy_file(TestData("calib/extri.yml"), dir + "/lab3_extri.yml");
  ExpectSameCentres(ReadCalibration(dir + "/lab3_intri.yml"), reference, 0.0);
  ExpectSameCentres(ReadCalibration(dir + "/lab3_extri.yml"), reference, 0.0);
  ExpectSameCentres(ReadCalibration(dir), reference, 0.0);  // the folder
  // Explicit names, nothing in common.
  fs::copy_file(TestData("calib/intri.yml"), dir + "/k.yaml");
  fs::copy_file(TestData("calib/extri.yml"), dir + "/pose.yaml");
  CalibrationReadOptions o;
  o.intri_path = dir + "/k.yaml";
  o.extri_path = dir + "/pose.yaml";
  CalibrationReport report;
  ExpectSameCentres(ReadCalibrationChecked("", o, &report), reference, 0.0);
  EXPECT_EQ(report.format, CalibrationFormat::kEasyMocapYaml);
  o.extri_path.clear();
  EXPECT_THROW(ReadCalibrationChecked("", o), UsageError);  // one without the other
  fs::remove_all(dir);
}

TEST(CalibrationCheck, SeveralCandidatesInAFolderAreListed) {
  // tests/data/calib holds cameras.json, intri.yml + extri.yml and a TOML.
  try {
    ReadCalibration(TestData("calib"));
    ADD_FAILURE() << "read a folder with several calibrations";
  } catch (const InputError& e) {
    const std::string m = e.what();
    for (const char* name : {"cameras.json", "intri.yml + extri.yml", "Calib_pose2sim.toml"}) {
      EXPECT_NE(m.find(name), std::string::npos) << name << " not in: " << m;
    }
  }
}

TEST(CalibrationCheck, CameraFacingAwayIsNamed) {
  Rig rig = ReadCalibration(TestData("calib/Calib_pose2sim.toml"));
  ASSERT_GE(rig.num_cameras(), 3);
  Camera& c = rig.cameras[1];
  const Eigen::Vector3d centre = c.Center();
  c.R = Eigen::Vector3d(-1, 1, -1).asDiagonal() * c.R;  // turned 180 degrees about its own y axis
  c.t = -c.R * centre;
  const std::string dir = TmpDir("away");
  WriteCamerasJson(rig, dir + "/cameras.json");
  CalibrationReport report;
  ReadCalibrationChecked(dir + "/cameras.json", {}, &report);
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_NE(report.warnings[0].find("'" + c.name + "'"), std::string::npos) << report.warnings[0];
  EXPECT_NE(report.warnings[0].find("behind"), std::string::npos) << report.warnings[0];
  fs::remove_all(dir);
}

}  // namespace
}  // namespace swarmcap
