// swarmcap eval: the paper's metrics of an estimate against ground truth,
// and labelling precision / recall / F1 of estimated labels against true
// ones.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include <fmt/core.h>

#include "swarmcap/eval/label_score.h"
#include "swarmcap/eval/metrics.h"
#include "swarmcap/exe/commands.h"
#include "swarmcap/exe/pipeline.h"
#include "swarmcap/io/marker_take.h"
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

// The observations a labels.csv numbers (`--labels-of`, or found by its
// row count) and their true labels, in a take.
struct LabelRows {
  std::string rows_of;  // detections.csv or points.csv of the take
  std::string truth;    // detection_labels.csv or point_labels.csv
  long num_rows = 0;
};

LabelRows TakeLabelRows(const std::string& take, const std::string& labels_of, const std::string& labels) {
  namespace fs = std::filesystem;
  struct Kind {
    const char* name;
    const char* rows_file;
    const char* header;
    const char* truth_file;
  };
  const Kind kinds[] = {{"detections", "detections.csv", "frame,view,u,v", "detection_labels.csv"},
                        {"points", "points.csv", "frame,x,y,z", "point_labels.csv"}};
  auto rows_of = [&](const Kind& k) {
    return LabelRows{(fs::path(take) / k.rows_file).string(), (fs::path(take) / k.truth_file).string(), 0};
  };
  for (const Kind& k : kinds) {
    if (labels_of == k.name) {
      LabelRows r = rows_of(k);
      r.num_rows = CountCsvRows(r.rows_of, k.header);
      return r;
    }
  }
  // Not named: the one whose row count is the labels file's (every row of
  // the observations is labelled once).
  const long n = static_cast<long>(ReadRowLabelsCsv(labels, -1, labels).size());
  std::vector<LabelRows> fits;
  std::string counts;
  for (const Kind& k : kinds) {
    LabelRows r = rows_of(k);
    std::error_code ec;
    if (!fs::is_regular_file(r.rows_of, ec)) continue;
    r.num_rows = CountCsvRows(r.rows_of, k.header);
    counts += fmt::format("{}{} has {}", counts.empty() ? "" : ", ", k.rows_file, r.num_rows);
    if (r.num_rows == n) fits.push_back(r);
  }
  if (fits.size() != 1) {
    throw UsageError(fmt::format("{} labels {} rows; {} ({}): give --labels-of detections|points", labels, n,
                                 fits.empty() ? "no observation file of the take has as many"
                                              : "both observation files of the take have as many",
                                 counts.empty() ? "the take has neither detections.csv nor points.csv" : counts));
  }
  return fits[0];
}

// The truth and the estimate as eval compares them. Files of the 19 virtual
// markers (every truth name one of them, all 19 present) read as such;
// otherwise (a subject's labels, joints.csv against a recording's joint
// centres) the markers are the truth's names, in the order they first
// appear, and an estimated marker the truth does not name is left out
// (*ignored lists them).
struct EvalTracks {
  MarkerTrack truth, estimate;
  std::vector<std::string> ignored;
};

EvalTracks ReadEvalTracks(const std::string& truth_path, const std::string& estimate_path) {
  const std::vector<std::string> truth_names = MarkerCsvNames(truth_path);
  const std::vector<std::string> estimate_names = MarkerCsvNames(estimate_path);
  auto builtin = [](const std::vector<std::string>& names) {
    return std::all_of(names.begin(), names.end(), [](const std::string& n) { return MarkerIndex(n) >= 0; });
  };
  EvalTracks out;
  if (static_cast<int>(truth_names.size()) == kNumMarkers && builtin(truth_names) && builtin(estimate_names)) {
    out.truth = ReadMarkerCsv(truth_path);
    out.estimate = ReadMarkerCsv(estimate_path);
    return out;
  }
  std::vector<std::string> all = truth_names;
  for (const std::string& n : estimate_names) {
    if (std::find(truth_names.begin(), truth_names.end(), n) == truth_names.end()) {
      all.push_back(n);
      out.ignored.push_back(n);
    }
  }
  if (out.ignored.size() == estimate_names.size()) {
    throw InputError(estimate_path, 0, "marker",
                     fmt::format("names none of the {} markers of {} (a different marker set?)", truth_names.size(),
                                 truth_path));
  }
  const int n = static_cast<int>(truth_names.size());
  auto as_track = [&](const NamedMarkerTrack& t) {
    MarkerTrack m;
    m.names = truth_names;
    m.frames = t.frames;
    for (const Eigen::Matrix3Xd& x : t.positions) m.positions.push_back(x.leftCols(n));
    return m;
  };
  out.truth = as_track(ReadNamedMarkerCsv(truth_path, all));
  out.estimate = as_track(ReadNamedMarkerCsv(estimate_path, all));
  return out;
}

}  // namespace

void AddEvalCommand(CLI::App& app) {
  struct Args {
    std::string truth, estimate, per_frame, take, labels, true_labels, labels_of;
    double threshold_mm = 100.0;
    bool allow_missing = false, json = false, force = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "eval", "Mean error, sigma, MMTA and MMTP of an estimate against truth (mm); labelling precision, recall and F1");
  cmd->add_option("--truth", a->truth, "truth.csv (frame,marker,x,y,z in metres); default with --take: its truth.csv");
  cmd->add_option("--estimate", a->estimate, "markers.csv of an estimate");
  cmd->add_option("--labels", a->labels,
                  "labels.csv (row,marker) of an estimate: the label of every row of the take's detections.csv or "
                  "points.csv (empty: ghost / unused)");
  cmd->add_option("--true-labels", a->true_labels,
                  "the true labels (row,marker) to score --labels against; default with --take: its "
                  "detection_labels.csv or point_labels.csv");
  cmd->add_option("--take", a->take, "take folder: the defaults of --truth and --true-labels, and the rows --labels numbers");
  cmd->add_option("--labels-of", a->labels_of,
                  "which rows of the take --labels numbers: detections or points (default: the file with as many rows)")
      ->check(CLI::IsMember({"detections", "points"}));
  cmd->add_option("--threshold-mm", a->threshold_mm, "MMTA/MMTP match threshold (mm), in (0, 1e6]")
      ->capture_default_str();
  cmd->add_option("--per-frame", a->per_frame,
                  "write per-frame errors to this CSV (a new file, or one an earlier eval wrote)");
  AddForceFlag(cmd, &a->force);
  cmd->add_flag("--allow-missing", a->allow_missing, "evaluate common frames when one file lacks some");
  cmd->add_flag("--json", a->json, "print JSON");
  cmd->callback([a] {
    if (a->estimate.empty() && a->labels.empty()) {
      throw UsageError("give --estimate (markers.csv, with --truth or --take) and/or --labels (labels.csv, with "
                       "--true-labels or --take)");
    }
    if (a->truth.empty() && !a->take.empty() && !a->estimate.empty()) {
      a->truth = (std::filesystem::path(a->take) / "truth.csv").string();
    }
    if (!a->estimate.empty() && a->truth.empty()) throw UsageError("--estimate needs --truth (or --take)");
    if (a->estimate.empty() && !a->truth.empty()) throw UsageError("--truth needs --estimate");
    if (a->estimate.empty() && !a->per_frame.empty()) throw UsageError("--per-frame needs --estimate");
    if (a->labels.empty() && !a->true_labels.empty()) throw UsageError("--true-labels needs --labels");
    if (a->labels.empty() && !a->labels_of.empty()) throw UsageError("--labels-of needs --labels");
    if (a->take.empty() && !a->labels_of.empty()) throw UsageError("--labels-of needs --take");
    if (!a->labels.empty() && a->true_labels.empty() && a->take.empty()) {
      throw UsageError("--labels needs --true-labels (or --take)");
    }
    EvalOptions o;
    o.threshold_mm = a->threshold_mm;
    o.allow_missing = a->allow_missing;
    o.truth_label = a->truth;
    o.estimate_label = a->estimate;
    std::string error;
    if (!o.IsValid(&error)) throw UsageError(error);
    if (!a->per_frame.empty()) {
      CheckOutputFile(a->per_frame, {a->truth, a->estimate}, a->force, &IsPerFrameCsv, "--per-frame");
    }

    // Labels: every row of the observations once in both files.
    std::optional<LabelEvalResult> labels;
    std::string rows_of;
    if (!a->labels.empty()) {
      long num_rows = -1;
      if (!a->take.empty()) {
        const LabelRows rows = TakeLabelRows(a->take, a->labels_of, a->labels);
        if (a->true_labels.empty()) a->true_labels = rows.truth;
        rows_of = rows.rows_of;
        num_rows = rows.num_rows;
      }
      const std::vector<std::string> truth = ReadRowLabelsCsv(a->true_labels, num_rows, rows_of.empty() ? a->true_labels : rows_of);
      const std::vector<std::string> est =
          ReadRowLabelsCsv(a->labels, static_cast<long>(truth.size()), rows_of.empty() ? a->true_labels : rows_of);
      labels = ScoreRowLabels(est, truth);
    }
    std::optional<EvalResult> markers;
    std::vector<std::string> ignored;
    if (!a->estimate.empty()) {
      EvalTracks tracks = ReadEvalTracks(a->truth, a->estimate);
      markers = Evaluate(tracks.truth, tracks.estimate, o);
      ignored = std::move(tracks.ignored);
    }
    if (markers && !a->per_frame.empty()) WritePerFrameCsv(a->per_frame, *markers);

    if (a->json) {
      nlohmann::json j = markers ? EvalResultToJson(*markers) : nlohmann::json::object();
      if (markers) j["ignored_markers"] = ignored;
      if (labels) {
        nlohmann::ordered_json l;
        l["labels"] = a->labels;
        l["true_labels"] = a->true_labels;
        if (!rows_of.empty()) l["rows_of"] = rows_of;
        const nlohmann::ordered_json score = LabelEvalToJson(*labels);
        for (const auto& [k, v] : score.items()) l[k] = v;
        j["labels"] = l;
      }
      std::printf("%s\n", j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
      return;
    }
    if (markers) std::printf("%s", EvalResultToText(*markers).c_str());
    if (!ignored.empty()) {
      std::string list;
      for (size_t i = 0; i < ignored.size(); ++i) list += (i ? ", " : "") + EscapeForTerminal(ignored[i], 40);
      std::printf("not in the truth, left out: %s\n", list.c_str());
    }
    if (labels) {
      const LabelScore& t = labels->total;
      std::printf("labels: precision %.4f recall %.4f F1 %.4f (%ld correct, %ld wrong or ghost labelled, %ld missed; "
                  "%ld rows, %ld labelled, %ld truly labelled)\n",
                  t.precision(), t.recall(), t.f1(), t.true_positives, t.false_positives, t.false_negatives,
                  labels->observations, labels->labels_given, labels->truly_labelled);
      // The markers labelled worst (F1 below 1), at most 8.
      std::vector<size_t> worst;
      for (size_t m = 0; m < labels->markers.size(); ++m) {
        if (labels->per_marker[m].f1() < 1.0) worst.push_back(m);
      }
      std::stable_sort(worst.begin(), worst.end(),
                       [&](size_t l, size_t r) { return labels->per_marker[l].f1() < labels->per_marker[r].f1(); });
      if (!worst.empty()) {
        std::string list;
        for (size_t i = 0; i < worst.size() && i < 8; ++i) {
          const LabelScore& s = labels->per_marker[worst[i]];
          list += fmt::format("{}{} {:.4f} ({} fp, {} fn)", i ? ", " : "", EscapeForTerminal(labels->markers[worst[i]], 40),
                              s.f1(), s.false_positives, s.false_negatives);
        }
        std::printf("labels: worst markers (F1): %s%s\n", list.c_str(),
                    worst.size() > 8 ? fmt::format(", ... ({} markers below 1)", worst.size()).c_str() : "");
      }
    }
  });
}

}  // namespace swarmcap::exe
