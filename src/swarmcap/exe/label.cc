// swarmcap label: label the 3-D points of a C3D recording with a calibrated
// subject (labels dropped: every recorded point, labelled or not, is an
// unlabelled point to it), and score the result against the file's labels.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "swarmcap/exe/commands.h"
#include "swarmcap/exe/pipeline.h"
#include "swarmcap/io/c3d.h"
#include "swarmcap/io/output_folder.h"
#include "swarmcap/subject/label_points.h"
#include "swarmcap/subject/subject.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/progress.h"
#include "swarmcap/util/text.h"

namespace swarmcap::exe {
namespace {

struct LabelArgs {
  std::string c3d, subject, frames, out;
  double gate_mm = 40.0;
  bool force = false, quiet = false;
};

void ParseRange(const std::string& text, const C3dData& data, int* begin, int* end) {
  *begin = data.first_frame;
  *end = data.last_frame() + 1;
  if (text.empty()) return;
  const size_t colon = text.find(':');
  if (colon == std::string::npos) throw UsageError("--frames expects A:B, got " + QuoteInput(text));
  SourceLocation where{"--frames", 0, ""};
  try {
    const std::string a = text.substr(0, colon), b = text.substr(colon + 1);
    if (!a.empty()) *begin = static_cast<int>(std::clamp<long>(ParseInt(a, where, "a frame number"), -1, 1L << 30));
    if (!b.empty()) *end = static_cast<int>(std::clamp<long>(ParseInt(b, where, "a frame number"), -1, 1L << 30));
  } catch (const InputError& e) {
    throw UsageError(std::string("--frames: ") + e.message());
  }
  if (*begin < data.first_frame || *end > data.last_frame() + 1 || *end <= *begin) {
    throw UsageError(fmt::format("--frames {} is outside {} (its frames are {}..{}, end exclusive {})",
                                 QuoteInput(text), data.path, data.first_frame, data.last_frame(),
                                 data.last_frame() + 1));
  }
}

}  // namespace

void AddLabelCommand(CLI::App& app) {
  auto a = std::make_shared<LabelArgs>();
  CLI::App* cmd = app.add_subcommand(
      "label", "Label the 3-D points of a C3D recording with a calibrated subject (swarmcap subject), and score "
               "the labels against the file's own");
  cmd->add_option("--c3d", a->c3d, "recording whose points to label (its labels are used only to score)")->required();
  cmd->add_option("--subject", a->subject, "subject folder (subject.json) from swarmcap subject")->required();
  cmd->add_option("--frames", a->frames, "frames A:B of the recording (its own frame numbers, B exclusive)");
  cmd->add_option("--gate-mm", a->gate_mm, "a marker takes no point farther than this (1..1000 mm)")
      ->capture_default_str();
  cmd->add_option("--out", a->out, "folder to write (labels.csv, markers.c3d, summary.json)")->required();
  cmd->add_flag("--quiet", a->quiet, "print nothing but warnings and errors");
  AddForceFlag(cmd, &a->force);
  cmd->callback([a] {
    if (!(a->gate_mm >= 1.0 && a->gate_mm <= 1000.0)) throw UsageError("--gate-mm must be in [1, 1000]");
    const std::string subject_path =
        std::filesystem::is_directory(a->subject) ? a->subject + "/subject.json" : a->subject;
    OutputFolder out(a->out, OutputRule{"label", a->force, {a->c3d, a->subject}});
    const Subject subject = ReadSubjectJson(subject_path);
    const C3dData data = ReadC3d(a->c3d);
    int begin, end;
    ParseRange(a->frames, data, &begin, &end);
    const double mpu = data.MetresPerUnit();
    if (!(mpu > 0)) throw InputError(data.path, 0, "POINT:UNITS", QuoteInput(data.units) + " is not a length unit");

    // The points: every labelled trajectory and unlabelled reconstruction
    // (not a model's outputs or segment axes), with its true label.
    const std::vector<C3dPointKind> kinds = ClassifyPoints(data);
    std::vector<int> true_marker(data.num_points, -1);
    std::vector<char> used(data.num_points, 0);
    bool has_labels = false;
    for (int p = 0; p < data.num_points; ++p) {
      if (kinds[p] != C3dPointKind::kMarker && kinds[p] != C3dPointKind::kUnlabelled) continue;
      used[p] = 1;
      if (kinds[p] == C3dPointKind::kMarker) {
        true_marker[p] = subject.FindMarker(data.labels[p]);
        has_labels = has_labels || true_marker[p] >= 0;
      }
    }
    const int n = end - begin;
    std::vector<std::vector<Eigen::Vector3d>> points(n);
    std::vector<std::vector<int>> point_ids(n), truth(n);
    for (int i = 0; i < n; ++i) {
      const int f = begin - data.first_frame + i;
      for (int p = 0; p < data.num_points; ++p) {
        if (!used[p] || data.Missing(f, p)) continue;
        const size_t s = data.Index(f, p);
        const Eigen::Vector3d x(data.xyz[3 * s], data.xyz[3 * s + 1], data.xyz[3 * s + 2]);
        points[i].push_back(subject.world_from_lab * (mpu * x));
        point_ids[i].push_back(p);
        truth[i].push_back(true_marker[p]);
      }
    }
    PointLabelOptions options;
    options.gate_m = a->gate_mm / 1000.0;
    const PointLabelling result = LabelPoints(subject, points, options);
    const LabelScore score = ScoreLabels(result.labels, truth);

    // labels.csv: one row per point of every frame.
    std::ostringstream csv;
    csv << "frame,point,marker\n";
    long labelled = 0, ghosts = 0;
    for (int i = 0; i < n; ++i) {
      for (size_t k = 0; k < points[i].size(); ++k) {
        const int m = result.labels[i][k];
        csv << (begin + i) << ',' << point_ids[i][k] << ',' << (m >= 0 ? subject.markers[m].label : "") << '\n';
        (m >= 0 ? labelled : ghosts)++;
      }
    }
    WriteFileAtomically(out.Path("labels.csv"), csv.str());

    // markers.c3d: the subject's markers as labelled, in the file's axes and units.
    C3dData c;
    c.path = out.Path("markers.c3d");
    c.rate_hz = data.rate_hz;
    c.units = data.units;
    c.point_scale = -1.0;
    c.first_frame = begin;
    c.num_frames = n;
    c.num_points = static_cast<int>(subject.markers.size());
    for (const SubjectMarker& m : subject.markers) c.labels.push_back(m.label);
    c.descriptions.assign(c.num_points, "");
    c.AllocateSamples();
    for (int i = 0; i < n; ++i) {
      for (size_t k = 0; k < points[i].size(); ++k) {
        const int m = result.labels[i][k];
        if (m < 0) continue;
        const int f_src = begin - data.first_frame + i;
        const size_t src = data.Index(f_src, point_ids[i][k]);
        const size_t dst = c.Index(i, m);
        for (int j = 0; j < 3; ++j) c.xyz[3 * dst + j] = data.xyz[3 * src + j];
        c.residual[dst] = std::max(0.0f, data.residual[src]);
        c.camera_mask[dst] = data.camera_mask[src];
      }
    }
    WriteC3d(c, out.Path("markers.c3d"));

    double rms_sum = 0;
    int rms_n = 0;
    for (double r : result.rms_mm) {
      if (std::isfinite(r)) rms_sum += r, ++rms_n;
    }
    nlohmann::ordered_json j;
    j["format"] = "swarmcap-labels";
    j["c3d"] = a->c3d;
    j["subject"] = subject_path;
    j["frames"] = {begin, end};
    j["points"] = labelled + ghosts;
    j["labelled"] = labelled;
    j["unlabelled"] = ghosts;
    j["gate_mm"] = a->gate_mm;
    j["mean_fit_rms_mm"] = rms_n ? rms_sum / rms_n : 0.0;
    if (has_labels) {
      j["score"] = {{"against", "the file's own labels"}, {"precision", score.precision()},
                    {"recall", score.recall()}, {"f1", score.f1()}, {"true_positives", score.true_positives},
                    {"false_positives", score.false_positives}, {"false_negatives", score.false_negatives}};
    }
    WriteFileAtomically(out.Path("summary.json"), j.dump(2) + "\n");
    out.Commit();
    if (!a->quiet) {
      std::printf("labelled %d frames (%ld points: %ld labelled, %ld left unlabelled), mean fit %.1f mm\n", n,
                  labelled + ghosts, labelled, ghosts, rms_n ? rms_sum / rms_n : 0.0);
      if (has_labels) {
        std::printf("against the file's labels: precision %.4f recall %.4f F1 %.4f\n", score.precision(),
                    score.recall(), score.f1());
      }
      std::printf("wrote %s/labels.csv, markers.c3d, summary.json\n", a->out.c_str());
    }
  });
}

}  // namespace swarmcap::exe
