#include "swarmcap/viz/draw.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <fmt/core.h>
#include <opencv2/imgproc.hpp>

#include "swarmcap/util/error.h"

namespace swarmcap::viz {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Sub-pixel precision of OpenCV's line drawing: coordinates carry 4
// fractional bits.
constexpr int kShift = 4;
constexpr double kShiftScale = 16.0;
// A projected end point farther than this from the image (in image sizes)
// makes its bone skipped: it would overflow the fixed-point coordinates and
// is meaningless anyway (a marker almost in the camera's plane).
constexpr double kFarFactor = 20.0;

bool Finite(const Eigen::Vector2d& p) { return std::isfinite(p.x()) && std::isfinite(p.y()); }

bool Near(const Eigen::Vector2d& p, int width, int height) {
  return Finite(p) && std::abs(p.x()) < kFarFactor * width && std::abs(p.y()) < kFarFactor * height;
}

cv::Point Fixed(const Eigen::Vector2d& p) {
  return {static_cast<int>(std::lround(p.x() * kShiftScale)), static_cast<int>(std::lround(p.y() * kShiftScale))};
}

cv::Point Pixel(const Eigen::Vector2d& p) {
  return {static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y()))};
}

bool MarkerPresent(const Eigen::Matrix3Xd& x, int m) { return x.col(m).allFinite(); }

// Bones (anti-aliased, sub-pixel) and joint dots (exact colour) of one
// projected skeleton.
void DrawStick(cv::Mat& image, const Eigen::Matrix2Xd& px, const cv::Scalar& color, int thickness,
               int joint_radius) {
  for (const auto& [a, b] : kSkeletonBones) {
    const Eigen::Vector2d pa = px.col(a), pb = px.col(b);
    if (!Near(pa, image.cols, image.rows) || !Near(pb, image.cols, image.rows)) continue;
    cv::line(image, Fixed(pa), Fixed(pb), color, thickness, cv::LINE_AA, kShift);
  }
  if (joint_radius <= 0) return;
  for (int m = 0; m < px.cols(); ++m) {
    const Eigen::Vector2d p = px.col(m);
    if (!Near(p, image.cols, image.rows)) continue;
    cv::circle(image, Pixel(p), joint_radius, color, cv::FILLED, cv::LINE_8);
  }
}

std::string ErrorText(double mean_error_mm) {
  if (!std::isfinite(mean_error_mm)) return "E = n/a";
  return fmt::format("E = {:.2f} mm", mean_error_mm);
}

std::string TitleText(const Caption& c) {
  if (c.view < 0) return fmt::format("frame {}  3-D view", c.frame);
  if (c.view_name.empty()) return fmt::format("frame {}  view {}", c.frame, c.view);
  return fmt::format("frame {}  view {} ({})", c.frame, c.view, c.view_name);
}

// One legend row: a sample of the mark, then its label.
struct LegendRow {
  enum Kind { kText, kLine, kCircle } kind = kText;
  std::string text;
  cv::Scalar color;
  int thickness = 1;
};

// A legend box in the top-left corner, filled with `box` and framed with
// `frame`; text in `text_color`.
void DrawLegend(cv::Mat& image, const std::vector<LegendRow>& rows, const cv::Scalar& box,
                const cv::Scalar& frame, const cv::Scalar& text_color, double font_scale) {
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  int baseline = 0;
  const cv::Size glyph = cv::getTextSize("Ag", font, font_scale, 1, &baseline);
  const int row_h = glyph.height + baseline + 6;
  const int sample_w = 28;
  const int pad = 6;
  int width = 0;
  for (const LegendRow& r : rows) {
    const int w = cv::getTextSize(r.text, font, font_scale, 1, &baseline).width;
    width = std::max(width, r.kind == LegendRow::kText ? w : sample_w + 6 + w);
  }
  const cv::Rect rect(4, 4, width + 2 * pad, static_cast<int>(rows.size()) * row_h + pad);
  cv::rectangle(image, rect, box, cv::FILLED);
  cv::rectangle(image, rect, frame, 1);
  int y = rect.y + pad / 2;
  for (const LegendRow& r : rows) {
    const int text_y = y + glyph.height + 3;
    const int mid_y = y + row_h / 2;
    int x = rect.x + pad;
    if (r.kind == LegendRow::kLine) {
      cv::line(image, {x, mid_y}, {x + sample_w, mid_y}, r.color, r.thickness, cv::LINE_AA);
      x += sample_w + 6;
    } else if (r.kind == LegendRow::kCircle) {
      cv::circle(image, {x + sample_w / 2, mid_y}, std::min(r.thickness, row_h / 2 - 1), r.color, 1, cv::LINE_AA);
      x += sample_w + 6;
    }
    cv::putText(image, r.text, {x, text_y}, font, font_scale, text_color, 1, cv::LINE_AA);
    y += row_h;
  }
}

}  // namespace

bool DrawStyle::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (truth_thickness_px < 1) return fail("truth_thickness_px must be >= 1");
  if (estimate_thickness_px < 1) return fail("estimate_thickness_px must be >= 1");
  if (joint_radius_px < 0) return fail("joint_radius_px must be >= 0");
  if (detection_radius_px < 1) return fail("detection_radius_px must be >= 1");
  if (!(font_scale > 0) || !std::isfinite(font_scale)) return fail("font_scale must be > 0");
  return true;
}

bool SceneCamera::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (width < 16 || height < 16 || width > 8192 || height > 8192) return fail("width and height must be in [16, 8192]");
  if (!(vertical_fov_deg > 0 && vertical_fov_deg < 180)) return fail("vertical_fov_deg must be in (0, 180)");
  if (!std::isfinite(azimuth_deg)) return fail("azimuth_deg must be finite");
  if (!(elevation_deg > -90 && elevation_deg < 90)) return fail("elevation_deg must be in (-90, 90)");
  if (!(distance_m > 0) || !std::isfinite(distance_m)) return fail("distance_m must be > 0");
  if (!(grid_step_m > 0) || !std::isfinite(grid_step_m)) return fail("grid_step_m must be > 0");
  if (!(grid_half_extent_m > 0) || !std::isfinite(grid_half_extent_m)) return fail("grid_half_extent_m must be > 0");
  if (grid_half_extent_m / grid_step_m > 1000) return fail("grid has more than 2000 lines per axis");
  return true;
}

Camera SceneCamera::MakeCamera(const Eigen::Vector3d& target) const {
  const double az = azimuth_deg * kPi / 180.0, el = elevation_deg * kPi / 180.0;
  const Eigen::Vector3d dir(std::sin(az) * std::cos(el), std::sin(el), std::cos(az) * std::cos(el));
  const Eigen::Vector3d centre = target + distance_m * dir;
  Camera c;
  c.name = "scene";
  c.width = width;
  c.height = height;
  const double f = 0.5 * height / std::tan(0.5 * vertical_fov_deg * kPi / 180.0);
  c.K << f, 0, 0.5 * (width - 1), 0, f, 0.5 * (height - 1), 0, 0, 1;
  c.R = LookAtRotation(centre, target, Eigen::Vector3d::UnitY());
  c.t = -c.R * centre;
  return c;
}

Eigen::Vector3d SceneTarget(const Eigen::Matrix3Xd* truth, const Eigen::Matrix3Xd* estimate) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (const Eigen::Matrix3Xd* x : {truth, estimate}) {
    if (!x) continue;
    for (int m = 0; m < x->cols(); ++m) {
      if (!MarkerPresent(*x, m)) continue;
      sum += x->col(m);
      ++n;
    }
  }
  return n ? Eigen::Vector3d(sum / n) : Eigen::Vector3d(0, 1, 0);
}

Eigen::Matrix2Xd ProjectSkeleton(const Camera& camera, const Eigen::Matrix3Xd& markers) {
  Eigen::Matrix2Xd px(2, markers.cols());
  px.setConstant(std::numeric_limits<double>::quiet_NaN());
  for (int m = 0; m < markers.cols(); ++m) {
    if (!MarkerPresent(markers, m)) continue;
    Eigen::Vector2d p;
    if (camera.Project(markers.col(m), &p)) px.col(m) = p;
  }
  return px;
}

cv::Mat DrawCameraView(const Camera& camera, const Eigen::Matrix2Xd& detections, const Eigen::Matrix3Xd* truth,
                       const Eigen::Matrix3Xd* estimate, const Caption& caption, const DrawStyle& style) {
  std::string error;
  SWARMCAP_CHECK_MSG(style.IsValid(&error), error);
  SWARMCAP_CHECK(camera.width > 0 && camera.height > 0);
  SWARMCAP_CHECK(!truth || truth->cols() == kNumMarkers);
  SWARMCAP_CHECK(!estimate || estimate->cols() == kNumMarkers);
  cv::Mat image(camera.height, camera.width, CV_8UC3, style.view_background);
  for (int i = 0; i < detections.cols(); ++i) {
    const Eigen::Vector2d d = detections.col(i);
    if (!Near(d, image.cols, image.rows)) continue;
    cv::circle(image, Fixed(d), style.detection_radius_px * static_cast<int>(kShiftScale), style.view_detection, 1,
               cv::LINE_AA, kShift);
  }
  if (estimate) {
    DrawStick(image, ProjectSkeleton(camera, *estimate), style.view_estimate, style.estimate_thickness_px,
              style.joint_radius_px + 1);
  }
  if (truth) {
    DrawStick(image, ProjectSkeleton(camera, *truth), style.view_truth, style.truth_thickness_px,
              style.joint_radius_px);
  }
  std::vector<LegendRow> rows;
  rows.push_back({LegendRow::kText, TitleText(caption), {}, 1});
  rows.push_back({LegendRow::kText, ErrorText(caption.mean_error_mm), {}, 1});
  if (truth) rows.push_back({LegendRow::kLine, "truth", style.view_truth, style.truth_thickness_px});
  if (estimate) rows.push_back({LegendRow::kLine, "estimate", style.view_estimate, style.estimate_thickness_px});
  rows.push_back({LegendRow::kCircle, fmt::format("detections ({})", detections.cols()), style.view_detection,
                  style.detection_radius_px});
  DrawLegend(image, rows, cv::Scalar(0, 0, 0), cv::Scalar(128, 128, 128), style.view_text, style.font_scale);
  return image;
}

cv::Mat DrawScene(const Eigen::Matrix3Xd* truth, const Eigen::Matrix3Xd* estimate, const Caption& caption,
                  const SceneCamera& scene, const DrawStyle& style) {
  std::string error;
  SWARMCAP_CHECK_MSG(style.IsValid(&error), error);
  SWARMCAP_CHECK_MSG(scene.IsValid(&error), error);
  SWARMCAP_CHECK(!truth || truth->cols() == kNumMarkers);
  SWARMCAP_CHECK(!estimate || estimate->cols() == kNumMarkers);
  const Eigen::Vector3d target = SceneTarget(truth, estimate);
  const Camera camera = scene.MakeCamera(target);
  cv::Mat image(camera.height, camera.width, CV_8UC3, style.scene_background);

  // The floor grid: lines of constant x and of constant z on y = 0, at
  // multiples of grid_step_m, covering the target +- grid_half_extent_m.
  const double step = scene.grid_step_m;
  const double x0 = std::floor((target.x() - scene.grid_half_extent_m) / step) * step;
  const double x1 = std::ceil((target.x() + scene.grid_half_extent_m) / step) * step;
  const double z0 = std::floor((target.z() - scene.grid_half_extent_m) / step) * step;
  const double z1 = std::ceil((target.z() + scene.grid_half_extent_m) / step) * step;
  auto floor_line = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    Eigen::Vector2d pa, pb;
    if (!camera.Project(a, &pa) || !camera.Project(b, &pb)) return;
    if (!Near(pa, image.cols, image.rows) || !Near(pb, image.cols, image.rows)) return;
    cv::line(image, Fixed(pa), Fixed(pb), style.scene_grid, 1, cv::LINE_AA, kShift);
  };
  const int nx = static_cast<int>(std::lround((x1 - x0) / step));
  const int nz = static_cast<int>(std::lround((z1 - z0) / step));
  for (int i = 0; i <= nx; ++i) floor_line({x0 + i * step, 0, z0}, {x0 + i * step, 0, z1});
  for (int i = 0; i <= nz; ++i) floor_line({x0, 0, z0 + i * step}, {x1, 0, z0 + i * step});

  if (estimate) {
    DrawStick(image, ProjectSkeleton(camera, *estimate), style.scene_estimate, style.estimate_thickness_px,
              style.joint_radius_px + 1);
  }
  if (truth) {
    DrawStick(image, ProjectSkeleton(camera, *truth), style.scene_truth, style.truth_thickness_px + 1,
              style.joint_radius_px);
  }
  std::vector<LegendRow> rows;
  rows.push_back({LegendRow::kText, TitleText(caption), {}, 1});
  rows.push_back({LegendRow::kText, ErrorText(caption.mean_error_mm), {}, 1});
  if (truth) rows.push_back({LegendRow::kLine, "truth", style.scene_truth, style.truth_thickness_px + 1});
  if (estimate) rows.push_back({LegendRow::kLine, "estimate", style.scene_estimate, style.estimate_thickness_px});
  rows.push_back({LegendRow::kLine, fmt::format("floor y = 0, grid {:g} m", step), style.scene_grid, 1});
  DrawLegend(image, rows, cv::Scalar(255, 255, 255), cv::Scalar(160, 160, 160), style.scene_text, style.font_scale);
  return image;
}

}  // namespace swarmcap::viz
