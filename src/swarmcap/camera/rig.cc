#include "swarmcap/camera/rig.h"

#include <algorithm>
#include <cmath>
#include <set>

#include <fmt/format.h>

#include "swarmcap/geometry/rotation.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap {

int Rig::FindCamera(const std::string& name) const {
  for (int i = 0; i < num_cameras(); ++i) {
    if (cameras[i].name == name) return i;
  }
  return -1;
}

bool Rig::IsValid(std::string* error) const {
  std::set<std::string> names;
  for (int i = 0; i < num_cameras(); ++i) {
    std::string why;
    if (!cameras[i].IsValid(&why)) {
      if (error) *error = fmt::format("camera {} ('{}'): {}", i, cameras[i].name, why);
      return false;
    }
    if (!names.insert(cameras[i].name).second) {
      if (error) *error = fmt::format("camera {}: name '{}' is repeated", i, cameras[i].name);
      return false;
    }
  }
  return true;
}

bool RigPreset::IsValid(std::string* error) const {
  auto fail = [&](const std::string& message) {
    if (error) *error = message;
    return false;
  };
  if (num_cameras < 1) return fail(fmt::format("num_cameras must be >= 1, got {}", num_cameras));
  if (width_px < 1 || height_px < 1) {
    return fail(fmt::format("image size must be positive, got {}x{}", width_px, height_px));
  }
  if (!(horizontal_fov_deg > 0.0 && horizontal_fov_deg < 180.0)) {
    return fail(fmt::format("horizontal_fov_deg must be in (0, 180), got {}", horizontal_fov_deg));
  }
  if (!(radius_m > 0.0) || !std::isfinite(radius_m)) {
    return fail(fmt::format("radius_m must be > 0, got {}", radius_m));
  }
  if (!std::isfinite(camera_height_m) || !volume_center.allFinite() ||
      !std::isfinite(first_angle_deg) || !dist.allFinite()) {
    return fail("camera_height_m, volume_center, first_angle_deg and dist must be finite");
  }
  return true;
}

Rig Pear16Rig(const RigPreset& options) {
  std::string error;
  if (!options.IsValid(&error)) throw UsageError("rig preset: " + error);
  const double f = 0.5 * options.width_px / std::tan(0.5 * DegToRad(options.horizontal_fov_deg));
  Eigen::Matrix3d K;
  K << f, 0.0, 0.5 * options.width_px, 0.0, f, 0.5 * options.height_px, 0.0, 0.0, 1.0;
  Rig rig;
  rig.cameras.reserve(options.num_cameras);
  for (int k = 0; k < options.num_cameras; ++k) {
    const double theta = DegToRad(options.first_angle_deg + 360.0 * k / options.num_cameras);
    Eigen::Vector3d centre = options.volume_center +
                             options.radius_m * Eigen::Vector3d(std::cos(theta), 0.0, std::sin(theta));
    centre.y() = options.camera_height_m;
    Camera c;
    c.name = fmt::format("cam{:02d}", k);
    c.width = options.width_px;
    c.height = options.height_px;
    c.K = K;
    c.dist = options.dist;
    c.R = LookAtRotation(centre, options.volume_center);
    c.t = -c.R * centre;
    rig.cameras.push_back(std::move(c));
  }
  return rig;
}

Rig SelectViews(const Rig& rig, const std::vector<int>& views) {
  Rig out;
  std::vector<bool> used(rig.cameras.size(), false);
  for (int v : views) {
    if (v < 0 || v >= rig.num_cameras()) {
      throw InputError("", 0, "views",
                       fmt::format("view {} is out of range: the rig has {} cameras (0..{})", v,
                                   rig.num_cameras(), rig.num_cameras() - 1));
    }
    if (used[v]) throw InputError("", 0, "views", fmt::format("view {} is listed twice", v));
    used[v] = true;
    out.cameras.push_back(rig.cameras[v]);
  }
  return out;
}

std::vector<int> ParseViewList(std::string_view text) {
  auto fail = [&](const std::string& why) -> UsageError {
    return UsageError(fmt::format("views {}: {}", QuoteInput(text), why));
  };
  auto parse_index = [&](std::string_view token) {
    token = Trim(token);
    if (token.empty()) throw fail("empty view id");
    long value = 0;
    for (char ch : token) {
      if (ch < '0' || ch > '9') {
        throw fail(fmt::format("expected a non-negative integer, got {}", QuoteInput(token)));
      }
      value = value * 10 + (ch - '0');
      if (value > 1000000) throw fail(fmt::format("view id '{}' is too large", token));
    }
    return static_cast<int>(value);
  };
  if (Trim(text).empty()) throw fail("empty view list");
  std::vector<int> views;
  std::set<int> seen;
  for (std::string_view item : SplitDelimited(text, ',')) {
    item = Trim(item);
    const size_t dash = item.find('-', 1);
    int first, last;
    if (dash != std::string_view::npos && !item.empty() && item[0] != '-') {
      first = parse_index(item.substr(0, dash));
      last = parse_index(item.substr(dash + 1));
      if (last < first) throw fail(fmt::format("range '{}' is decreasing", item));
      if (last - first > 100000) throw fail(fmt::format("range '{}' is too long", item));
    } else {
      first = last = parse_index(item);
    }
    for (int v = first; v <= last; ++v) {
      if (!seen.insert(v).second) throw fail(fmt::format("view {} is listed twice", v));
      views.push_back(v);
    }
  }
  return views;
}

namespace {

bool AllPointsVisible(const Rig& rig, const Eigen::Matrix3Xd& points, double margin_px) {
  for (const Camera& c : rig.cameras) {
    const CameraProjector projector(c);
    for (Eigen::Index i = 0; i < points.cols(); ++i) {
      Eigen::Vector2d px;
      if (!projector.Project(points.col(i), &px) || !c.InImage(px, margin_px)) return false;
    }
  }
  return true;
}

}  // namespace

RigPreset FitRigPresetToPoints(const RigPreset& options, const Eigen::Matrix3Xd& points_world,
                               double margin_px) {
  std::string error;
  if (!options.IsValid(&error)) throw UsageError("rig preset: " + error);
  if (points_world.cols() == 0) throw InputError("", 0, "points", "no points to fit the rig to");
  if (!points_world.allFinite()) throw InputError("", 0, "points", "non-finite point coordinates");
  const double half_side = 0.5 * std::min(options.width_px, options.height_px);
  if (!(margin_px >= 0.0 && margin_px < half_side)) {
    throw InputError("", 0, "margin_px",
                     fmt::format("must be in [0, {}) for a {}x{} image, got {}", half_side,
                                 options.width_px, options.height_px, margin_px));
  }
  RigPreset preset = options;
  const double y_min = points_world.row(1).minCoeff();
  const double y_max = points_world.row(1).maxCoeff();
  const double mid_y = 0.5 * (y_min + y_max);
  preset.volume_center = Eigen::Vector3d(points_world.row(0).mean(), mid_y, points_world.row(2).mean());
  preset.camera_height_m = mid_y;
  double extent = 0.0;
  for (Eigen::Index i = 0; i < points_world.cols(); ++i) {
    const double dx = points_world(0, i) - preset.volume_center.x();
    const double dz = points_world(2, i) - preset.volume_center.z();
    extent = std::max(extent, std::hypot(dx, dz));
  }
  extent = std::max(extent, 1e-3);
  auto visible = [&](double radius) {
    RigPreset p = preset;
    p.radius_m = radius;
    return AllPointsVisible(Pear16Rig(p), points_world, margin_px);
  };
  double lo = extent, hi = extent * 1.25;
  constexpr double kMaxRadiusM = 1e5;
  while (!visible(hi)) {
    lo = hi;
    hi *= 1.25;
    if (hi > kMaxRadiusM) {
      throw InputError("", 0, "points",
                       "no ring radius up to 100 km shows every point in every image");
    }
  }
  while (hi - lo > 1e-3) {
    const double mid = 0.5 * (lo + hi);
    if (visible(mid)) {
      hi = mid;
    } else {
      lo = mid;
    }
  }
  preset.radius_m = hi;
  return preset;
}

Rig FitRigToPoints(const RigPreset& options, const Eigen::Matrix3Xd& points_world,
                   double margin_px) {
  return Pear16Rig(FitRigPresetToPoints(options, points_world, margin_px));
}

}  // namespace swarmcap
