// swarmcap render: PNG pictures of a tracking result (the paper's Figs 1
// and 2). The verb is always registered; it works only when swarmcap was
// built with -DSWARMCAP_WITH_OPENCV=ON (the viz module defines
// SWARMCAP_WITH_OPENCV for its users), and otherwise fails with a usage
// error (exit code 2) that says so.
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "swarmcap/exe/commands.h"
#include "swarmcap/util/error.h"

#ifdef SWARMCAP_WITH_OPENCV
#include <fmt/core.h>

#include "swarmcap/viz/render.h"
#endif

namespace swarmcap::exe {

void AddRenderCommand(CLI::App& app) {
  struct Args {
    std::string take, estimate, out;
    std::vector<int> frames, views;
    double threshold_mm = 100.0;
    int scene_size = 640;
    bool quiet = false, force = false;
  };
  auto a = std::make_shared<Args>();
#ifdef SWARMCAP_WITH_OPENCV
  constexpr bool kAvailable = true;
  const std::string about =
      "Draw PNGs of a tracking result at chosen frames: per view the detections (green circles), the truth "
      "(white) and the estimated (red) skeleton projected, and a 3-D view of both; writes "
      "frame_FFFF_view_V.png, frame_FFFF_3d.png and render.json";
#else
  constexpr bool kAvailable = false;
  const std::string about =
      "Draw PNGs of a tracking result (unavailable: swarmcap was built without OpenCV; configure with "
      "-DSWARMCAP_WITH_OPENCV=ON)";
#endif
  CLI::App* cmd = app.add_subcommand("render", about);
  // Without OpenCV nothing is required, so that any use reaches the callback
  // and its message rather than a complaint about a missing option.
  auto required = [](CLI::Option* o) {
    if (kAvailable) o->required();
  };
  required(cmd->add_option("--take", a->take, "take folder (detections, cameras, truth)"));
  required(cmd->add_option("--estimate", a->estimate, "estimate folder with markers.csv (swarmcap track or fit)"));
  required(cmd->add_option("--frames", a->frames, "frame ids to draw, e.g. 2,11,36")->delimiter(','));
  cmd->add_option("--views", a->views, "view ids of the take, e.g. 0,1,2,3 (default: all)")->delimiter(',');
  required(cmd->add_option("--out", a->out, "output folder"));
  cmd->add_option("--threshold-mm", a->threshold_mm, "match threshold of the per-frame MMTA in render.json (mm)")
      ->capture_default_str();
  cmd->add_option("--scene-size", a->scene_size, "width and height of the 3-D view (px)")->capture_default_str();
  cmd->add_flag("--quiet", a->quiet, "print nothing");
  cmd->add_flag("--force", a->force,
                "write into an existing folder that render did not write; even then only render's own files are "
                "replaced, nothing else in it is touched");
  cmd->callback([a] {
#ifdef SWARMCAP_WITH_OPENCV
    viz::RenderOptions o;
    o.frames = a->frames;
    o.views = a->views;
    o.threshold_mm = a->threshold_mm;
    o.scene_width = a->scene_size;
    o.scene_height = a->scene_size;
    o.force = a->force;
    std::string error;
    if (!o.IsValid(&error)) throw UsageError(error);
    const viz::RenderSummary s = viz::RenderFolders(a->take, a->estimate, o, a->out);
    if (a->quiet) return;
    for (const viz::RenderedFrame& f : s.frames) {
      std::printf("frame %d: E = %s, %zu views + %s\n", f.frame,
                  std::isfinite(f.mean_error_mm) ? fmt::format("{:.2f} mm", f.mean_error_mm).c_str() : "n/a",
                  f.view_files.size(), f.scene_file.c_str());
    }
    std::printf("wrote %zu PNGs and render.json to %s\n", s.frames.size() * (s.views.size() + 1), a->out.c_str());
#else
    (void)a;
    throw UsageError("swarmcap was built without OpenCV (configure with -DSWARMCAP_WITH_OPENCV=ON)");
#endif
  });
}

}  // namespace swarmcap::exe
