// swarmcap demo: the whole pipeline on the built-in walk, no files needed.
#include <filesystem>
#include <memory>
#include <string>

#include <fmt/core.h>

#include "swarmcap/exe/commands.h"
#include "swarmcap/exe/pipeline.h"
#include "swarmcap/io/output_folder.h"
#include "swarmcap/util/error.h"

namespace swarmcap::exe {

void AddDemoCommand(CLI::App& app) {
  struct Args {
    std::string out = "demo_out";
    std::string motion = "builtin:walk";
    uint64_t seed = 1;
    std::string likelihood = "robust";
    std::string init = "truth";
    int threads = 1;
    bool force = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "demo",
      "End to end on a built-in motion: synth -> fit (oracle floor) -> track -> eval; writes DIR/take, DIR/fit, "
      "DIR/track");
  cmd->add_option("--out", a->out, "output folder")->capture_default_str();
  cmd->add_option("--motion", a->motion, "motion (builtin:NAME or a clip)")->capture_default_str();
  AddSeedOption(cmd, "--seed", &a->seed, "random seed");
  cmd->add_option("--likelihood", a->likelihood, "tracker likelihood: robust or epipolar")
      ->check(CLI::IsMember({"robust", "epipolar"}))
      ->capture_default_str();
  cmd->add_option("--init", a->init, "tracker initialisation: truth or auto")
      ->check(CLI::IsMember({"truth", "auto"}))
      ->capture_default_str();
  cmd->add_option("--threads", a->threads, "tracker threads, 1.." + std::to_string(kMaxThreads))
      ->capture_default_str();
  AddForceFlag(cmd, &a->force);
  cmd->callback([a] {
    const std::string take_dir = a->out + "/take";
    const std::string fit_dir = a->out + "/fit";
    const std::string track_dir = a->out + "/track";
    SynthOptions o;
    o.motion = a->motion;
    o.seed = a->seed;
    o.detection_rate = 0.95;
    o.false_positives_pct = 10;
    o.noise_px = 0.5;
    TrackerOptions to;
    to.likelihood.type = a->likelihood;
    to.init = a->init;
    to.seed = a->seed;
    to.threads = a->threads;
    // Every check before the first step: the options, and the four folders
    // (DIR itself is the demo's; its take/, fit/ and track/ are synth's,
    // fit's and track's, as if those verbs had written them).
    std::string error;
    if (!o.IsValid(&error) || !to.IsValid(&error)) throw UsageError(error);
    WarnAboutThreads(to.threads);
    const std::vector<std::string> inputs = SynthInputs(o);
    CheckOutputFolder(a->out, OutputRule{"demo", a->force, inputs});
    CheckOutputFolder(take_dir, OutputRule{"synth", a->force, inputs, "--out DIR: DIR/take"});
    CheckOutputFolder(fit_dir, OutputRule{"fit", a->force, inputs, "--out DIR: DIR/fit"});
    CheckOutputFolder(track_dir, OutputRule{"track", a->force, inputs, "--out DIR: DIR/track"});
    {
      OutputFolder top(a->out, OutputRule{"demo", a->force, inputs});
      top.Commit();  // DIR with the demo's marker (it lists no file: the steps' folders have their own)
    }
    fmt::print("== synth: {} at 25 fps, 4 of 16 ring views, DR {:g}, FP {:g}%, pixel noise {:g} px\n", o.motion,
               o.detection_rate, o.false_positives_pct, o.noise_px);
    SynthToFolder(o, take_dir, false, OutputRule{"synth", a->force, {}});
    fmt::print("== fit: 45-DOF model fitted to the truth markers (the oracle floor)\n");
    const FitReport r =
        FitToFolder(take_dir, fit_dir, "", LockRule::kClipMean, false, OutputRule{"fit", a->force, {}});
    fmt::print("== eval of the fit against truth:\n{}", EvalResultToText(r.eval));
    fmt::print("oracle floor: mean {:.2f} mm, max over frames {:.2f} mm, {:.3f} ms per frame (median)\n",
               r.eval.mean_mm, MaxFrameError(r.eval), r.median_ms);
    fmt::print("== track: {} / {} likelihood / {} config, init {}, seed {}\n", to.algorithm, to.likelihood.type,
               to.config, to.init, to.seed);
    // The smoothing `swarmcap track` does by default on a file.
    const SmootherOptions smooth = TrackSmootherOptions(to, "offline");
    const TrackReport t =
        TrackToFolder(take_dir, track_dir, to, "", false, smooth, OutputRule{"track", a->force, {}});
    fmt::print("== eval of the tracker against truth:\n{}", EvalResultToText(*t.eval));
    fmt::print("tracker ({}): mean {:.2f} mm, max over frames {:.2f} mm, MMTA {:.2f} %, {:.2f} ms per frame "
               "(median)\n",
               to.likelihood.type, t.eval->mean_mm, MaxFrameError(*t.eval), t.eval->mmta_pct,
               t.summary["median_ms"].get<double>());
    fmt::print("oracle floor:   mean {:.2f} mm, max over frames {:.2f} mm; the tracker is {:.2f} mm above it\n",
               r.eval.mean_mm, MaxFrameError(r.eval), t.eval->mean_mm - r.eval.mean_mm);
    fmt::print("files: {}/ (take.json cameras.json detections.csv truth.csv subject.bvh), {}/ (poses.csv "
               "markers.csv frames.csv summary.json), {}/ (the same + motion.bvh)\n",
               take_dir, fit_dir, track_dir);
  });
}

}  // namespace swarmcap::exe
