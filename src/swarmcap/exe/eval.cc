// swarmcap eval: the paper's metrics of an estimate against ground truth.
#include <cstdio>
#include <memory>
#include <string>

#include <fmt/core.h>

#include "swarmcap/eval/metrics.h"
#include "swarmcap/exe/commands.h"
#include "swarmcap/io/take_files.h"
#include "swarmcap/util/error.h"

namespace swarmcap::exe {

void AddEvalCommand(CLI::App& app) {
  struct Args {
    std::string truth, estimate, per_frame;
    double threshold_mm = 100.0;
    bool allow_missing = false, json = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("eval", "Mean error, sigma, MMTA and MMTP of an estimate against truth (mm)");
  cmd->add_option("--truth", a->truth, "truth.csv (frame,marker,x,y,z in metres)")->required();
  cmd->add_option("--estimate", a->estimate, "markers.csv of an estimate")->required();
  cmd->add_option("--threshold-mm", a->threshold_mm, "MMTA/MMTP match threshold (mm)")->capture_default_str();
  cmd->add_option("--per-frame", a->per_frame, "write per-frame errors to this CSV");
  cmd->add_flag("--allow-missing", a->allow_missing, "evaluate common frames when one file lacks some");
  cmd->add_flag("--json", a->json, "print JSON");
  cmd->callback([a] {
    const MarkerTrack truth = ReadMarkerCsv(a->truth);
    const MarkerTrack est = ReadMarkerCsv(a->estimate);
    EvalOptions o;
    o.threshold_mm = a->threshold_mm;
    o.allow_missing = a->allow_missing;
    o.truth_label = a->truth;
    o.estimate_label = a->estimate;
    std::string error;
    if (!o.IsValid(&error)) throw UsageError(error);
    const EvalResult r = Evaluate(truth, est, o);
    if (!a->per_frame.empty()) WritePerFrameCsv(a->per_frame, r);
    if (a->json) {
      std::printf("%s\n", EvalResultToJson(r).dump(2).c_str());
    } else {
      std::printf("%s", EvalResultToText(r).c_str());
    }
  });
}

}  // namespace swarmcap::exe
