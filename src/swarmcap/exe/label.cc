// swarmcap label: label unlabelled 3-D points (a C3D recording with its
// labels dropped, or a take's points.csv) with a calibrated subject, and
// score the labels against the truth (the C3D's own labels, or
// point_labels.csv).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <string>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "swarmcap/body/up_axis.h"
#include "swarmcap/eval/label_score.h"
#include "swarmcap/exe/commands.h"
#include "swarmcap/exe/pipeline.h"
#include "swarmcap/io/c3d.h"
#include "swarmcap/io/output_folder.h"
#include "swarmcap/subject/label_points.h"
#include "swarmcap/subject/point_files.h"
#include "swarmcap/subject/subject.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap::exe {
namespace {

struct LabelArgs {
  std::string c3d, points, truth, subject, frames, up, out;
  double gate_mm = 80.0;
  PointPerturbation perturb;
  bool force = false, quiet = false;
};

// Frames A:B (B exclusive) within [lo, hi).
void ParseRange(const std::string& text, int lo, int hi, const std::string& what, int* begin, int* end) {
  *begin = lo;
  *end = hi;
  if (text.empty()) return;
  const FrameRangeArg r = SplitFrameRangeArg(text);
  if (r.begin) *begin = static_cast<int>(std::clamp<long>(*r.begin, -1, 1L << 30));
  if (r.end) *end = static_cast<int>(std::clamp<long>(*r.end, -1, 1L << 30));
  if (*begin < lo || *end > hi || *end <= *begin) {
    throw UsageError(fmt::format("--frames {} is outside {} (its frames are {}..{}, end exclusive {})",
                                 QuoteInput(text), what, lo, hi - 1, hi));
  }
}

// The whole-axis rotation taking the named up axis ("+y", "-z", ...) to +Y.
Eigen::Matrix3d UpToY(const std::string& up) {
  UpAxis axis;
  if (!ParseUpAxis(up, &axis)) throw UsageError("--up must be one of +x -x +y -y +z -z, got " + QuoteInput(up));
  return axis.YUpFromLab();
}

// The points to label, their truth and the rows they are in labels.csv.
struct Input {
  std::vector<std::vector<Eigen::Vector3d>> points;  // input axes, metres
  std::vector<std::vector<int>> truth;               // subject marker, -1 ghost
  std::vector<std::vector<long>> row;                // labels.csv row of each point
  long num_rows = 0;
  int first_frame = 0;  // frame number of points[0] (markers.csv, points.csv)
  bool has_truth = false, write_points = false;
  std::string truth_from;
  Eigen::Matrix3d world_from_input = Eigen::Matrix3d::Identity();
  double rate_hz = 120.0;
  int unknown_labels = 0;  // true labels the subject does not have (scored as ghosts)
};

Input FromC3d(const LabelArgs& a, const Subject& subject) {
  const C3dData data = ReadC3d(a.c3d);
  const double mpu = data.MetresPerUnit();
  if (!(mpu > 0)) throw InputError(data.path, 0, "POINT:UNITS", QuoteInput(data.units) + " is not a length unit");
  int begin, end;
  ParseRange(a.frames, data.first_frame, data.last_frame() + 1, data.path, &begin, &end);
  // Every labelled trajectory and unlabelled reconstruction (not a model's
  // outputs or segment axes), with its true label.
  const std::vector<C3dPointKind> kinds = ClassifyPoints(data);
  std::vector<int> true_marker(data.num_points, -1);
  std::vector<char> used(data.num_points, 0);
  Input in;
  for (int p = 0; p < data.num_points; ++p) {
    if (kinds[p] != C3dPointKind::kMarker && kinds[p] != C3dPointKind::kUnlabelled) continue;
    used[p] = 1;
    if (kinds[p] == C3dPointKind::kMarker) {
      true_marker[p] = subject.FindMarker(data.labels[p]);
      in.has_truth = in.has_truth || true_marker[p] >= 0;
      if (true_marker[p] < 0) ++in.unknown_labels;
    }
  }
  const int n = end - begin;
  in.points.resize(n);
  in.truth.resize(n);
  in.first_frame = begin - data.first_frame;
  in.rate_hz = data.rate_hz > 0 ? data.rate_hz : 120.0;
  in.truth_from = "the file's own labels";
  in.write_points = true;
  in.world_from_input = a.up.empty() ? subject.world_from_lab : UpToY(a.up);
  for (int i = 0; i < n; ++i) {
    const int f = begin - data.first_frame + i;
    for (int p = 0; p < data.num_points; ++p) {
      if (!used[p] || data.Missing(f, p)) continue;
      const size_t s = data.Index(f, p);
      in.points[i].push_back(mpu * Eigen::Vector3d(data.xyz[3 * s], data.xyz[3 * s + 1], data.xyz[3 * s + 2]));
      in.truth[i].push_back(true_marker[p]);
    }
  }
  return in;
}

// The world's up axis of the take that holds `points_path` (take.json's
// placement.rig_up_axis, written by synth --markers; "+y" for a pear16
// take), or "" when there is no such take.
std::string TakeUpAxis(const std::string& points_path) {
  const std::string take_json = (std::filesystem::path(points_path).parent_path() / "take.json").string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(take_json, ec)) return "";
  try {
    const nlohmann::json j = nlohmann::json::parse(ReadFileToString(take_json));
    const nlohmann::json& up = j.at("placement").at("rig_up_axis");
    return up.is_string() ? up.get<std::string>() : "";
  } catch (const std::exception&) {
    return "";  // not a take of recorded markers: the default stands
  }
}

Input FromPoints(const LabelArgs& a, const Subject& subject) {
  const PointRows rows = ReadPointsCsv(a.points);
  Input in;
  const int num_frames = static_cast<int>(rows.points.size());
  if (num_frames == 0) throw InputError(a.points, 2, "frame", "points.csv has no points");
  int begin, end;
  ParseRange(a.frames, 0, num_frames, a.points, &begin, &end);
  std::string truth = a.truth;
  if (truth.empty()) {
    const std::string beside = (std::filesystem::path(a.points).parent_path() / "point_labels.csv").string();
    if (std::filesystem::exists(beside)) truth = beside;
  }
  std::vector<std::string> label;
  if (!truth.empty()) {
    label = ReadRowLabelsCsv(truth, rows.num_rows, "points.csv");
    in.has_truth = true;
    in.truth_from = truth;
  }
  in.first_frame = begin;
  in.num_rows = rows.num_rows;
  std::string up = a.up;
  if (up.empty()) {
    up = TakeUpAxis(a.points);
    if (!up.empty() && up != "+y") fmt::print(stderr, "swarmcap label: the take's up axis is {} (take.json placement)\n", up);
  }
  in.world_from_input = UpToY(up.empty() ? "+y" : up);
  for (int f = begin; f < end; ++f) {
    in.points.push_back(rows.points[f]);
    in.row.push_back(rows.row[f]);
    in.truth.emplace_back(rows.points[f].size(), -1);
    if (!in.has_truth) continue;
    for (size_t k = 0; k < rows.row[f].size(); ++k) {
      const std::string& l = label[rows.row[f][k]];
      if (l.empty()) continue;
      in.truth.back()[k] = subject.FindMarker(l);
      if (in.truth.back()[k] < 0) ++in.unknown_labels;
    }
  }
  return in;
}

// Rows numbered frame by frame (the points.csv this command writes).
void NumberRows(Input* in) {
  in->row.assign(in->points.size(), {});
  long r = 0;
  for (size_t f = 0; f < in->points.size(); ++f) {
    for (size_t k = 0; k < in->points[f].size(); ++k) in->row[f].push_back(r++);
  }
  in->num_rows = r;
}

}  // namespace

// Each frame's quality (frames.csv): the share of the subject's markers
// given a point and the fit's RMS; `lost` below 30 % of the markers (or no
// fit), `uncertain` below 80 % or with a fit the point noise does not
// explain (RMS above 4 x the labeller's noise estimate in 3-D, and above
// 5 mm), else `tracked`.
struct LabelFrameQuality {
  std::vector<double> share;
  std::vector<std::string> status;
  std::map<std::string, int> counts;
  std::vector<std::string> ranges;  // "status first-last" of every run not tracked
};

LabelFrameQuality AssessLabelFrames(const PointLabelling& result, int num_markers, int first_frame) {
  LabelFrameQuality q;
  const int n = static_cast<int>(result.labels.size());
  const double limit = std::max(5.0, 4.0 * std::sqrt(3.0) * result.noise_mm);
  for (int i = 0; i < n; ++i) {
    int labelled = 0;
    for (int m : result.labels[i]) labelled += m >= 0;
    const double share = num_markers ? static_cast<double>(labelled) / num_markers : 0.0;
    const double rms = result.rms_mm[i];
    const char* status = "tracked";
    if (share < 0.3 || !std::isfinite(rms)) {
      status = "lost";
    } else if (share < 0.8 || rms > limit) {
      status = "uncertain";
    }
    q.share.push_back(share);
    q.status.push_back(status);
    ++q.counts[status];
  }
  for (int i = 0; i < n;) {
    int j = i;
    while (j + 1 < n && q.status[j + 1] == q.status[i]) ++j;
    if (q.status[i] != "tracked") {
      q.ranges.push_back(fmt::format("{} {}-{}", q.status[i], first_frame + i, first_frame + j));
    }
    i = j + 1;
  }
  return q;
}

void AddLabelCommand(CLI::App& app) {
  auto a = std::make_shared<LabelArgs>();
  CLI::App* cmd = app.add_subcommand(
      "label", "Label unlabelled 3-D points (a C3D with its labels dropped, or a take's points.csv) with a calibrated "
               "subject (swarmcap subject), and score the labels against the truth");
  auto* c3d = cmd->add_option("--c3d", a->c3d, "recording whose points to label (its labels are used only to score)");
  auto* pts = cmd->add_option("--points", a->points,
                              "points.csv (frame,x,y,z metres) to label; its point_labels.csv, when beside it, scores");
  c3d->excludes(pts);
  pts->excludes(c3d);
  cmd->add_option("--truth", a->truth, "point_labels.csv (row,marker) to score --points against");
  cmd->add_option("--subject", a->subject, "subject folder (subject.json) from swarmcap subject")->required();
  cmd->add_option("--frames", a->frames,
                  "frames A:B (B exclusive): the C3D's own frame numbers, or points.csv's frames");
  cmd->add_option("--up", a->up,
                  "the input's up axis (+x -x +y -y +z -z; default: the subject's for a C3D; for points.csv its take's "
                  "(take.json placement.rig_up_axis), else +y)");
  cmd->add_option("--gate-mm", a->gate_mm, "largest gate: no marker takes a point farther from its prediction (1..1000 mm)")
      ->capture_default_str();
  cmd->add_option("--detection-rate", a->perturb.detection_rate,
                  "keep each truly labelled point with this probability (measuring: the paper's DR)")
      ->capture_default_str();
  cmd->add_option("--false-positives", a->perturb.false_positives_pct,
                  "add Poisson(this % x the subject's markers) ghost points per frame in the body's box")
      ->capture_default_str();
  cmd->add_option("--noise-mm", a->perturb.noise_mm, "move every point by Gaussian noise of this sd per axis (mm)")
      ->capture_default_str();
  cmd->add_option("--seed", a->perturb.seed, "seed of the added drop-outs, ghosts and noise")->capture_default_str();
  cmd->add_option("--out", a->out, "folder to write (labels.csv, markers.csv, markers.c3d, summary.json)")->required();
  cmd->add_flag("--quiet", a->quiet, "print nothing but warnings and errors");
  AddForceFlag(cmd, &a->force);
  cmd->callback([a] {
    if (a->c3d.empty() == a->points.empty()) throw UsageError("give one of --c3d and --points");
    if (!a->truth.empty() && a->points.empty()) throw UsageError("--truth scores --points (a C3D has its own labels)");
    if (!(a->gate_mm >= 1.0 && a->gate_mm <= 1000.0)) throw UsageError("--gate-mm must be in [1, 1000]");
    std::string error;
    if (!a->perturb.IsValid(&error)) throw UsageError(error);
    const std::string subject_path =
        std::filesystem::is_directory(a->subject) ? a->subject + "/subject.json" : a->subject;
    const std::string input = a->c3d.empty() ? a->points : a->c3d;
    std::vector<std::string> inputs = {input, a->subject};
    if (!a->truth.empty()) inputs.push_back(a->truth);
    OutputFolder out(a->out, OutputRule{"label", a->force, inputs});
    const Subject subject = ReadSubjectJson(subject_path);
    Input in = a->c3d.empty() ? FromPoints(*a, subject) : FromC3d(*a, subject);
    if (a->perturb.active()) {
      PerturbPoints(a->perturb, static_cast<int>(subject.markers.size()), &in.points, &in.truth);
      in.write_points = true;
    }
    if (in.write_points) NumberRows(&in);
    const int n = static_cast<int>(in.points.size());

    // Label in the model's axes.
    std::vector<std::vector<Eigen::Vector3d>> world(n);
    for (int i = 0; i < n; ++i) {
      for (const Eigen::Vector3d& x : in.points[i]) world[i].push_back(in.world_from_input * x);
    }
    PointLabelOptions options;
    options.gate_m = a->gate_mm / 1000.0;
    options.min_gate_m = std::min(options.min_gate_m, options.gate_m);
    options.fps = in.rate_hz;
    const auto t0 = std::chrono::steady_clock::now();
    const PointLabelling result = LabelPoints(subject, world, options);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    std::vector<std::string> names;
    for (const SubjectMarker& m : subject.markers) names.push_back(m.label);
    LabelScorer scorer(names);
    for (int i = 0; i < n; ++i) {
      for (size_t k = 0; k < in.points[i].size(); ++k) scorer.Add(result.labels[i][k], in.truth[i][k]);
    }
    const LabelEvalResult scored = scorer.Result();
    const LabelScore& score = scored.total;

    // labels.csv (and the points it numbers, when they are not the input's).
    std::vector<std::string> label_of_row(in.num_rows);
    std::vector<std::string> truth_of_row(in.num_rows);
    long labelled = 0, unlabelled = 0;
    for (int i = 0; i < n; ++i) {
      for (size_t k = 0; k < in.points[i].size(); ++k) {
        const int m = result.labels[i][k];
        if (m >= 0) label_of_row[in.row[i][k]] = subject.markers[m].label;
        if (in.truth[i][k] >= 0) truth_of_row[in.row[i][k]] = subject.markers[in.truth[i][k]].label;
        (m >= 0 ? labelled : unlabelled)++;
      }
    }
    WriteFileAtomically(out.Path("labels.csv"), PointLabelsCsv(label_of_row));
    if (in.write_points) {
      std::vector<std::vector<Eigen::Vector3d>> numbered(in.first_frame + n);
      for (int i = 0; i < n; ++i) numbered[in.first_frame + i] = in.points[i];
      WriteFileAtomically(out.Path("points.csv"), PointsCsv(numbered));
      if (in.has_truth) WriteFileAtomically(out.Path("point_labels.csv"), PointLabelsCsv(truth_of_row));
    }

    // markers.csv (metres, the input's axes) and markers.c3d (mm).
    const int num_markers = static_cast<int>(subject.markers.size());
    std::string csv = "frame,marker,x,y,z\n";
    C3dData c;
    c.path = out.Path("markers.c3d");
    c.rate_hz = in.rate_hz;
    c.units = "mm";
    c.point_scale = -1.0;
    c.first_frame = in.first_frame + 1;
    c.num_frames = n;
    c.num_points = num_markers;
    for (const SubjectMarker& m : subject.markers) c.labels.push_back(m.label);
    c.descriptions.assign(c.num_points, "");
    c.AllocateSamples();
    for (int i = 0; i < n; ++i) {
      std::vector<int> point_of_marker(num_markers, -1);
      for (size_t k = 0; k < in.points[i].size(); ++k) {
        if (result.labels[i][k] >= 0) point_of_marker[result.labels[i][k]] = static_cast<int>(k);
      }
      for (int m = 0; m < num_markers; ++m) {
        if (point_of_marker[m] < 0) continue;
        const Eigen::Vector3d& x = in.points[i][point_of_marker[m]];
        csv += fmt::format("{},{},{:.6f},{:.6f},{:.6f}\n", in.first_frame + i, subject.markers[m].label, x.x(), x.y(),
                           x.z());
        const size_t dst = c.Index(i, m);
        for (int j = 0; j < 3; ++j) c.xyz[3 * dst + j] = static_cast<float>(1000.0 * x[j]);
        c.residual[dst] = 0.0f;
      }
    }
    WriteFileAtomically(out.Path("markers.csv"), csv);
    WriteC3d(c, out.Path("markers.c3d"));
    LabelFrameQuality quality = AssessLabelFrames(result, num_markers, in.first_frame);
    std::string frames_csv = "frame,points,labelled_share,fit_rms_mm,status\n";
    for (int i = 0; i < n; ++i) {
      frames_csv += fmt::format("{},{},{:.4f},{},{}\n", in.first_frame + i, in.points[i].size(), quality.share[i],
                                std::isfinite(result.rms_mm[i]) ? fmt::format("{:.3f}", result.rms_mm[i]) : "",
                                quality.status[i]);
    }
    WriteFileAtomically(out.Path("frames.csv"), frames_csv);

    double rms_sum = 0;
    int rms_n = 0;
    for (double r : result.rms_mm) {
      if (std::isfinite(r)) rms_sum += r, ++rms_n;
    }
    nlohmann::ordered_json j;
    j["format"] = "swarmcap-labels";
    j["input"] = input;
    j["subject"] = subject_path;
    j["frames"] = n;
    j["points"] = labelled + unlabelled;
    j["labelled"] = labelled;
    j["unlabelled"] = unlabelled;
    j["gate_mm"] = a->gate_mm;
    if (a->perturb.active()) {
      j["added"] = {{"detection_rate", a->perturb.detection_rate},
                    {"false_positives_pct", a->perturb.false_positives_pct},
                    {"noise_mm", a->perturb.noise_mm},
                    {"seed", a->perturb.seed}};
    }
    j["starts"] = result.starts;
    j["extra_markers"] = result.extra_markers;
    j["noise_estimate_mm"] = result.noise_mm;
    j["mean_fit_rms_mm"] = rms_n ? rms_sum / rms_n : 0.0;
    j["ms_per_frame"] = n ? ms / n : 0.0;
    j["start_s"] = result.start_seconds;
    j["tracking_ms_per_frame"] = n ? (ms - 1000.0 * result.start_seconds) / n : 0.0;
    j["quality"] = {{"counts", {{"tracked", quality.counts["tracked"]},
                                {"uncertain", quality.counts["uncertain"]},
                                {"lost", quality.counts["lost"]}}},
                    {"not_tracked", quality.ranges}};
    if (in.has_truth) {
      j["score"] = {{"against", in.truth_from},
                    {"precision", score.precision()},
                    {"recall", score.recall()},
                    {"f1", score.f1()},
                    {"true_positives", score.true_positives},
                    {"false_positives", score.false_positives},
                    {"false_negatives", score.false_negatives},
                    {"labels_not_in_subject", in.unknown_labels},
                    {"per_marker", LabelEvalToJson(scored)["per_marker"]}};
    }
    WriteFileAtomically(out.Path("summary.json"), j.dump(2) + "\n");
    out.Commit();
    const int doubtful = quality.counts["uncertain"] + quality.counts["lost"];
    if (doubtful > 0) {
      std::string list;
      for (size_t r = 0; r < quality.ranges.size() && r < 8; ++r) list += (r ? ", " : "") + quality.ranges[r];
      if (quality.ranges.size() > 8) list += fmt::format(", ... ({} runs)", quality.ranges.size());
      fmt::print(stderr,
                 "swarmcap: warning: {} of {} frames not labelled with confidence: {} uncertain, {} lost ({}; "
                 "frames.csv, status){}\n",
                 doubtful, n, quality.counts["uncertain"], quality.counts["lost"], list,
                 2 * doubtful > n ? "; most frames: is the input's up axis (--up) and the subject right?" : "");
    }
    if (!a->quiet) {
      std::printf("labelled %d frames (%ld points: %ld labelled, %ld left unlabelled): %.2f ms per frame tracking, "
                  "%.2f s in %d start%s, mean fit %.1f mm%s\n",
                  n, labelled + unlabelled, labelled, unlabelled,
                  n ? (ms - 1000.0 * result.start_seconds) / n : 0.0, result.start_seconds, result.starts,
                  result.starts == 1 ? "" : "s", rms_n ? rms_sum / rms_n : 0.0,
                  result.extra_markers > 0
                      ? fmt::format(" ({} extra points of the subject modelled, never labelled)", result.extra_markers).c_str()
                      : "");
      if (in.has_truth) {
        std::printf("against %s: precision %.4f recall %.4f F1 %.4f\n", in.truth_from.c_str(), score.precision(),
                    score.recall(), score.f1());
      }
      std::printf("wrote %s/labels.csv, markers.csv, markers.c3d, frames.csv%s, summary.json\n", a->out.c_str(),
                  in.write_points ? ", points.csv" : "");
    }
  });
}

}  // namespace swarmcap::exe
