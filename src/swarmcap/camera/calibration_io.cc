#include "swarmcap/camera/calibration_io.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>
#include <vector>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "swarmcap/camera/calibration_check.h"
#include "swarmcap/camera/calibration_internal.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/json.h"
#include "swarmcap/util/text.h"

namespace swarmcap {

namespace fs = std::filesystem;
using nlohmann::json;

const char* CalibrationFormatName(CalibrationFormat format) {
  switch (format) {
    case CalibrationFormat::kSwarmcapJson: return "swarmcap cameras.json";
    case CalibrationFormat::kEasyMocapYaml: return "EasyMocap intri.yml/extri.yml";
    case CalibrationFormat::kPose2SimToml: return "Pose2Sim/anipose TOML";
    case CalibrationFormat::kQualisysQca: return "Qualisys QCA";
  }
  return "?";
}

Eigen::Matrix3d RodriguesToMatrix(const Eigen::Vector3d& rvec) {
  const double angle = rvec.norm();
  if (!(angle > 0.0)) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, rvec / angle).toRotationMatrix();
}

Eigen::Vector3d MatrixToRodrigues(const Eigen::Matrix3d& rotation) {
  const Eigen::AngleAxisd aa(rotation);
  return aa.angle() * aa.axis();
}

namespace internal {

Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& m) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0) d(2, 2) = -1.0;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

void ValidateRig(const Rig& rig, const std::string& file,
                 const std::function<std::string(int, const std::string&)>& field_of,
                 const std::function<int(int)>& line_of) {
  if (rig.cameras.empty()) throw InputError(file, 0, "", "no cameras in the calibration");
  std::set<std::string> names;
  for (int i = 0; i < rig.num_cameras(); ++i) {
    const Camera& c = rig.cameras[i];
    std::string error, field;
    if (!c.IsValid(&error, &field)) {
      throw InputError(file, line_of(i), field_of(i, field),
                       fmt::format("camera {} ('{}'): {}", i, c.name, error));
    }
    if (!names.insert(c.name).second) {
      throw InputError(file, line_of(i), field_of(i, "name"),
                       fmt::format("camera {}: the name '{}' is used twice", i, c.name));
    }
  }
}

}  // namespace internal

// ---------------------------------------------------------------------------
// cameras.json

namespace {

class JsonReader {
 public:
  explicit JsonReader(const std::string& file) : file_(file) {}

  [[noreturn]] void Fail(const std::string& path, const std::string& message) const {
    throw InputError(file_, 0, path, message);
  }

  // `who` ("camera 2 ('c2')") prefixes the messages when given.
  const json& Require(const json& object, const std::string& path, const char* key,
                      const std::string& who = "") const {
    const std::string child = path.empty() ? std::string(key) : path + "." + key;
    if (!object.is_object()) Fail(path, Who(who) + "expected an object");
    const auto it = object.find(key);
    if (it == object.end()) Fail(child, Who(who) + "missing");
    return *it;
  }

  static std::string Who(const std::string& who) { return who.empty() ? who : who + ": "; }

  static std::string TypeName(const json& v) {
    return v.is_null() ? "null" : std::string(v.type_name());
  }

  double Number(const json& v, const std::string& path, const std::string& who = "") const {
    if (!v.is_number()) Fail(path, Who(who) + "expected a number, got " + TypeName(v));
    const double x = v.get<double>();
    if (!std::isfinite(x)) Fail(path, Who(who) + "expected a finite number");
    return x;
  }

  int PositiveInt(const json& v, const std::string& path, const std::string& who) const {
    const double x = Number(v, path, who);
    if (x != std::floor(x) || x < 1 || x > 1e6) {
      Fail(path, fmt::format("{}expected a positive integer, got {}", Who(who), v.dump()));
    }
    return static_cast<int>(x);
  }

  std::vector<double> Numbers(const json& v, const std::string& path, size_t n,
                              const std::string& who) const {
    if (!v.is_array()) Fail(path, fmt::format("{}: expected an array of {} numbers, got {}", who, n, TypeName(v)));
    if (v.size() != n) {
      Fail(path, fmt::format("{}: expected {} numbers, got {}", who, n, v.size()));
    }
    std::vector<double> out(n);
    for (size_t k = 0; k < n; ++k) out[k] = Number(v[k], fmt::format("{}[{}]", path, k), who);
    return out;
  }

 private:
  std::string file_;
};

}  // namespace

Rig ParseCamerasJson(const std::string& text, const std::string& file) {
  const json root = ParseJson(text, file);
  const JsonReader r(file);
  if (!root.is_object()) r.Fail("", "expected a JSON object at the top level");
  const json& format = r.Require(root, "", "format");
  if (!format.is_string() || format.get<std::string>() != "swarmcap-cameras") {
    r.Fail("format", fmt::format("expected \"swarmcap-cameras\", got {}", format.dump()));
  }
  const json& version = r.Require(root, "", "version");
  if (!version.is_number_integer() || version.get<long>() != 1) {
    r.Fail("version", fmt::format("expected 1 (the only version), got {}", version.dump()));
  }
  if (const auto units = root.find("units"); units != root.end()) {
    if (!units->is_string() || (*units != "metres" && *units != "meters")) {
      r.Fail("units", fmt::format("expected \"metres\", got {}", units->dump()));
    }
  }
  const json& cameras = r.Require(root, "", "cameras");
  if (!cameras.is_array()) r.Fail("cameras", "expected an array of cameras");
  if (cameras.empty()) r.Fail("cameras", "no cameras");
  Rig rig;
  for (size_t i = 0; i < cameras.size(); ++i) {
    const std::string path = fmt::format("cameras[{}]", i);
    const json& jc = cameras[i];
    if (!jc.is_object()) r.Fail(path, "expected an object");
    Camera c;
    const json& name = r.Require(jc, path, "name");
    if (!name.is_string() || name.get<std::string>().empty()) {
      r.Fail(path + ".name", "expected a non-empty string, got " + name.dump());
    }
    c.name = name.get<std::string>();
    const std::string who = fmt::format("camera {} ('{}')", i, c.name);
    c.width = r.PositiveInt(r.Require(jc, path, "width", who), path + ".width", who);
    c.height = r.PositiveInt(r.Require(jc, path, "height", who), path + ".height", who);
    const auto k = r.Numbers(r.Require(jc, path, "K", who), path + ".K", 9, who);
    const auto d = r.Numbers(r.Require(jc, path, "dist", who), path + ".dist", 5, who);
    const auto rot = r.Numbers(r.Require(jc, path, "R", who), path + ".R", 9, who);
    const auto t = r.Numbers(r.Require(jc, path, "t", who), path + ".t", 3, who);
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) {
        c.K(a, b) = k[3 * a + b];
        c.R(a, b) = rot[3 * a + b];
      }
      c.t(a) = t[a];
    }
    for (int a = 0; a < 5; ++a) c.dist[a] = d[a];
    rig.cameras.push_back(std::move(c));
  }
  internal::ValidateRig(
      rig, file, [](int i, const std::string& f) { return fmt::format("cameras[{}].{}", i, f); },
      [](int) { return 0; });
  return rig;
}

Rig ReadCamerasJson(const std::string& path) { return ParseCamerasJson(ReadFileToString(path), path); }

namespace {

std::string JsonNumber(double x) { return json(x).dump(); }

template <typename Matrix>
std::string JsonArray(const Matrix& m) {
  std::string out = "[";
  for (Eigen::Index a = 0; a < m.rows(); ++a) {
    for (Eigen::Index b = 0; b < m.cols(); ++b) {
      if (a || b) out += ", ";
      out += JsonNumber(m(a, b));
    }
  }
  return out + "]";
}

}  // namespace

std::string CamerasJsonToString(const Rig& rig) {
  internal::ValidateRig(
      rig, "", [](int i, const std::string& f) { return fmt::format("cameras[{}].{}", i, f); },
      [](int) { return 0; });
  std::string out = "{\n  \"format\": \"swarmcap-cameras\",\n  \"version\": 1,\n";
  out += "  \"units\": \"metres\",\n  \"cameras\": [\n";
  for (int i = 0; i < rig.num_cameras(); ++i) {
    const Camera& c = rig.cameras[i];
    out += "    {\n";
    out += fmt::format("      \"name\": {},\n", json(c.name).dump());
    out += fmt::format("      \"width\": {},\n      \"height\": {},\n", c.width, c.height);
    out += fmt::format("      \"K\": {},\n", JsonArray(c.K));
    out += fmt::format("      \"dist\": {},\n", JsonArray(c.dist.transpose()));
    out += fmt::format("      \"R\": {},\n", JsonArray(c.R));
    out += fmt::format("      \"t\": {}\n", JsonArray(c.t.transpose()));
    out += i + 1 < rig.num_cameras() ? "    },\n" : "    }\n";
  }
  out += "  ]\n}\n";
  return out;
}

void WriteCamerasJson(const Rig& rig, const std::string& path) {
  std::string contents;
  try {
    contents = CamerasJsonToString(rig);
  } catch (const InputError& e) {
    throw InputError(path, 0, e.where().field, e.message());
  }
  WriteFileAtomically(path, contents);
}

// ---------------------------------------------------------------------------
// Dispatch

namespace {

bool EndsWith(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

// EasyMocap's pair: a YAML name holding "intri" or "extri" (any case).
// Returns the position of the word in the lower-cased name, or npos.
size_t PairWord(const std::string& lower_name, const char* word) { return lower_name.find(word); }

// The partner of an intri / extri file: the same name with the word swapped,
// the same extension first, then the other one.
std::string Partner(const fs::path& file, const char* from, const char* to) {
  const fs::path dir = file.parent_path();
  const std::string name = file.filename().string();
  const std::string ext = file.extension().string();
  std::string stem = file.stem().string();
  const size_t at = PairWord(ToLower(stem), from);
  SWARMCAP_CHECK(at != std::string::npos);
  // Keep the case of the original word's first letter ("Intri" -> "Extri").
  std::string swapped = to;
  if (stem[at] >= 'A' && stem[at] <= 'Z') swapped[0] = static_cast<char>(swapped[0] - 'a' + 'A');
  stem.replace(at, 5, swapped);
  for (const std::string& e : {ext, std::string(".yml"), std::string(".yaml")}) {
    const fs::path p = dir / (stem + e);
    if (fs::exists(p)) return p.string();
  }
  return (dir / (stem + ext)).string();
}

bool IsYamlName(const std::string& lower) { return EndsWith(lower, ".yml") || EndsWith(lower, ".yaml"); }

std::string FirstNonBlank(const std::string& text) {
  size_t p = 0;
  while (p < text.size()) {
    const size_t end = text.find('\n', p);
    std::string_view line = Trim(std::string_view(text).substr(p, end == std::string::npos ? std::string::npos : end - p));
    if (!line.empty() && line[0] != '#') return std::string(line);
    if (end == std::string::npos) break;
    p = end + 1;
  }
  return "";
}

Rig ReadFile(const std::string& path, CalibrationFormat* format) {
  const fs::path p(path);
  const std::string name = ToLower(p.filename().string());
  auto set = [&](CalibrationFormat f) {
    if (format) *format = f;
  };
  if (EndsWith(name, ".json")) {
    set(CalibrationFormat::kSwarmcapJson);
    return ReadCamerasJson(path);
  }
  if (EndsWith(name, ".toml")) {
    set(CalibrationFormat::kPose2SimToml);
    return ReadPose2SimToml(path);
  }
  if (EndsWith(name, ".qca") || EndsWith(name, ".qca.txt") || EndsWith(name, ".xml")) {
    set(CalibrationFormat::kQualisysQca);
    return ReadQualisysQca(path);
  }
  const std::string stem = ToLower(p.stem().string());
  if (IsYamlName(name)) {
    set(CalibrationFormat::kEasyMocapYaml);
    if (PairWord(stem, "intri") != std::string::npos) {
      return ReadEasyMocapCalibration(path, Partner(p, "intri", "extri"));
    }
    if (PairWord(stem, "extri") != std::string::npos) {
      return ReadEasyMocapCalibration(Partner(p, "extri", "intri"), path);
    }
    throw InputError(path, 0, "",
                     "an OpenCV YAML calibration is EasyMocap's pair of files whose names hold "
                     "'intri' and 'extri' (intri.yml + extri.yml, foo_intri.yml + foo_extri.yml); "
                     "or name both with --intri and --extri");
  }
  // Unknown name: look at the content.
  const std::string text = ReadFileToString(path);
  const std::string first = FirstNonBlank(text);
  if (StartsWith(first, "{")) {
    set(CalibrationFormat::kSwarmcapJson);
    return ParseCamerasJson(text, path);
  }
  if (StartsWith(first, "<")) {
    set(CalibrationFormat::kQualisysQca);
    return ParseQualisysQca(text, path);
  }
  if (StartsWith(first, "[")) {
    set(CalibrationFormat::kPose2SimToml);
    return ParsePose2SimToml(text, path);
  }
  throw InputError(path, 0, "",
                   "unknown calibration format: expected cameras.json, intri.yml + extri.yml, "
                   "a Pose2Sim .toml or a Qualisys .qca.txt");
}


// Every calibration in a folder: cameras.json, intri/extri pairs (by the
// intri file), *.toml, *.qca(.txt).
std::vector<std::string> Candidates(const fs::path& dir) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (!entry.is_regular_file(ec)) continue;
    const std::string name = ToLower(entry.path().filename().string());
    const std::string stem = ToLower(entry.path().stem().string());
    if (name == "cameras.json" || EndsWith(name, ".toml") || EndsWith(name, ".qca") ||
        EndsWith(name, ".qca.txt")) {
      out.push_back(entry.path().string());
    } else if (IsYamlName(name) && PairWord(stem, "intri") != std::string::npos) {
      out.push_back(entry.path().string());
    } else if (IsYamlName(name) && PairWord(stem, "extri") != std::string::npos &&
               !fs::exists(Partner(entry.path(), "extri", "intri"))) {
      out.push_back(entry.path().string());  // a lone extri: reading it names the missing intri
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string CandidateName(const std::string& path) {
  const fs::path p(path);
  const std::string stem = ToLower(p.stem().string());
  if (IsYamlName(ToLower(p.filename().string())) && PairWord(stem, "intri") != std::string::npos) {
    return p.filename().string() + " + " + fs::path(Partner(p, "intri", "extri")).filename().string();
  }
  return p.filename().string();
}

}  // namespace

Rig ReadCalibration(const std::string& path, CalibrationFormat* format) {
  std::error_code ec;
  if (!fs::is_directory(path, ec)) {
    if (!fs::exists(path, ec)) throw InputError(path, 0, "", "no such file or folder");
    return ReadFile(path, format);
  }
  const std::vector<std::string> found = Candidates(fs::path(path));
  if (found.size() == 1) return ReadFile(found.front(), format);
  if (found.size() > 1) {
    std::string list;
    for (const std::string& f : found) list += (list.empty() ? "" : ", ") + CandidateName(f);
    throw InputError(path, 0, "",
                     fmt::format("{} candidate calibrations in this folder ({}): name the one to read",
                                 found.size(), list));
  }
  throw InputError(path, 0, "",
                   "no calibration in this folder: expected cameras.json, intri.yml + extri.yml "
                   "(or foo_intri.yml + foo_extri.yml), one *.toml or one *.qca.txt");
}

bool CalibrationReadOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (!units.empty() && units != "m" && units != "mm") {
    return fail("--calibration-units must be m or mm, got '" + units + "'");
  }
  if (intri_path.empty() != extri_path.empty()) return fail("--intri and --extri go together: give both");
  if (error) error->clear();
  return true;
}

Rig ReadCalibrationChecked(const std::string& path, const CalibrationReadOptions& options,
                           CalibrationReport* report_out) {
  if (std::string why; !options.IsValid(&why)) throw UsageError(why);
  CalibrationReport report;
  Rig rig;
  if (!options.intri_path.empty()) {
    report.format = CalibrationFormat::kEasyMocapYaml;
    report.file = options.intri_path;
    rig = ReadEasyMocapCalibration(options.intri_path, options.extri_path);
  } else {
    report.file = path;
    rig = ReadCalibration(path, &report.format);
  }
  // The unit the reader assumed, in metres: QCA is read from millimetres.
  const bool fixed_unit =
      report.format == CalibrationFormat::kSwarmcapJson || report.format == CalibrationFormat::kQualisysQca;
  const double as_read_m_per_file_unit = report.format == CalibrationFormat::kQualisysQca ? 1e-3 : 1.0;
  const RigScale scale = MeasureRigScale(rig);
  const double scale_as_read = scale.Scale();  // metres if the format's unit is right
  const double file_scale = scale_as_read / as_read_m_per_file_unit;
  double factor = 1.0;  // applied to what was read
  if (!options.units.empty()) {
    report.metres_per_unit = options.units == "mm" ? 1e-3 : 1.0;
    factor = report.metres_per_unit / as_read_m_per_file_unit;
    report.units_source = "flag: --calibration-units " + options.units;
  } else if (fixed_unit || scale.num_cameras < 2) {
    report.metres_per_unit = as_read_m_per_file_unit;
    report.units_source = fixed_unit ? "format" : "format (one camera: scale not checked)";
  } else if (PlausibleSceneScaleM(file_scale)) {
    report.metres_per_unit = 1.0;
    report.units_source = fmt::format("guessed: m (cameras {:.2f} m from the volume)", file_scale);
  } else if (PlausibleSceneScaleM(file_scale * 1e-3)) {
    report.metres_per_unit = 1e-3;
    factor = 1e-3;
    report.units_source = fmt::format(
        "guessed: mm (read as metres the cameras would be {:.0f} m from the volume; "
        "--calibration-units m keeps metres)",
        file_scale);
  } else {
    throw InputError(report.file, 0, "units",
                     fmt::format("the cameras are {:.4g} file units from the capture volume, which is "
                                 "implausible in metres ({:.4g} m) and in millimetres ({:.4g} m): pass "
                                 "--calibration-units m|mm",
                                 file_scale, file_scale, file_scale * 1e-3));
  }
  if (factor != 1.0) ScaleRig(&rig, factor);
  const RigScale final_scale = MeasureRigScale(rig);
  report.scale_m = final_scale.Scale();
  report.has_volume = final_scale.has_volume;
  report.volume_center_m = final_scale.volume_center;
  if (final_scale.num_cameras >= 2 && !PlausibleSceneScaleM(report.scale_m)) {
    report.warnings.push_back(fmt::format(
        "implausible scene scale: the cameras are {:.4g} m from the {} ({}); check the units "
        "(--calibration-units m|mm)",
        report.scale_m, final_scale.has_volume ? "capture volume" : "other cameras", report.units_source));
  }
  for (std::string& w : VolumeVisibilityWarnings(rig, final_scale)) report.warnings.push_back(std::move(w));
  if (report_out) *report_out = std::move(report);
  return rig;
}

}  // namespace swarmcap
