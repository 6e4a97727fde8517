// swarmcap synth: a PEAR-like multi-view take from a mocap clip.
#include <memory>
#include <string>

#include "swarmcap/camera/rig.h"
#include "swarmcap/exe/commands.h"
#include "swarmcap/exe/pipeline.h"

namespace swarmcap::exe {
namespace {
struct SynthArgs {
  SynthOptions options;
  std::string views = "0,4,8,12";
  std::string frames;
  std::string out;
  bool force = false;
};
}  // namespace

void AddSynthCommand(CLI::App& app) {
  auto a = std::make_shared<SynthArgs>();
  SynthOptions& o = a->options;
  CLI::App* cmd = app.add_subcommand("synth", "Synthesise a multi-view marker take (detections + ground truth) "
                                              "from a mocap clip or a built-in motion");
  cmd->add_option("--motion", o.motion, "clip (.bvh, .amc) or builtin:walk|jog|jump|skip|wave|stretch")->required();
  cmd->add_option("--skeleton", o.skeleton_path, "the subject's ASF (for an AMC clip)");
  cmd->add_option("--units", o.units, "BVH length unit m|cm|mm|inch|cmu (default: guessed)");
  cmd->add_option("--mapping", o.mapping_path, "joint-mapping JSON file");
  cmd->add_option("--rig", o.rig, "camera rig preset")->capture_default_str();
  cmd->add_option("--views", a->views, "views of the rig to use")->capture_default_str();
  cmd->add_option("--fps", o.fps, "frame rate of the take")->capture_default_str();
  cmd->add_option("--detection-rate", o.detection_rate, "probability that a marker is detected in a view (DR)")
      ->capture_default_str();
  cmd->add_option("--false-positives", o.false_positives_pct,
                  "false detections per view per frame, percent of the 19 markers (FP)")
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
  cmd->callback([a] {
    a->options.views = ParseViewList(a->views);
    ParseFrameRange(a->frames, &a->options.frame_begin, &a->options.frame_end);
    SynthToFolder(a->options, a->out, false, OutputRule{"synth", a->force, {}});
  });
}

}  // namespace swarmcap::exe
