#include "swarmcap/view/viewer.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>

#include <Eigen/Dense>
#include <fmt/core.h>

#include "swarmcap/body/markers.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap::view {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// A length in stored units (scale_m each).
json Units(double metres, double scale_m) { return static_cast<long long>(std::llround(metres / scale_m)); }

json UnitsVector(const Eigen::Vector3d& p, double scale_m) {
  return json::array({Units(p.x(), scale_m), Units(p.y(), scale_m), Units(p.z(), scale_m)});
}

// One frame of markers: 3 x kNumMarkers values (x, y, z per marker), null
// for an absent marker.
json MarkerFrame(const Eigen::Matrix3Xd& m, double scale_m) {
  json out = json::array();
  for (int k = 0; k < kNumMarkers; ++k) {
    const bool present = m.col(k).allFinite();
    for (int c = 0; c < 3; ++c) out.push_back(present ? Units(m(c, k), scale_m) : json(nullptr));
  }
  return out;
}

// Every take frame: a marker frame, or null where the track has none.
json MarkerFrames(const MarkerTrack& track, int num_frames, double scale_m) {
  json out = json::array();
  std::vector<int> index(num_frames, -1);
  for (int i = 0; i < track.size(); ++i) {
    SWARMCAP_CHECK(track.frames[i] >= 0 && track.frames[i] < num_frames);
    index[track.frames[i]] = i;
  }
  for (int f = 0; f < num_frames; ++f) {
    out.push_back(index[f] < 0 ? json(nullptr) : MarkerFrame(track.positions[index[f]], scale_m));
  }
  return out;
}

// The mean of every present marker of the tracks; false when there is none.
bool MarkerCentroid(const std::vector<const MarkerTrack*>& tracks, Eigen::Vector3d* centre, double* min_y) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  long n = 0;
  for (const MarkerTrack* t : tracks) {
    if (t == nullptr) continue;
    for (const Eigen::Matrix3Xd& m : t->positions) {
      for (int k = 0; k < m.cols(); ++k) {
        if (!m.col(k).allFinite()) continue;
        sum += m.col(k);
        *min_y = std::min(*min_y, m(1, k));
        ++n;
      }
    }
  }
  if (n == 0) return false;
  *centre = sum / static_cast<double>(n);
  return true;
}

// The point closest (least squares) to every camera's optical axis: where a
// rig looks. The mean of the centres when the axes are (nearly) parallel.
Eigen::Vector3d RigFocus(const Rig& rig) {
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero(), mean = Eigen::Vector3d::Zero();
  for (const Camera& c : rig.cameras) {
    const Eigen::Vector3d d = c.ViewDirection().normalized();
    const Eigen::Matrix3d p = Eigen::Matrix3d::Identity() - d * d.transpose();
    a += p;
    b += p * c.Center();
    mean += c.Center();
  }
  if (rig.cameras.empty()) return Eigen::Vector3d(0, 1, 0);
  mean /= static_cast<double>(rig.cameras.size());
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(a);
  const Eigen::Vector3d s = svd.singularValues();
  if (s[2] < 1e-6 * std::max(1.0, s[0])) return mean;
  return a.ldlt().solve(b);
}

// The world direction of the ray through a distorted pixel (unit length).
Eigen::Vector3d PixelRay(const Camera& camera, const Eigen::Vector2d& px) {
  const Eigen::Vector2d u = camera.Undistort(px);
  const double y = (u.y() - camera.K(1, 2)) / camera.K(1, 1);
  const double x = (u.x() - camera.K(0, 2) - camera.K(0, 1) * y) / camera.K(0, 0);
  return (camera.R.transpose() * Eigen::Vector3d(x, y, 1.0)).normalized();
}

void ReplaceOnce(std::string* text, std::string_view placeholder, std::string_view value) {
  const size_t at = text->find(placeholder);
  SWARMCAP_CHECK_MSG(at != std::string::npos, fmt::format("page template lacks {}", placeholder));
  SWARMCAP_CHECK_MSG(text->find(placeholder, at + 1) == std::string::npos,
                     fmt::format("page template has {} twice", placeholder));
  text->replace(at, placeholder.size(), value);
}

std::string Base64(std::string_view in) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(in[i]) << 16) | (static_cast<unsigned char>(in[i + 1]) << 8) |
                       static_cast<unsigned char>(in[i + 2]);
    for (int s = 18; s >= 0; s -= 6) out.push_back(kAlphabet[(v >> s) & 63]);
  }
  if (i < in.size()) {
    unsigned v = static_cast<unsigned char>(in[i]) << 16;
    if (i + 1 < in.size()) v |= static_cast<unsigned char>(in[i + 1]) << 8;
    out.push_back(kAlphabet[(v >> 18) & 63]);
    out.push_back(kAlphabet[(v >> 12) & 63]);
    out.push_back(i + 1 < in.size() ? kAlphabet[(v >> 6) & 63] : '=');
    out.push_back('=');
  }
  return out;
}

std::string DataUrl(std::string_view js) { return "data:text/javascript;base64," + Base64(js); }

// Text that goes inside an HTML <script> element: "</" becomes "<\/" (the
// same string in JSON and in JavaScript string literals), so that no
// "</script>" in a camera name or path ends the element.
std::string ScriptSafe(std::string text) {
  for (size_t at = text.find("</"); at != std::string::npos; at = text.find("</", at + 3)) text.insert(at + 1, "\\");
  return text;
}

std::string HtmlEscape(std::string_view s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out.push_back(c);
    }
  }
  return out;
}

}  // namespace

FrameQuality ReadFrameQualityCsv(const std::string& path, int num_frames) {
  const std::vector<std::string> lines = SplitLines(ReadFileToString(path));
  size_t first = 0;
  while (first < lines.size() && Trim(lines[first]).empty()) ++first;
  if (first == lines.size()) throw InputError(path, 1, "frame", "empty file, expected a header with a 'frame' column");
  std::map<std::string, int, std::less<>> column;
  const std::vector<std::string_view> header = SplitDelimited(lines[first], ',');
  for (int c = 0; c < static_cast<int>(header.size()); ++c) {
    const std::string name(Trim(header[c]));
    if (!column.emplace(name, c).second) {
      throw InputError(path, static_cast<int>(first) + 1, name, "column appears twice in the header");
    }
  }
  auto find = [&](const char* name) {
    const auto it = column.find(name);
    return it == column.end() ? -1 : it->second;
  };
  const int frame_col = find("frame"), fitness_col = find("fitness"), status_col = find("status");
  if (frame_col < 0) throw InputError(path, static_cast<int>(first) + 1, "frame", "header has no 'frame' column");
  FrameQuality q;
  q.has_fitness = fitness_col >= 0;
  q.has_status = status_col >= 0;
  q.fitness.assign(num_frames, std::numeric_limits<double>::quiet_NaN());
  q.status.assign(num_frames, "");
  std::vector<bool> seen(num_frames, false);
  for (size_t i = first + 1; i < lines.size(); ++i) {
    if (Trim(lines[i]).empty()) continue;
    const int line = static_cast<int>(i) + 1;
    const std::vector<std::string_view> f = SplitDelimited(lines[i], ',');
    if (f.size() != header.size()) {
      throw InputError(path, line, "", fmt::format("expected {} fields, got {}", header.size(), f.size()));
    }
    const long frame = ParseInt(Trim(f[frame_col]), {path, line, "frame"}, "a frame id");
    if (frame < 0 || frame >= num_frames) {
      throw InputError(path, line, "frame", fmt::format("frame {} is outside the take's 0..{}", frame, num_frames - 1));
    }
    if (seen[frame]) throw InputError(path, line, "frame", fmt::format("frame {} appears twice", frame));
    seen[frame] = true;
    if (q.has_fitness) {
      q.fitness[frame] = ParseDouble(Trim(f[fitness_col]), {path, line, "fitness"}, "a number", true);
    }
    if (q.has_status) q.status[frame] = std::string(Trim(f[status_col]));
  }
  return q;
}

bool ViewerOptions::IsValid(std::string* error) const {
  auto fail = [error](const std::string& m) {
    if (error != nullptr) *error = m;
    return false;
  };
  if (!(scale_m > 0.0) || !std::isfinite(scale_m)) return fail("ViewerOptions: scale_m must be > 0");
  if (!(ray_length_factor > 0.0) || !std::isfinite(ray_length_factor)) {
    return fail("ViewerOptions: ray_length_factor must be > 0");
  }
  if (!(frustum_depth_factor > 0.0) || !std::isfinite(frustum_depth_factor)) {
    return fail("ViewerOptions: frustum_depth_factor must be > 0");
  }
  return true;
}

json BuildViewerData(const ViewerInput& input, const ViewerOptions& options) {
  std::string error;
  SWARMCAP_CHECK_MSG(options.IsValid(&error), error);
  SWARMCAP_CHECK(input.take != nullptr);
  const Take& take = *input.take;
  const int n = take.info.num_frames;
  const double s = options.scale_m;
  const MarkerTrack* truth = take.truth ? &*take.truth : nullptr;

  // Where the scene is: the markers' centroid, else where the rig looks.
  Eigen::Vector3d centre;
  double min_y = 0.0;
  if (!MarkerCentroid({input.estimate, truth}, &centre, &min_y)) centre = RigFocus(take.rig);
  double radius = 0.0;
  for (const Camera& c : take.rig.cameras) radius = std::max(radius, (c.Center() - centre).norm());
  if (!(radius > 0.0)) radius = 2.0;

  json d;
  d["format"] = kViewerFormat;
  d["version"] = kViewerVersion;
  d["take"] = input.take_label;
  d["estimate"] = input.estimate != nullptr ? json(input.estimate_label) : json(nullptr);
  d["fps"] = take.info.fps;
  d["frames"] = n;
  d["views"] = take.info.views;
  d["scale_m"] = s;
  d["marker_names"] = json::array();
  for (std::string_view m : kMarkerNames) d["marker_names"].push_back(std::string(m));
  d["bones"] = json::array();
  for (const auto& [a, b] : kSkeletonBones) d["bones"].push_back({a, b});
  d["centre"] = UnitsVector(centre, s);
  d["radius"] = Units(radius, s);
  d["floor_y"] = Units(std::min(0.0, min_y), s);

  std::vector<double> ray_length;
  d["cameras"] = json::array();
  for (const Camera& c : take.rig.cameras) {
    const double dist = std::max((c.Center() - centre).norm(), 1e-3);
    ray_length.push_back(options.ray_length_factor * dist);
    const double depth = options.frustum_depth_factor * dist;
    json corners = json::array();
    const double w = c.width, h = c.height;
    for (const Eigen::Vector2d& px : {Eigen::Vector2d(0, 0), Eigen::Vector2d(w, 0), Eigen::Vector2d(w, h),
                                      Eigen::Vector2d(0, h)}) {
      const Eigen::Vector3d ray = PixelRay(c, px);
      // The corner on the plane z_cam = depth.
      const double along = ray.dot(c.ViewDirection().normalized());
      const Eigen::Vector3d p = c.Center() + ray * (depth / std::max(along, 1e-6));
      for (int k = 0; k < 3; ++k) corners.push_back(Units(p[k], s));
    }
    d["cameras"].push_back({{"name", c.name},
                            {"width", c.width},
                            {"height", c.height},
                            {"centre", UnitsVector(c.Center(), s)},
                            {"corners", corners}});
  }

  // Rays: per frame, per view, the far ends (x, y, z, ...) of the rays.
  json rays = json::array();
  const int views = static_cast<int>(take.rig.cameras.size());
  for (int f = 0; f < n; ++f) {
    json frame = json::array();
    for (int v = 0; v < views; ++v) {
      json ends = json::array();
      if (f < take.detections.num_frames() && v < take.detections.num_views()) {
        const Eigen::Matrix2Xd& px = take.detections.At(f, v);
        const Camera& c = take.rig.cameras[v];
        for (int k = 0; k < px.cols(); ++k) {
          const Eigen::Vector3d end = c.Center() + ray_length[v] * PixelRay(c, px.col(k));
          for (int a = 0; a < 3; ++a) ends.push_back(Units(end[a], s));
        }
      }
      frame.push_back(std::move(ends));
    }
    rays.push_back(std::move(frame));
  }
  d["rays"] = std::move(rays);

  d["estimate_markers"] = input.estimate != nullptr ? MarkerFrames(*input.estimate, n, s) : json(nullptr);
  d["truth_markers"] = truth != nullptr ? MarkerFrames(*truth, n, s) : json(nullptr);

  d["fitness"] = nullptr;
  d["status"] = nullptr;
  if (input.quality != nullptr) {
    const FrameQuality& q = *input.quality;
    SWARMCAP_CHECK(static_cast<int>(q.fitness.size()) == n && static_cast<int>(q.status.size()) == n);
    if (q.has_fitness) {
      json fit = json::array();
      for (double x : q.fitness) fit.push_back(std::isfinite(x) ? json(x) : json(nullptr));
      d["fitness"] = std::move(fit);
    }
    if (q.has_status) {
      json st = json::array();
      for (const std::string& x : q.status) st.push_back(x.empty() ? json(nullptr) : json(x));
      d["status"] = std::move(st);
    }
  }
  return d;
}

std::string MakeViewerPage(const json& data, const PageAssets& assets) {
  // three.module.js imports './three.core.js', which cannot resolve against
  // a data: URL; it imports the bare name 'three/core' instead, which the
  // import map resolves.
  std::string module(assets.three_module_js);
  int replaced = 0;
  for (const char* quote : {"'", "\""}) {
    const std::string from = std::string(quote) + "./three.core.js" + quote;
    const std::string to = std::string(quote) + "three/core" + quote;
    for (size_t at = module.find(from); at != std::string::npos; at = module.find(from, at + to.size())) {
      module.replace(at, from.size(), to);
      ++replaced;
    }
  }
  SWARMCAP_CHECK_MSG(replaced > 0 || assets.three_core_js.empty(),
                     "three.module.js does not import './three.core.js': a three.js layout this page does not know");
  const json import_map = {{"imports",
                            {{"three", DataUrl(module)},
                             {"three/core", DataUrl(assets.three_core_js)},
                             {"three/addons/controls/OrbitControls.js", DataUrl(assets.orbit_controls_js)}}}};
  SWARMCAP_CHECK_MSG(assets.app_js.find("</script") == std::string_view::npos, "app.js holds </script");

  std::string page(assets.page_html);
  SWARMCAP_CHECK_MSG(page.find(kPageGeneratorTag) != std::string::npos, "page template lacks the generator tag");
  std::string title = "swarmcap view";
  if (data.contains("take") && data["take"].is_string()) title += ": " + data["take"].get<std::string>();
  json with_version = data;
  with_version["three_version"] = std::string(assets.three_version);
  // The template is cut at @APP@ before anything is put in, so that no value
  // (a path, the app's text) is ever searched for placeholders.
  const size_t app_at = page.find("@APP@");
  SWARMCAP_CHECK_MSG(app_at != std::string::npos && page.find("@APP@", app_at + 1) == std::string::npos,
                     "page template needs @APP@ exactly once");
  std::string head = page.substr(0, app_at);
  const std::string tail = page.substr(app_at + 5);
  const size_t data_at = head.find("@DATA@");
  SWARMCAP_CHECK_MSG(data_at != std::string::npos, "page template needs @DATA@ before @APP@");
  std::string before_data = head.substr(0, data_at);
  const std::string after_data = head.substr(data_at + 6);
  ReplaceOnce(&before_data, "@IMPORTMAP@", import_map.dump());  // base64: no '@' in it
  ReplaceOnce(&before_data, "@TITLE@", HtmlEscape(title));
  return before_data + ScriptSafe(with_version.dump()) + after_data + std::string(assets.app_js) + tail;
}

bool IsViewerPage(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::string start(4096, '\0');
  in.read(start.data(), static_cast<std::streamsize>(start.size()));
  start.resize(static_cast<size_t>(in.gcount()));
  return start.find(kPageGeneratorTag) != std::string::npos;
}

void WriteViewerFolder(const std::string& dir, const std::string& page, const OutputRule& rule) {
  OutputFolder out(dir, rule);
  WriteFileAtomically(out.Path("index.html"), page);
  out.Commit();
}

}  // namespace swarmcap::view
