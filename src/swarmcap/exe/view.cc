// swarmcap view: one self-contained HTML page (three.js) that plays a take
// in 3-D. The verb is always registered; it works only when swarmcap was
// built with -DSWARMCAP_WITH_VIEWER=ON (three.js embedded from
// viewer/node_modules), and otherwise fails with a usage error (exit code 2)
// that says how to get it.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "swarmcap/exe/commands.h"
#include "swarmcap/util/error.h"
#include "swarmcap/view/embedded.h"
#include "swarmcap/view/viewer.h"

namespace swarmcap::exe {
namespace {

#ifdef SWARMCAP_WITH_VIEWER
constexpr bool kAvailable = true;
#else
constexpr bool kAvailable = false;
#endif

constexpr const char* kMissing =
    "swarmcap was built without the viewer: run `npm ci` in viewer/ (or SWARMCAP_WITH_VIEWER=1 bash "
    "scripts/setup.sh) and configure with -DSWARMCAP_WITH_VIEWER=ON";

view::PageAssets BuiltinAssets() {
#ifdef SWARMCAP_WITH_VIEWER
  namespace e = view::embedded;
  return {e::kPageHtml, e::kAppJs, e::kThreeCoreJs, e::kThreeModuleJs, e::kOrbitControlsJs, e::kThreeVersion};
#else
  throw UsageError(kMissing);
#endif
}

}  // namespace

void AddViewCommand(CLI::App& app) {
  struct Args {
    std::string take, estimate, out;
    bool quiet = false, force = false;
  };
  auto a = std::make_shared<Args>();
  const std::string about =
      std::string("Write DIR/index.html: one self-contained page (three.js, no network, opens from file://) that "
                  "plays the take in 3-D: estimate, truth, cameras, detections as rays, a timeline; ?frame=N "
                  "opens frame N") +
      (kAvailable ? "" : " (unavailable: built without the viewer; configure with -DSWARMCAP_WITH_VIEWER=ON)");
  CLI::App* cmd = app.add_subcommand("view", about);
  auto required = [](CLI::Option* o) {
    if (kAvailable) o->required();
  };
  required(cmd->add_option("--take", a->take, "take folder"));
  cmd->add_option("--estimate", a->estimate, "estimate folder with markers.csv and frames.csv (swarmcap track or fit)");
  required(cmd->add_option("--out", a->out, "output folder (gets index.html)"));
  cmd->add_flag("--quiet", a->quiet, "print nothing");
  cmd->add_flag("--force", a->force,
                "write into a folder swarmcap view did not write (only index.html is replaced; nothing else is "
                "deleted)");
  cmd->callback([a] {
    const view::PageAssets assets = BuiltinAssets();
    // The output rule first, before any work (io/output_folder.h).
    const OutputRule rule{"view", a->force, {a->take, a->estimate}};
    CheckOutputFolder(a->out, rule);
    const Take take = ReadTake(a->take);
    std::optional<MarkerTrack> estimate;
    std::optional<view::FrameQuality> quality;
    if (!a->estimate.empty()) {
      estimate = ReadMarkerCsv(a->estimate + "/markers.csv", take.info.num_frames);
      const std::string frames = a->estimate + "/frames.csv";
      if (std::filesystem::exists(frames)) quality = view::ReadFrameQualityCsv(frames, take.info.num_frames);
    }
    view::ViewerInput in;
    in.take = &take;
    in.take_label = a->take;
    in.estimate = estimate ? &*estimate : nullptr;
    in.estimate_label = a->estimate;
    in.quality = quality ? &*quality : nullptr;
    const std::string page = view::MakeViewerPage(view::BuildViewerData(in), assets);
    view::WriteViewerFolder(a->out, page, rule);
    if (a->quiet) return;
    std::printf("wrote %s/index.html (%.1f MB): %d frames, %zu cameras%s%s%s\n", a->out.c_str(),
                static_cast<double>(page.size()) / 1e6, take.info.num_frames, take.rig.cameras.size(),
                take.truth ? ", truth" : "", estimate ? ", estimate" : "",
                quality && quality->has_status ? ", frame status" : "");
  });
}

}  // namespace swarmcap::exe
