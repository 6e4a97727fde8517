// swarmcap eval: the paper's metrics of an estimate against ground truth.
#include <cstdio>
#include <memory>
#include <string>

#include <fmt/core.h>

#include "swarmcap/eval/metrics.h"
#include "swarmcap/exe/commands.h"
#include "swarmcap/exe/pipeline.h"
#include "swarmcap/io/output_folder.h"
#include "swarmcap/io/take_files.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap::exe {
namespace {

// A per-frame CSV that `swarmcap eval` wrote: its header is the one
// WritePerFrameCsv writes.
bool IsPerFrameCsv(const std::string& path) {
  try {
    const std::string text = ReadFileToString(path, ReadLimits{1LL << 30, 1LL << 20});
    return StartsWith(text, kPerFrameCsvHeader);
  } catch (const InputError&) {
    return false;
  }
}

}  // namespace

void AddEvalCommand(CLI::App& app) {
  struct Args {
    std::string truth, estimate, per_frame;
    double threshold_mm = 100.0;
    bool allow_missing = false, json = false, force = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("eval", "Mean error, sigma, MMTA and MMTP of an estimate against truth (mm)");
  cmd->add_option("--truth", a->truth, "truth.csv (frame,marker,x,y,z in metres)")->required();
  cmd->add_option("--estimate", a->estimate, "markers.csv of an estimate")->required();
  cmd->add_option("--threshold-mm", a->threshold_mm, "MMTA/MMTP match threshold (mm), in (0, 1e6]")
      ->capture_default_str();
  cmd->add_option("--per-frame", a->per_frame,
                  "write per-frame errors to this CSV (a new file, or one an earlier eval wrote)");
  AddForceFlag(cmd, &a->force);
  cmd->add_flag("--allow-missing", a->allow_missing, "evaluate common frames when one file lacks some");
  cmd->add_flag("--json", a->json, "print JSON");
  cmd->callback([a] {
    if (!a->per_frame.empty()) {
      CheckOutputFile(a->per_frame, {a->truth, a->estimate}, a->force, &IsPerFrameCsv, "--per-frame");
    }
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
      std::printf("%s\n", EvalResultToJson(r).dump(2, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
    } else {
      std::printf("%s", EvalResultToText(r).c_str());
    }
  });
}

}  // namespace swarmcap::exe
