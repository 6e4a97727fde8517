// swarmcap fit: the oracle floor (the model fitted to the truth markers).
#include <memory>
#include <string>

#include <cstdio>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "swarmcap/exe/commands.h"
#include "swarmcap/exe/pipeline.h"
#include "swarmcap/util/error.h"

namespace swarmcap::exe {

void AddFitCommand(CLI::App& app) {
  struct Args {
    std::string take, out, mapping, subject;
    std::string lock_rule = "clip-mean";
    double match_px = 12.0;
    bool json = false, force = false, from_detections = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "fit", "Fit the 45-DOF model to the ground-truth markers of every frame: the oracle floor");
  cmd->add_option("--take", a->take, "take folder (with truth.csv)")->required();
  cmd->add_option("--out", a->out, "output folder (poses.csv, markers.csv, frames.csv, summary.json)")->required();
  cmd->add_option("--mapping", a->mapping, "joint-mapping JSON file");
  cmd->add_option("--lock-rule", a->lock_rule,
                  "joints the model does not move: clip-mean (at the subject's calibration pose) or rest (zero)")
      ->check(CLI::IsMember({"clip-mean", "rest"}))
      ->capture_default_str();
  cmd->add_flag("--from-detections", a->from_detections,
                "fit the labelled noisy 2-D detections (detection_labels.csv) instead of the truth markers: the "
                "floor of any per-frame tracker at the take's noise");
  CLI::Option* subject = cmd->add_option(
      "--subject", a->subject,
      "a calibrated subject (folder of `swarmcap subject`): fit its model and markers to the labelled markers of a "
      "take of recorded markers (synth --markers): the subject's oracle floor");
  CLI::Option* match_px = cmd->add_option(
      "--match-px", a->match_px,
      "with --subject: the match radius (undistorted px, (0, 1000]) of labels.csv, the detections labelled by the "
      "fit's projections (track --subject's rule; its summary.json labels.match_px)")
      ->capture_default_str();
  cmd->add_flag("--json", a->json, "print the fit's evaluation as JSON");
  AddForceFlag(cmd, &a->force);
  CLI::Option* lock_rule = cmd->get_option("--lock-rule");
  CLI::Option* mapping = cmd->get_option("--mapping");
  cmd->callback([a, subject, lock_rule, mapping, match_px] {
    if (subject->count() > 0 && (a->from_detections || lock_rule->count() > 0 || mapping->count() > 0)) {
      throw UsageError("fit --subject: --from-detections, --lock-rule and --mapping are for takes of the 19 markers");
    }
    if (subject->count() == 0 && match_px->count() > 0) throw UsageError("fit: --match-px goes with --subject");
    const FitReport r = subject->count() > 0
                            ? FitSubjectToFolder(a->take, a->subject, a->out, OutputRule{"fit", a->force, {}},
                                                 a->match_px)
                            : FitToFolder(a->take, a->out, a->mapping,
                                          a->lock_rule == "rest" ? LockRule::kRest : LockRule::kClipMean,
                                          a->from_detections, OutputRule{"fit", a->force, {}});
    const char* what = a->from_detections ? "detection floor" : "oracle floor";
    if (!r.has_eval) {
      fmt::print("{} of {}: {} frames, no truth.csv to evaluate against; mean reprojection RMS {:.2f} px\n", what,
                 a->take, r.frames, r.mean_rms_mm);
      return;
    }
    if (a->json) {
      nlohmann::json j = EvalResultToJson(r.eval);
      j["max_frame_mean_mm"] = MaxFrameError(r.eval);
      j["median_ms"] = r.median_ms;
      if (subject->count() == 0) j["lock_rule"] = a->lock_rule;
      if (r.label_floor) j["label_floor"] = LabelEvalToJson(*r.label_floor);
      std::printf("%s\n", j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
      return;
    }
    fmt::print("{} of {}: {} frames, mean {:.2f} mm, max over frames {:.2f} mm (median {:.3f} ms/frame)\n",
               what, a->take, r.frames, r.eval.mean_mm, MaxFrameError(r.eval), r.median_ms);
    if (r.label_floor) {
      const LabelScore& s = r.label_floor->total;
      fmt::print("labelling floor (detections labelled by the fit's projections, labels.csv): precision {:.4f}, "
                 "recall {:.4f}, F1 {:.4f}\n",
                 s.precision(), s.recall(), s.f1());
    }
  });
}

}  // namespace swarmcap::exe
