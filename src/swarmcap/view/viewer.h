// The page of `swarmcap view`: one self-contained HTML file that plays a
// take in 3-D with three.js (docs/FORMATS.md, "A view folder").
//
// BuildViewerData turns a take (and optionally an estimate and its
// frames.csv) into the page's data: every length an integer count of
// `scale_m` (0.1 mm by default) so that the page stays compact; the
// cameras' frusta and the detections' rays are computed here, in C++, with
// the full camera model (each detection is undistorted before it is
// back-projected). MakeViewerPage puts the data, the page's script and
// three.js into one HTML file that needs no network and opens from file://.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "swarmcap/io/output_folder.h"
#include "swarmcap/io/take.h"
#include "swarmcap/io/take_files.h"

namespace swarmcap::view {

inline constexpr const char* kViewerFormat = "swarmcap-view";
inline constexpr int kViewerVersion = 1;
// Written into every page's <head>: marks a folder's index.html as ours.
inline constexpr std::string_view kPageGeneratorTag = "<meta name=\"generator\" content=\"swarmcap view\">";

// The per-frame columns of an estimate's frames.csv that the page shows,
// indexed by take frame (a frame without a row: NaN fitness, empty status).
struct FrameQuality {
  bool has_fitness = false;
  bool has_status = false;
  std::vector<double> fitness;
  std::vector<std::string> status;  // e.g. "ok", "uncertain", "lost"
};

// Reads frames.csv by column name: `frame` is required, `fitness` and
// `status` are read when present, any other column is ignored. Frame ids must
// be in [0, num_frames) and unique. Throws InputError naming file, line and
// column.
FrameQuality ReadFrameQualityCsv(const std::string& path, int num_frames);

struct ViewerOptions {
  double scale_m = 1e-4;             // metres per stored unit (> 0): 0.1 mm
  // A detection's ray goes from its camera's centre this many times the
  // distance from the centre to the scene's centre (> 0).
  double ray_length_factor = 1.3;
  // A camera's frustum is drawn this deep, as a fraction of the distance
  // from its centre to the scene's centre (> 0).
  double frustum_depth_factor = 0.12;

  bool IsValid(std::string* error) const;
};

// What the page shows. `estimate` and `quality` may be null.
struct ViewerInput {
  const Take* take = nullptr;
  std::string take_label;  // shown in the page's title (the take's path)
  const MarkerTrack* estimate = nullptr;
  std::string estimate_label;
  const FrameQuality* quality = nullptr;
};

// The page's data (format in docs/FORMATS.md). Checks (programmer error)
// that the tracks' frames are below the take's frame count.
nlohmann::json BuildViewerData(const ViewerInput& input, const ViewerOptions& options = {});

// The text files the page is made of (view/embedded.h holds the built-in
// ones; exe/view.cc puts them together). `page_html` holds the placeholders @TITLE@, @IMPORTMAP@, @DATA@ and
// @APP@, each exactly once.
struct PageAssets {
  std::string_view page_html;
  std::string_view app_js;
  std::string_view three_core_js;    // three/build/three.core.js
  std::string_view three_module_js;  // three/build/three.module.js (imports './three.core.js')
  std::string_view orbit_controls_js;
  std::string_view three_version;
};

// One HTML page: three.js as data: URLs behind an import map (modules load
// from file:// that way), the data as inline JSON, the app as an inline
// module script. Checks (programmer error) the template's placeholders.
std::string MakeViewerPage(const nlohmann::json& data, const PageAssets& assets);

// Writes `dir`/index.html by the output rule of io/output_folder.h (verb
// "view" unless `rule` says otherwise): `dir` is new, empty, or was written
// by swarmcap view (its .swarmcap.json); anything else is a UsageError
// naming --force, and even with it only index.html is replaced.
void WriteViewerFolder(const std::string& dir, const std::string& page, const OutputRule& rule = OutputRule{"view"});

// True when `path` is a page written by swarmcap view.
bool IsViewerPage(const std::string& path);

}  // namespace swarmcap::view
