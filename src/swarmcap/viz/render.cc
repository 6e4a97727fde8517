#include "swarmcap/viz/render.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <fmt/core.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "swarmcap/eval/metrics.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"
#include "swarmcap/viz/draw.h"

namespace swarmcap::viz {
namespace {

namespace fs = std::filesystem;

constexpr const char* kRenderMarkerFile = "render.json";

// The index of `frame` in a track, -1 when absent.
int SlotOf(const MarkerTrack& track, int frame) {
  const auto it = std::lower_bound(track.frames.begin(), track.frames.end(), frame);
  if (it == track.frames.end() || *it != frame) return -1;
  return static_cast<int>(it - track.frames.begin());
}

template <typename T>
bool HasRepeats(std::vector<T> v) {
  std::sort(v.begin(), v.end());
  return std::adjacent_find(v.begin(), v.end()) != v.end();
}

std::string FrameStem(int frame) { return fmt::format("frame_{:04d}", frame); }

void WritePng(const std::string& path, const cv::Mat& image) {
  bool ok = false;
  std::string why = "cv::imwrite failed";
  try {
    ok = cv::imwrite(path, image);
  } catch (const cv::Exception& e) {
    why = e.what();
  }
  if (!ok) throw InputError(path, 0, "", "cannot write PNG: " + why);
}

nlohmann::json NumberOrNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

}  // namespace

bool RenderOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (frames.empty()) return fail("frames: at least one frame is needed");
  if (frames.size() > 1000) return fail("frames: at most 1000 frames at once");
  for (int f : frames) {
    if (f < 0) return fail(fmt::format("frames: {} is negative", f));
  }
  if (HasRepeats(frames)) return fail("frames: a frame is listed twice");
  for (int v : views) {
    if (v < 0) return fail(fmt::format("views: {} is negative", v));
  }
  if (HasRepeats(views)) return fail("views: a view is listed twice");
  if (!(threshold_mm > 0 && threshold_mm <= 1e6)) return fail("--threshold-mm must be in (0, 1e6]");
  SceneCamera scene;
  scene.width = scene_width;
  scene.height = scene_height;
  std::string scene_error;
  if (!scene.IsValid(&scene_error)) return fail("scene size: " + scene_error);
  return true;
}

std::string ViewFileName(int frame, int view) { return fmt::format("{}_view_{}.png", FrameStem(frame), view); }

std::string SceneFileName(int frame) { return FrameStem(frame) + "_3d.png"; }

RenderSummary RenderTake(const Take& take, const MarkerTrack& estimate, const RenderOptions& options,
                         const std::string& out_dir, const std::string& take_label,
                         const std::string& estimate_label) {
  std::string error;
  if (!options.IsValid(&error)) throw UsageError("render: " + error);
  const int num_views = take.rig.num_cameras();
  if (take.detections.num_views() != num_views) {
    throw InputError(take_label, 0, "views",
                     fmt::format("the take has {} cameras but detections for {} views", num_views,
                                 take.detections.num_views()));
  }

  // Validate every input before anything is written.
  RenderSummary summary;
  summary.views = options.views;
  if (summary.views.empty()) {
    for (int v = 0; v < num_views; ++v) summary.views.push_back(v);
  }
  for (int v : summary.views) {
    if (v >= num_views) {
      throw InputError(take_label, 0, "views",
                       fmt::format("view {} is not in the take (it has views 0..{})", v, num_views - 1));
    }
  }
  std::vector<int> estimate_slot, truth_slot;
  for (int f : options.frames) {
    if (f >= take.info.num_frames || f >= take.detections.num_frames()) {
      throw InputError(take_label, 0, "frames",
                       fmt::format("frame {} is not in the take (it has frames 0..{})", f, take.info.num_frames - 1));
    }
    const int e = SlotOf(estimate, f);
    if (e < 0) throw InputError(estimate_label, 0, "frame", fmt::format("the estimate has no frame {}", f));
    SWARMCAP_CHECK(estimate.positions[e].cols() == kNumMarkers);
    estimate_slot.push_back(e);
    truth_slot.push_back(take.truth ? SlotOf(*take.truth, f) : -1);
  }

  // The per-frame mean error, as `swarmcap eval` computes it (per-frame
  // values depend on that frame alone, so only the drawn frames are
  // evaluated).
  std::optional<EvalResult> eval;
  MarkerTrack truth_sub, estimate_sub;
  for (size_t i = 0; i < options.frames.size(); ++i) {
    if (truth_slot[i] < 0) continue;
    truth_sub.frames.push_back(options.frames[i]);
    truth_sub.positions.push_back(take.truth->positions[truth_slot[i]]);
    estimate_sub.frames.push_back(options.frames[i]);
    estimate_sub.positions.push_back(estimate.positions[estimate_slot[i]]);
  }
  if (truth_sub.size() > 0) {
    EvalOptions eo;
    eo.threshold_mm = options.threshold_mm;
    eo.truth_label = take_label;
    eo.estimate_label = estimate_label;
    eval = Evaluate(truth_sub, estimate_sub, eo);
  }
  auto frame_eval = [&](int frame) -> const FrameEval* {
    if (!eval) return nullptr;
    for (const FrameEval& fe : eval->per_frame) {
      if (fe.frame == frame) return &fe;
    }
    return nullptr;
  };

  OutputFolder out(out_dir, OutputRule{"render", options.force, options.inputs});
  const std::string& staged = out.staging();
  {
    nlohmann::json manifest;
    manifest["format"] = "swarmcap-render";
    manifest["version"] = 1;
    manifest["take"] = take_label;
    manifest["estimate"] = estimate_label;
    manifest["views"] = summary.views;
    nlohmann::json view_names = nlohmann::json::array();
    for (int v : summary.views) view_names.push_back(take.rig.cameras[v].name);
    manifest["view_names"] = view_names;
    manifest["threshold_mm"] = options.threshold_mm;
    manifest["frames"] = nlohmann::json::array();
    SceneCamera scene;
    scene.width = options.scene_width;
    scene.height = options.scene_height;
    for (size_t i = 0; i < options.frames.size(); ++i) {
      const int f = options.frames[i];
      const Eigen::Matrix3Xd& est = estimate.positions[estimate_slot[i]];
      const Eigen::Matrix3Xd* truth = truth_slot[i] >= 0 ? &take.truth->positions[truth_slot[i]] : nullptr;
      const FrameEval* fe = frame_eval(f);
      RenderedFrame rf;
      rf.frame = f;
      rf.mean_error_mm = fe ? fe->mean_mm : kEvalNaN;
      Caption caption;
      caption.frame = f;
      caption.mean_error_mm = rf.mean_error_mm;
      for (int v : summary.views) {
        const Camera& camera = take.rig.cameras[v];
        caption.view = v;
        caption.view_name = camera.name;
        rf.view_files.push_back(ViewFileName(f, v));
        WritePng(staged + "/" + rf.view_files.back(),
                 DrawCameraView(camera, take.detections.At(f, v), truth, &est, caption));
      }
      caption.view = -1;
      caption.view_name.clear();
      rf.scene_file = SceneFileName(f);
      WritePng(staged + "/" + rf.scene_file, DrawScene(truth, &est, caption, scene));
      manifest["frames"].push_back({{"frame", f},
                                    {"mean_mm", NumberOrNull(rf.mean_error_mm)},
                                    {"mmta_pct", NumberOrNull(fe ? fe->mmta_pct : kEvalNaN)},
                                    {"views", rf.view_files},
                                    {"scene", rf.scene_file}});
      summary.frames.push_back(std::move(rf));
    }
    WriteFileAtomically(staged + "/" + kRenderMarkerFile,
                        manifest.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
  }
  out.Commit();
  return summary;
}

RenderSummary RenderFolders(const std::string& take_dir, const std::string& estimate_dir,
                            const RenderOptions& options, const std::string& out_dir) {
  std::string error;
  if (!options.IsValid(&error)) throw UsageError("render: " + error);
  RenderOptions o = options;
  o.inputs.push_back(take_dir);
  o.inputs.push_back(estimate_dir);
  CheckOutputFolder(out_dir, OutputRule{"render", o.force, o.inputs});
  const Take take = ReadTake(take_dir);
  const std::string markers = (fs::path(estimate_dir) / "markers.csv").string();
  if (!fs::is_directory(estimate_dir)) throw InputError(estimate_dir, 0, "", "not a folder (an estimate folder)");
  const MarkerTrack estimate = ReadMarkerCsv(markers, take.info.num_frames);
  return RenderTake(take, estimate, o, out_dir, (fs::path(take_dir) / "take.json").string(), markers);
}

}  // namespace swarmcap::viz
