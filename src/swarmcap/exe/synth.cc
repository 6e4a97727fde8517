// swarmcap synth: a PEAR-like multi-view take from a mocap clip, or a take
// of a real marker recording (--markers FILE.c3d, synth/marker_synth.h).
#include <filesystem>
#include <memory>
#include <string>

#include <fmt/core.h>
#include <fmt/format.h>

#include "swarmcap/camera/rig.h"
#include "swarmcap/exe/commands.h"
#include "swarmcap/exe/pipeline.h"
#include "swarmcap/io/c3d.h"
#include "swarmcap/io/marker_take.h"
#include "swarmcap/synth/marker_synth.h"
#include "swarmcap/util/error.h"

namespace swarmcap::exe {
namespace {
struct SynthArgs {
  SynthOptions options;
  std::string views = "0,4,8,12";
  std::string frames;
  std::string out;
  bool force = false;
  std::string markers;    // --markers FILE.c3d
  std::string place = "auto";
  std::string markerset;  // --markerset NAME|FILE (recorded markers)
  bool perturb_points = false;
};

// --markers: a take of the recording's markers, into `out`.
void SynthMarkersToFolder(const SynthArgs& a, const CLI::App& cmd) {
  for (const char* flag : {"--motion", "--skeleton", "--units", "--mapping", "--truth", "--duration-s"}) {
    if (cmd.count(flag) > 0) throw UsageError(fmt::format("{} does not go with --markers (a recording has no skeleton)", flag));
  }
  const SynthOptions& o = a.options;
  MarkerSynthOptions m;
  m.c3d_path = a.markers;
  m.fps = cmd.count("--fps") > 0 ? o.fps : 0.0;
  if (cmd.count("--fps") > 0 && !(o.fps > 0.0 && o.fps <= kMaxSynthFps)) {
    throw UsageError(fmt::format("--fps must be in (0, {:g}], got {:g}", kMaxSynthFps, o.fps));
  }
  m.rig = o.rig;
  if (cmd.count("--views") > 0) m.views = ParseViewList(a.views);
  m.place = a.place;
  m.detection_rate = o.detection_rate;
  m.false_positives_pct = o.false_positives_pct;
  m.clutter = o.clutter;
  m.noise_mm = o.noise_mm;
  m.noise_px = o.noise_px;
  ParseFrameRange(a.frames, &m.frame_begin, &m.frame_end);
  m.seed = o.seed;
  m.perturb_points = a.perturb_points;
  if (!a.markerset.empty()) m.marker_set = LoadMarkerSetArg(a.markerset);
  std::string error;
  if (!m.IsValid(&error)) throw UsageError(error);
  OutputRule rule{"synth", a.force, {a.markers}};
  if (m.rig != "pear16") rule.inputs.push_back(m.rig);
  if (!a.markerset.empty() && std::filesystem::exists(a.markerset)) rule.inputs.push_back(a.markerset);
  OutputFolder out(a.out, rule);
  std::error_code ec;
  if (!std::filesystem::exists(a.markers, ec)) throw InputError(a.markers, 0, "", "no such file");
  if (m.rig != "pear16" && !std::filesystem::exists(m.rig, ec)) {
    throw UsageError("--rig: " + m.rig + ": no such calibration file or folder (or the preset pear16)");
  }
  const C3dData data = ReadC3d(a.markers);
  MarkerSynthSummary s;
  const MarkerTake take = SynthesizeFromMarkers(data, m, &s);
  WriteMarkerTakeFiles(take, out);
  out.Commit();
  for (const std::string& w : s.rig_warnings) fmt::print(stderr, "swarmcap: warning: {}\n", w);
  if (!s.lab_up.found && m.place == "auto") {
    fmt::print(stderr, "swarmcap: warning: {}: no head and leg markers of marker set {} to find the up axis: the "
                       "recording's axes are used as they are\n",
               a.markers, take.info.markers["marker_set"].get<std::string>());
  }
  for (int v : s.views_not_seeing) {
    fmt::print(stderr, "swarmcap: warning: view {} ({}) does not see the subject: {:.0f} % of the marker samples "
                       "project into its image\n",
               v, take.info.views[v], 100.0 * s.visible_fraction[v]);
  }
  fmt::print("take {}: {} frames at {:g} fps (recording {:g} Hz), {} views ({}), seed {}\n", a.out, s.frames,
             take.info.fps, s.source_rate_hz, s.views, fmt::join(take.info.views, ","), m.seed);
  fmt::print("  recording {}: {} labelled markers (marker set {}), {} unlabelled points, {:.2f} % gaps\n", a.markers,
             s.markers, take.info.markers["marker_set"].get<std::string>(), s.unlabelled_points, s.gap_pct);
  fmt::print("  placement {}: up {} -> rig up {}, trial centre at {} m\n", m.place, s.lab_up.Name(), s.rig_up.Name(),
             take.info.placement["trial_center_world_m"].dump());
  fmt::print("  detections: {} of markers, {} of unlabelled points, {} false, {} missed (DR {:g}), {} in gaps, {} "
             "outside an image; per view {}\n",
             s.marker_detections, s.ghost_detections, s.false_detections, s.missed, m.detection_rate, s.gap_misses,
             s.outside_image, fmt::join(s.detections_per_view, ","));
  fmt::print("  projected markers: median nearest neighbour {:.1f} px, {:.1f} % within 3 px; points.csv {} rows ({} "
             "false)\n",
             s.median_nn_px, s.within_3px_pct, s.points, s.false_points);
  fmt::print("  cameras not seeing the subject: {}\n",
             s.views_not_seeing.empty() ? std::string("none") : fmt::format("{}", fmt::join(s.views_not_seeing, ",")));
}
}  // namespace

void AddSynthCommand(CLI::App& app) {
  auto a = std::make_shared<SynthArgs>();
  SynthOptions& o = a->options;
  CLI::App* cmd = app.add_subcommand("synth", "Synthesise a multi-view marker take (detections + ground truth) "
                                              "from a mocap clip or a built-in motion");
  cmd->add_option("--motion", o.motion, "clip (.bvh, .amc) or builtin:walk|jog|jump|skip|wave|stretch");
  cmd->add_option("--markers", a->markers,
                  "a marker recording (.c3d): a take of its recorded markers (instead of --motion)");
  cmd->add_option("--skeleton", o.skeleton_path, "the subject's ASF (for an AMC clip)");
  cmd->add_option("--units", o.units, "BVH length unit m|cm|mm|inch|cmu (default: guessed)");
  cmd->add_option("--mapping", o.mapping_path, "joint-mapping JSON file");
  cmd->add_option("--rig", o.rig, "camera rig preset (pear16), or with --markers a calibration file that info reads")
      ->capture_default_str();
  cmd->add_option("--place", a->place, "with --markers: auto (up axes matched, trial centre at the volume centre) "
                                       "or none (the file's axes)")
      ->capture_default_str();
  cmd->add_option("--markerset", a->markerset,
                  "with --markers: marker set for the up axis (default: the built-in set naming most labels)");
  cmd->add_flag("--perturb-points", a->perturb_points,
                "with --markers: DR, FP and --noise-mm apply to points.csv too (default: the recorded points)");
  cmd->add_option("--views", a->views, "views of the rig to use (with --markers and a calibration: default every camera)")->capture_default_str();
  cmd->add_option("--fps", o.fps, "frame rate of the take (with --markers: default the recording's)")->capture_default_str();
  cmd->add_option("--detection-rate", o.detection_rate, "probability that a marker is detected in a view (DR)")
      ->capture_default_str();
  cmd->add_option("--false-positives", o.false_positives_pct,
                  "false detections per view per frame, percent of the 19 markers (with --markers: of the labelled ones) (FP)")
      ->capture_default_str();
  cmd->add_option("--clutter", o.clutter, "false detections: uniform (in the image) or body (near it)")
      ->capture_default_str();
  cmd->add_option("--noise-mm", o.noise_mm, "3D Gaussian marker noise per view, sigma in mm")->capture_default_str();
  cmd->add_option("--noise-px", o.noise_px, "2D Gaussian pixel noise, sigma in px")->capture_default_str();
  cmd->add_option("--frames", a->frames, "output frames A:B (at --fps, B exclusive)");
  AddSeedOption(cmd, "--seed", &o.seed, "random seed");
  cmd->add_option("--truth", o.truth, "source (source skeleton FK) or model (45-DOF fit)")->capture_default_str();
  cmd->add_option("--duration-s", o.builtin_duration_s, "length of a built-in motion (s)")->capture_default_str();
  cmd->add_option("--out", a->out, "take folder to write (new, empty, or an earlier synth's)")->required();
  AddForceFlag(cmd, &a->force);
  cmd->callback([a, cmd] {
    if (!a->markers.empty()) {
      if (!a->options.motion.empty()) throw UsageError("give --motion or --markers, not both");
      SynthMarkersToFolder(*a, *cmd);
      return;
    }
    if (a->options.motion.empty()) throw UsageError("synth needs --motion CLIP (or --markers FILE.c3d)");
    if (cmd->count("--place") > 0 || cmd->count("--markerset") > 0 || a->perturb_points) {
      throw UsageError("--place, --markerset and --perturb-points go with --markers");
    }
    a->options.views = ParseViewList(a->views);
    ParseFrameRange(a->frames, &a->options.frame_begin, &a->options.frame_end);
    SynthToFolder(a->options, a->out, false, OutputRule{"synth", a->force, {}});
  });
}

}  // namespace swarmcap::exe
