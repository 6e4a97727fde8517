// `swarmcap render`: PNG pictures of a tracking result at chosen frames.
//
// The output folder (by the output rule of io/output_folder.h, verb
// "render": nothing half-written, only these files replaced):
//   frame_FFFF_view_V.png  one per (frame, view): the view's detections, the
//                          truth and the estimated skeleton projected
//                          (viz/draw.h DrawCameraView), camera size
//   frame_FFFF_3d.png      one per frame: both skeletons in 3-D from an
//                          oblique virtual camera (DrawScene)
//   render.json            take, estimate, frames with their mean error (mm,
//                          null when undefined) and files
// FFFF is the frame id with 4 digits (more when larger), V the view id.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "swarmcap/io/take.h"
#include "swarmcap/io/take_files.h"

namespace swarmcap::viz {

struct RenderOptions {
  std::vector<int> frames;  // take frame ids to draw; non-empty, each >= 0, no repeats
  std::vector<int> views;   // view ids of the take; empty = every view; no repeats
  double threshold_mm = 100.0;  // the eval's match threshold (only for render.json's MMTA)
  int scene_width = 640;    // the 3-D view's size (pixels), [16, 8192]
  int scene_height = 640;
  bool force = false;               // --force (io/output_folder.h)
  std::vector<std::string> inputs;  // paths read, that the output may not overlap

  bool IsValid(std::string* error) const;
};

struct RenderedFrame {
  int frame = 0;
  double mean_error_mm = std::numeric_limits<double>::quiet_NaN();  // the eval's per-frame mean (mm)
  std::vector<std::string> view_files;  // file names inside the output folder, view order
  std::string scene_file;
};

struct RenderSummary {
  std::vector<int> views;
  std::vector<RenderedFrame> frames;
};

// Draws the pictures above into out_dir. `estimate` holds the estimate's
// markers (absent markers: NaN columns); the take's truth, when it has one,
// is drawn and evaluated against it (eval/metrics.h, per-frame mean error).
// Labels name the inputs in errors (e.g. the folders' file paths).
// Throws UsageError when !options.IsValid(), and InputError (nothing
// written, no output folder left behind) for a frame not in the take (field
// "frames", label take_label), a frame the estimate lacks (field "frame",
// estimate_label), a view the take does not have (field "views"); and
// UsageError, before drawing, for an output folder it may not write.
RenderSummary RenderTake(const Take& take, const MarkerTrack& estimate, const RenderOptions& options,
                         const std::string& out_dir, const std::string& take_label = "take",
                         const std::string& estimate_label = "estimate");

// Reads the take folder (io/take.h ReadTake) and the estimate folder's
// markers.csv (frames must be frames of the take), then RenderTake.
RenderSummary RenderFolders(const std::string& take_dir, const std::string& estimate_dir,
                            const RenderOptions& options, const std::string& out_dir);

// The file names used above.
std::string ViewFileName(int frame, int view);
std::string SceneFileName(int frame);

}  // namespace swarmcap::viz
