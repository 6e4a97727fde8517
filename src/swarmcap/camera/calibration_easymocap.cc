// EasyMocap's intri.yml / extri.yml (OpenCV FileStorage YAML).
#include <cmath>

#include <fmt/format.h>

#include "swarmcap/camera/calibration_internal.h"
#include "swarmcap/camera/calibration_io.h"
#include "swarmcap/camera/opencv_yaml.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap {
namespace {

using Kind = OpenCvYamlValue::Kind;

const OpenCvYamlValue& RequireMatrix(const OpenCvYaml& yaml, const std::string& key,
                                     const std::string& why) {
  const OpenCvYamlValue* v = yaml.Find(key);
  if (!v) throw InputError(yaml.file, 0, key, "missing (" + why + ")");
  if (v->kind != Kind::kMatrix) throw InputError(yaml.file, v->line, key, "expected an !!opencv-matrix");
  return *v;
}

void ExpectCount(const OpenCvYaml& yaml, const std::string& key, const OpenCvYamlValue& v,
                 size_t n, const char* what) {
  if (v.data.size() != n) {
    throw InputError(yaml.file, v.line, key,
                     fmt::format("expected {} ({} values), got a {}x{} matrix", what, n, v.rows, v.cols));
  }
}

// A scalar, a 1x1 matrix, or absent (returns false).
bool OptionalNumber(const OpenCvYaml& yaml, const std::string& key, double* out) {
  const OpenCvYamlValue* v = yaml.Find(key);
  if (!v) return false;
  if (v->kind == Kind::kScalar) {
    *out = ParseDouble(v->scalar, {yaml.file, v->line, key});
  } else if (v->kind == Kind::kMatrix && v->data.size() == 1) {
    *out = v->data[0];
  } else {
    throw InputError(yaml.file, v->line, key, "expected a single number");
  }
  return true;
}

// [w, h] as a flow list or a 2-element matrix, or absent (returns false).
bool OptionalSize(const OpenCvYaml& yaml, const std::string& key, double* w, double* h) {
  const OpenCvYamlValue* v = yaml.Find(key);
  if (!v) return false;
  if (v->kind == Kind::kList && v->items.size() == 2) {
    *w = ParseDouble(v->items[0], {yaml.file, v->line, key}, "a width in pixels");
    *h = ParseDouble(v->items[1], {yaml.file, v->line, key}, "a height in pixels");
  } else if (v->kind == Kind::kMatrix && v->data.size() == 2) {
    *w = v->data[0];
    *h = v->data[1];
  } else {
    throw InputError(yaml.file, v->line, key, "expected [width, height]");
  }
  return true;
}

int PixelCount(double x, const OpenCvYaml& yaml, const std::string& key, int line) {
  if (!(x >= 1.0 && x <= 1e6) || std::abs(x - std::round(x)) > 1e-9) {
    throw InputError(yaml.file, line, key, fmt::format("expected a positive whole number of pixels, got {}", x));
  }
  return static_cast<int>(std::lround(x));
}

std::vector<std::string> Names(const OpenCvYaml& yaml) {
  const OpenCvYamlValue* v = yaml.Find("names");
  if (!v) return {};
  if (v->kind == Kind::kScalar && !v->scalar.empty()) return {v->scalar};
  if (v->kind != Kind::kList) throw InputError(yaml.file, v->line, "names", "expected a list of camera names");
  for (const std::string& n : v->items) {
    if (n.empty()) throw InputError(yaml.file, v->line, "names", "empty camera name");
  }
  return v->items;
}

}  // namespace

Rig ParseEasyMocapCalibration(const std::string& intri_text, const std::string& intri_file,
                              const std::string& extri_text, const std::string& extri_file) {
  const OpenCvYaml intri = ParseOpenCvYaml(intri_text, intri_file);
  const OpenCvYaml extri = ParseOpenCvYaml(extri_text, extri_file);
  std::vector<std::string> names = Names(intri);
  if (names.empty()) names = Names(extri);
  if (names.empty()) {
    throw InputError(intri_file, 0, "names", "missing: the list of camera names (names: [ \"1\", ... ])");
  }
  Rig rig;
  for (const std::string& name : names) {
    Camera c;
    c.name = name;
    // Intrinsics.
    const std::string k_key = "K_" + name;
    const OpenCvYamlValue& k = RequireMatrix(intri, k_key, "the 3x3 intrinsic matrix of camera '" + name + "'");
    ExpectCount(intri, k_key, k, 9, "a 3x3 matrix");
    for (int a = 0; a < 9; ++a) c.K(a / 3, a % 3) = k.data[a];
    const std::string d_key = "dist_" + name;
    const OpenCvYamlValue& d = RequireMatrix(intri, d_key, "the distortion of camera '" + name + "'");
    if (d.data.size() < 4) {
      throw InputError(intri_file, d.line, d_key,
                       fmt::format("expected 4 or 5 coefficients k1 k2 p1 p2 [k3], got {}", d.data.size()));
    }
    for (size_t a = 5; a < d.data.size(); ++a) {
      if (d.data[a] != 0.0) {
        throw InputError(intri_file, d.line, d_key,
                         "only the 5-coefficient model k1 k2 p1 p2 k3 is supported (coefficient " +
                             std::to_string(a + 1) + " is not 0)");
      }
    }
    for (size_t a = 0; a < 5 && a < d.data.size(); ++a) c.dist[static_cast<int>(a)] = d.data[a];
    // Image size.
    double w = 0, h = 0;
    const int k_line = k.line;
    const bool has_w = OptionalNumber(intri, "W_" + name, &w);
    const bool has_h = OptionalNumber(intri, "H_" + name, &h);
    if (has_w || has_h) {
      if (!has_w || !has_h) {
        throw InputError(intri_file, k_line, "W_" + name, "W_ and H_ must be given together");
      }
      c.width = PixelCount(w, intri, "W_" + name, intri.Find("W_" + name)->line);
      c.height = PixelCount(h, intri, "H_" + name, intri.Find("H_" + name)->line);
    } else if (OptionalSize(intri, "image_size_" + name, &w, &h) ||
               OptionalSize(intri, "image_size", &w, &h)) {
      const std::string key = intri.Find("image_size_" + name) ? "image_size_" + name : "image_size";
      c.width = PixelCount(w, intri, key, intri.Find(key)->line);
      c.height = PixelCount(h, intri, key, intri.Find(key)->line);
    } else {
      c.width = static_cast<int>(std::lround(2.0 * c.K(0, 2)));
      c.height = static_cast<int>(std::lround(2.0 * c.K(1, 2)));
    }
    // Extrinsics.
    const std::string r_key = "R_" + name, rot_key = "Rot_" + name, t_key = "T_" + name;
    const OpenCvYamlValue* rvec = extri.Find(r_key);
    const OpenCvYamlValue* rot = extri.Find(rot_key);
    if (!rvec && !rot) {
      throw InputError(extri_file, 0, r_key,
                       "missing: the rotation of camera '" + name + "' (R_ Rodrigues or Rot_ 3x3)");
    }
    Eigen::Matrix3d rot_m;
    if (rot) {
      const OpenCvYamlValue& m = RequireMatrix(extri, rot_key, "");
      ExpectCount(extri, rot_key, m, 9, "a 3x3 rotation matrix");
      for (int a = 0; a < 9; ++a) rot_m(a / 3, a % 3) = m.data[a];
    }
    if (rvec) {
      const OpenCvYamlValue& m = RequireMatrix(extri, r_key, "");
      ExpectCount(extri, r_key, m, 3, "a 3x1 Rodrigues vector");
      c.R = RodriguesToMatrix(Eigen::Vector3d(m.data[0], m.data[1], m.data[2]));
      if (rot && (rot_m - c.R).cwiseAbs().maxCoeff() > 1e-4) {
        throw InputError(extri_file, rot->line, rot_key,
                         fmt::format("disagrees with {} (max difference {:.3g})", r_key,
                                     (rot_m - c.R).cwiseAbs().maxCoeff()));
      }
    } else {
      const double off = (rot_m.transpose() * rot_m - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
      if (!(off <= 1e-4) || !(rot_m.determinant() > 0.0)) {
        throw InputError(extri_file, rot->line, rot_key,
                         fmt::format("camera '{}': not a rotation matrix (|R^T R - I| = {:.3g}, det = {:.6g})",
                                     name, off, rot_m.determinant()));
      }
      c.R = internal::NearestRotation(rot_m);
    }
    const OpenCvYamlValue& t = RequireMatrix(extri, t_key, "the translation of camera '" + name + "'");
    ExpectCount(extri, t_key, t, 3, "a 3x1 translation in metres");
    c.t = Eigen::Vector3d(t.data[0], t.data[1], t.data[2]);
    rig.cameras.push_back(std::move(c));
  }
  // Intrinsic problems are reported against intri.yml, pose problems against extri.yml.
  const auto is_pose = [](const std::string& f) { return f == "R" || f == "t"; };
  std::string error;
  for (int i = 0; i < rig.num_cameras(); ++i) {
    std::string field;
    if (!rig.cameras[i].IsValid(&error, &field)) {
      const std::string& n = names[i];
      const std::string key = field == "K" ? "K_" + n : field == "dist" ? "dist_" + n
                              : field == "R" ? (extri.Find("R_" + n) ? "R_" + n : "Rot_" + n)
                              : field == "t" ? "T_" + n : field == "width" ? "W_" + n : "H_" + n;
      const OpenCvYaml& yaml = is_pose(field) ? extri : intri;
      const OpenCvYamlValue* v = yaml.Find(key);
      throw InputError(yaml.file, v ? v->line : 0, key, fmt::format("camera '{}': {}", n, error));
    }
  }
  internal::ValidateRig(
      rig, intri_file, [](int, const std::string&) { return std::string("names"); },
      [&](int) { return intri.Find("names") ? intri.Find("names")->line : 0; });
  return rig;
}

Rig ReadEasyMocapCalibration(const std::string& intri_path, const std::string& extri_path) {
  return ParseEasyMocapCalibration(ReadFileToString(intri_path), intri_path,
                                   ReadFileToString(extri_path), extri_path);
}

}  // namespace swarmcap
