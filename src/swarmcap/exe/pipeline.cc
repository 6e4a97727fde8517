#include "swarmcap/exe/pipeline.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <thread>

#include <fmt/core.h>
#include <fmt/ranges.h>

#include "swarmcap/io/vsk.h"
#include "swarmcap/track/oracle_fit.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/progress.h"
#include "swarmcap/util/text.h"

namespace swarmcap::exe {

MarkerSet LoadMarkerSetArg(const std::string& arg) {
  const auto names = BuiltinMarkerSetNames();
  if (std::find(names.begin(), names.end(), arg) != names.end()) return BuiltinMarkerSet(arg);
  if (std::filesystem::exists(arg)) {
    if (ToLower(std::filesystem::path(arg).extension().string()) == ".vsk") return ReadVsk(arg).markers;
    return ReadMarkerSetJson(arg);
  }
  return BuiltinMarkerSet(arg);  // throws UsageError listing the names
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double MaxFrameError(const EvalResult& r) {
  double m = 0.0;
  for (const FrameEval& f : r.per_frame) {
    if (f.mean_mm > m) m = f.mean_mm;
  }
  return m;
}

CLI::Option* AddForceFlag(CLI::App* cmd, bool* force) {
  return cmd->add_flag("--force", *force,
                       "write into an existing folder that this verb did not write; even then only this verb's own "
                       "files are replaced, nothing else in it is touched");
}

CLI::Option* AddSeedOption(CLI::App* cmd, const std::string& name, uint64_t* seed, const std::string& help) {
  return cmd->add_option(name, *seed, help + " (integer >= 0)")
      ->check(CLI::Validator(
          [](std::string& text) -> std::string {
            const std::string t(Trim(text));
            if (t.empty() || t.size() > 19 || t.find_first_not_of("0123456789") != std::string::npos) {
              return "a seed is an integer in [0, 9223372036854775807], got " + QuoteInput(t);
            }
            return "";
          },
          "INT>=0"))
      ->capture_default_str();
}

std::vector<std::string> SynthInputs(const SynthOptions& options) {
  std::vector<std::string> inputs;
  if (!StartsWith(options.motion, "builtin:")) inputs.push_back(options.motion);
  if (!options.skeleton_path.empty()) inputs.push_back(options.skeleton_path);
  if (!options.mapping_path.empty()) inputs.push_back(options.mapping_path);
  return inputs;
}

void PrintWarnings(const TakeWarnings& warnings) {
  for (const std::string& line : warnings.lines) std::fprintf(stderr, "swarmcap: warning: %s\n", line.c_str());
}

double ParseAutoOrNumberArg(const std::string& text, const char* flag, double lo, double hi, double auto_value,
                            const char* expected) {
  if (text == "auto") return auto_value;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !(v >= lo && v <= hi)) {
    throw UsageError(std::string(flag) + " must be " + expected + ", got '" + text + "'");
  }
  return v;
}

double ParseNoisePxArg(const std::string& text) {
  return ParseAutoOrNumberArg(text, "--noise-px", 0.0, 1000.0, TrackerOptions::kNoiseAuto,
                              "auto or a number in [0, 1000]");
}

void WarnAboutThreads(int threads) {
  const unsigned cores = std::thread::hardware_concurrency();
  if (cores > 0 && threads > static_cast<int>(cores)) {
    std::fprintf(stderr, "swarmcap: warning: --threads %d is more than the %u cores of this machine (the result "
                         "is the same; it only runs slower)\n",
                 threads, cores);
  }
}

SynthSummary SynthToFolder(const SynthOptions& options, const std::string& out_dir, bool quiet,
                           const OutputRule& rule) {
  std::string error;
  if (!options.IsValid(&error)) throw UsageError(error);
  OutputRule r = rule;
  for (const std::string& in : SynthInputs(options)) r.inputs.push_back(in);
  OutputFolder out(out_dir, r);
  SynthSummary s;
  const Take take = Synthesize(options, &s);
  WriteTakeFiles(take, out);
  out.Commit();
  if (!quiet) {
    fmt::print("take {}: {} frames at {:g} fps, {} views ({}), seed {}\n", out_dir, s.frames, options.fps,
               s.views, fmt::format("{}", fmt::join(take.info.views, ",")), options.seed);
    fmt::print("  source {} ({}), joint mapping {}\n", take.info.source["clip"].get<std::string>(),
               take.info.source["family"].get<std::string>(),
               take.info.source["joint_mapping"].get<std::string>());
    fmt::print("  detections: {} true, {} false, {} missed (DR {:g}), {} outside an image\n",
               s.true_detections, s.false_detections, s.missed, options.detection_rate, s.outside_image);
    fmt::print("  DR {:g}  FP {:g}%  noise {:g} mm / {:g} px  clutter {}\n", options.detection_rate,
               options.false_positives_pct, options.noise_mm, options.noise_px, options.clutter);
  }
  return s;
}

FitReport FitReportOf(const OracleFitResult& fit) {
  FitReport report;
  report.frames = fit.poses.size();
  double sum = 0;
  for (double rms : fit.rms_mm) sum += rms;
  report.mean_rms_mm = fit.rms_mm.empty() ? 0 : sum / fit.rms_mm.size();
  report.median_ms = Median(fit.ms);
  return report;
}

FitReport FitToFolder(const std::string& take_dir, const std::string& out_dir,
                      const std::string& mapping_path, LockRule lock_rule, bool from_detections,
                      const OutputRule& rule) {
  OutputRule r = rule;
  r.inputs.push_back(take_dir);
  if (!mapping_path.empty()) r.inputs.push_back(mapping_path);
  OutputFolder out(out_dir, r);
  const Take take = ReadTake(take_dir);
  if (!take.truth && !from_detections) {
    throw InputError(take_dir + "/truth.csv", 0, "", "no such file: fit needs the take's ground truth");
  }
  PrintWarnings(take.warnings);
  const BodyModel model = BuildTakeBodyModel(take, mapping_path, lock_rule);
  OracleFitResult fit;
  if (from_detections) {
    const std::string labels_path = take_dir + "/detection_labels.csv";
    if (!std::filesystem::exists(labels_path)) {
      throw InputError(labels_path, 0, "",
                       "--from-detections needs the true marker of every detection (swarmcap synth writes it)");
    }
    const DetectionLabels labels = ReadDetectionLabelsCsv(labels_path, take_dir + "/detections.csv",
                                                          take.info.num_frames,
                                                          static_cast<int>(take.info.views.size()));
    fit = FitTakeToDetections(take, labels, model);
  } else {
    fit = FitTakeToTruth(take, model);
  }
  fit.poses.names = model.param_names();  // poses.csv's header
  FitReport report = FitReportOf(fit);
  report.has_eval = take.truth.has_value();
  if (report.has_eval) {
    EvalOptions eo;
    eo.truth_label = take_dir + "/truth.csv";
    eo.estimate_label = "fit";
    eo.allow_missing = from_detections;  // a truth.csv may hold only some frames
    report.eval = Evaluate(*take.truth, fit.markers, eo);
  }
  nlohmann::json summary;
  if (from_detections) {
    summary["algorithm"] = "detection-fit";
    summary["description"] =
        "45-DOF model fitted per frame to the labelled 2-D detections (detection_labels.csv: the true "
        "association) by robust (Cauchy) reprojection least squares: the floor of any per-frame tracker at "
        "this detection quality";
    summary["mean_reprojection_rms_px"] = report.mean_rms_mm;
  } else {
    summary["algorithm"] = "oracle-fit";
    summary["description"] =
        "45-DOF model fitted by Levenberg-Marquardt to the ground-truth markers of every frame "
        "(warm start from the previous frame): the floor no tracker with this model can beat";
    summary["mean_fit_rms_mm"] = report.mean_rms_mm;
  }
  summary["take"] = take_dir;
  summary["frames"] = report.frames;
  summary["lock_rule"] = LockRuleName(model.lock_rule());
  summary["joint_mapping"] = model.mapping().method;
  summary["median_ms"] = report.median_ms;
  summary["eval"] = report.has_eval ? EvalResultToJson(report.eval) : nlohmann::json();
  summary["take_warnings"] = take.warnings.ToJson();
  std::vector<long> evals(fit.iterations.begin(), fit.iterations.end());
  WriteEstimateFiles(out, fit.poses, fit.markers, fit.rms_mm, evals, fit.ms, summary);
  out.Commit();
  return report;
}

TrackReport TrackToFolder(const std::string& take_dir, const std::string& out_dir,
                          const TrackerOptions& options, const std::string& mapping_path, bool quiet,
                          const SmootherOptions& smoother, const OutputRule& rule, const FrameRange& frames) {
  // A bar on a terminal; a line every 5 s with the time left otherwise
  // (a log, a batch job); nothing with --quiet.
  TrackProgress progress;
  if (!quiet) {
    auto printer = std::make_shared<ProgressPrinter>("track", ::isatty(STDERR_FILENO) != 0);
    progress = [printer](int done, int total) { printer->Update(done, total); };
  }
  // The take's warnings come before the progress bar: TrackTakeToFolder
  // reports them through its result, so read them first here.
  TrackReport report = TrackTakeToFolder(take_dir, out_dir, options, mapping_path, progress, smoother, rule, frames);
  PrintWarnings(report.warnings);
  return report;
}

}  // namespace swarmcap::exe
