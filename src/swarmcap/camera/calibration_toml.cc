// Pose2Sim / anipose calibration TOML (toml++).
#include <algorithm>
#include <cmath>
#include <vector>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "swarmcap/camera/calibration_internal.h"
#include "swarmcap/camera/calibration_io.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap {
namespace {

int LineOf(const toml::node& node) { return static_cast<int>(node.source().begin.line); }

class TomlCamera {
 public:
  TomlCamera(const std::string& file, const std::string& section, const toml::table& table)
      : file_(file), section_(section), table_(table) {}

  [[noreturn]] void Fail(const toml::node* node, const std::string& key, const std::string& message) const {
    throw InputError(file_, node ? LineOf(*node) : LineOf(table_), section_ + "." + key,
                     fmt::format("[{}]: {}", section_, message));
  }

  const toml::node& Require(const char* key, const char* what) const {
    const toml::node* node = table_.get(key);
    if (!node) Fail(nullptr, key, fmt::format("missing '{}' ({})", key, what));
    return *node;
  }

  double Number(const toml::node& node, const std::string& key) const {
    std::optional<double> v;
    if (node.is_floating_point() || node.is_integer()) v = node.value<double>();
    if (!v) Fail(&node, key, fmt::format("expected a number, got a {}", TypeName(node)));
    if (!std::isfinite(*v)) Fail(&node, key, "expected a finite number");
    return *v;
  }

  std::vector<double> Numbers(const toml::node& node, const std::string& key, size_t min_n,
                              size_t max_n) const {
    const toml::array* a = node.as_array();
    const std::string count = min_n == max_n ? std::to_string(min_n) : fmt::format("{} or {}", min_n, max_n);
    if (!a) Fail(&node, key, fmt::format("expected an array of {} numbers, got a {}", count, TypeName(node)));
    if (a->size() < min_n || a->size() > max_n) {
      Fail(&node, key, fmt::format("expected {} numbers, got {}", count, a->size()));
    }
    std::vector<double> out;
    for (size_t k = 0; k < a->size(); ++k) out.push_back(Number(*a->get(k), fmt::format("{}[{}]", key, k)));
    return out;
  }

  static const char* TypeName(const toml::node& node) {
    switch (node.type()) {
      case toml::node_type::table: return "table";
      case toml::node_type::array: return "array";
      case toml::node_type::string: return "string";
      case toml::node_type::integer: return "integer";
      case toml::node_type::floating_point: return "float";
      case toml::node_type::boolean: return "boolean";
      default: return "date/time";
    }
  }

  Camera Read() const {
    Camera c;
    c.name = section_;
    if (const toml::node* name = table_.get("name")) {
      if (const auto s = name->value<std::string>()) {
        c.name = *s;
      } else if (name->is_integer()) {
        c.name = std::to_string(*name->value<int64_t>());
      } else {
        Fail(name, "name", "expected a string");
      }
      if (c.name.empty()) Fail(name, "name", "empty camera name");
    }
    if (const toml::node* fisheye = table_.get("fisheye")) {
      const auto b = fisheye->value<bool>();
      if (!b) Fail(fisheye, "fisheye", "expected true or false");
      if (*b) Fail(fisheye, "fisheye", "fisheye cameras are not supported");
    }
    const toml::node& size = Require("size", "[width, height] in pixels");
    const std::vector<double> wh = Numbers(size, "size", 2, 2);
    for (double v : wh) {
      if (!(v >= 1.0 && v <= 1e6) || std::abs(v - std::round(v)) > 1e-9) {
        Fail(&size, "size", fmt::format("expected whole positive pixel counts, got [{}, {}]", wh[0], wh[1]));
      }
    }
    c.width = static_cast<int>(std::lround(wh[0]));
    c.height = static_cast<int>(std::lround(wh[1]));
    const toml::node& matrix = Require("matrix", "the 3x3 intrinsic matrix [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]");
    const toml::array* rows = matrix.as_array();
    if (!rows || rows->size() != 3) Fail(&matrix, "matrix", "expected 3 rows [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]");
    for (int r = 0; r < 3; ++r) {
      const std::vector<double> row = Numbers(*rows->get(r), fmt::format("matrix[{}]", r), 3, 3);
      for (int k = 0; k < 3; ++k) c.K(r, k) = row[k];
    }
    const toml::node& dist = Require("distortions", "[k1, k2, p1, p2]");
    const std::vector<double> d = Numbers(dist, "distortions", 4, 5);
    for (size_t k = 0; k < d.size(); ++k) c.dist[static_cast<int>(k)] = d[k];
    const std::vector<double> r = Numbers(Require("rotation", "a Rodrigues vector, world to camera"), "rotation", 3, 3);
    c.R = RodriguesToMatrix(Eigen::Vector3d(r[0], r[1], r[2]));
    const std::vector<double> t = Numbers(Require("translation", "metres, world to camera"), "translation", 3, 3);
    c.t = Eigen::Vector3d(t[0], t[1], t[2]);
    return c;
  }

 private:
  const std::string& file_;
  std::string section_;
  const toml::table& table_;
};

}  // namespace

Rig ParsePose2SimToml(const std::string& text, const std::string& file) {
  toml::table root;
  try {
    root = toml::parse(text, file);
  } catch (const toml::parse_error& e) {
    throw InputError(file, static_cast<int>(e.source().begin.line), "",
                     "invalid TOML: " + std::string(e.description()));
  }
  struct Section {
    int line;
    std::string key;
    const toml::table* table;
  };
  std::vector<Section> sections;
  for (const auto& [key, node] : root) {
    const toml::table* t = node.as_table();
    if (!t || key.str() == "metadata") continue;
    sections.push_back({static_cast<int>(key.source().begin.line), std::string(key.str()), t});
  }
  std::stable_sort(sections.begin(), sections.end(),
                   [](const Section& a, const Section& b) { return a.line < b.line; });
  if (sections.empty()) throw InputError(file, 0, "", "no camera tables ([cam_1], ...) in the file");
  Rig rig;
  for (const Section& s : sections) rig.cameras.push_back(TomlCamera(file, s.key, *s.table).Read());
  internal::ValidateRig(
      rig, file,
      [&](int i, const std::string& f) {
        static const std::pair<const char*, const char*> kKeys[] = {
            {"K", "matrix"}, {"dist", "distortions"}, {"R", "rotation"}, {"t", "translation"},
            {"width", "size"}, {"height", "size"}, {"name", "name"}};
        for (const auto& [from, to] : kKeys) {
          if (f == from) return sections[i].key + "." + to;
        }
        return sections[i].key + "." + f;
      },
      [&](int i) { return sections[i].line; });
  return rig;
}

Rig ReadPose2SimToml(const std::string& path) { return ParsePose2SimToml(ReadFileToString(path), path); }

}  // namespace swarmcap
