#include "swarmcap/eval/metrics.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <fmt/format.h>

#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap {
namespace {

// frame -> index into the track; throws on a duplicate frame.
std::map<int, int> IndexFrames(const MarkerTrack& track, const std::string& label, int num_markers) {
  SWARMCAP_CHECK(track.frames.size() == track.positions.size());
  std::map<int, int> index;
  for (int i = 0; i < track.size(); ++i) {
    SWARMCAP_CHECK(track.positions[i].cols() == num_markers);
    if (!index.emplace(track.frames[i], i).second) {
      throw InputError(label, 0, "frame",
                       fmt::format("frame {} appears more than once", track.frames[i]));
    }
  }
  return index;
}

// Mean and population standard deviation; NaN for an empty set.
void MeanStd(const std::vector<double>& v, double* mean, double* std_dev) {
  if (v.empty()) {
    *mean = *std_dev = kEvalNaN;
    return;
  }
  double sum = 0;
  for (double x : v) sum += x;
  const double m = sum / static_cast<double>(v.size());
  double ss = 0;
  for (double x : v) ss += (x - m) * (x - m);
  *mean = m;
  *std_dev = std::sqrt(ss / static_cast<double>(v.size()));
}

double MeanOf(const std::vector<double>& v) {
  if (v.empty()) return kEvalNaN;
  double sum = 0;
  for (double x : v) sum += x;
  return sum / static_cast<double>(v.size());
}

std::string FramesPreview(const std::vector<int>& frames) {
  std::string out;
  const size_t n = std::min<size_t>(frames.size(), 5);
  for (size_t i = 0; i < n; ++i) out += (i ? ", " : "") + std::to_string(frames[i]);
  if (frames.size() > n) out += ", ...";
  return out;
}

nlohmann::json Number(double v) {
  if (!std::isfinite(v)) return nullptr;
  return v;
}

std::string Mm(double v, const char* unit = " mm") {
  if (!std::isfinite(v)) return "undefined";
  return fmt::format("{:.2f}{}", v, unit);
}

std::string CsvNumber(double v) {
  if (!std::isfinite(v)) return "nan";
  return fmt::format("{:.6f}", v);
}

}  // namespace

bool EvalOptions::IsValid(std::string* error) const {
  if (!(threshold_mm > 0 && threshold_mm <= 1e6)) {
    if (error) *error = fmt::format("threshold_mm (--threshold-mm) must be in (0, 1e6], got {}", threshold_mm);
    return false;
  }
  return true;
}

EvalAccumulator::EvalAccumulator(const EvalOptions& options) : options_(options) {
  std::string error;
  if (!options.IsValid(&error)) throw UsageError(error);
  r_.threshold_mm = options.threshold_mm;
  r_.num_markers = options.marker_names.empty() ? kNumMarkers : static_cast<int>(options.marker_names.size());
  marker_sum_.assign(r_.num_markers, 0.0);
  marker_count_.assign(r_.num_markers, 0);
}

void EvalAccumulator::AddMissingInEstimate(int frame) { r_.missing_in_estimate.push_back(frame); }
void EvalAccumulator::AddMissingInTruth(int frame) { r_.missing_in_truth.push_back(frame); }

void EvalAccumulator::Add(int frame, const Eigen::Matrix3Xd& x, const Eigen::Matrix3Xd& y) {
  const int num_markers = r_.num_markers;
  SWARMCAP_CHECK(x.cols() == num_markers && y.cols() == num_markers);
  SWARMCAP_CHECK(r_.per_frame.empty() || frame > r_.per_frame.back().frame);
  FrameEval fe;
  fe.frame = frame;
  double sum = 0, sum_matched = 0;
  for (int m = 0; m < num_markers; ++m) {
    if (!x.col(m).allFinite()) continue;
    ++fe.num_truth;
    if (!y.col(m).allFinite()) continue;
    ++fe.num_estimated;
    const double e = 1000.0 * (x.col(m) - y.col(m)).norm();
    sum += e;
    all_errors_.push_back(e);
    marker_sum_[m] += e;
    ++marker_count_[m];
    if (e < options_.threshold_mm) {
      ++fe.matched;
      sum_matched += e;
    }
  }
  if (fe.num_truth == 0) {
    ++r_.frames_without_truth;
  } else {
    fe.mmta_pct = 100.0 * fe.matched / fe.num_truth;
    frame_mmta_.push_back(fe.mmta_pct);
    if (fe.num_estimated == 0) {
      ++r_.frames_without_estimate;
    } else {
      fe.mean_mm = sum / fe.num_estimated;
      frame_means_.push_back(fe.mean_mm);
    }
    if (fe.matched == 0) {
      ++r_.frames_without_match;
    } else {
      fe.mmtp_mm = sum_matched / fe.matched;
      frame_mmtp_.push_back(fe.mmtp_mm);
    }
  }
  r_.truth_markers += fe.num_truth;
  r_.estimated_markers += fe.num_estimated;
  r_.matched_markers += fe.matched;
  matched_sum_ += sum_matched;
  r_.per_frame.push_back(fe);
}

EvalResult EvalAccumulator::Finish(int truth_frames, int estimate_frames) {
  EvalResult r = std::move(r_);
  if (!options_.allow_missing) {
    if (!r.missing_in_estimate.empty()) {
      throw InputError(options_.estimate_label, 0, "frame",
                       fmt::format("{} frame(s) of the truth have no estimate ({}); allow "
                                   "missing frames to evaluate the common ones (swarmcap eval --allow-missing)",
                                   r.missing_in_estimate.size(), FramesPreview(r.missing_in_estimate)));
    }
    if (!r.missing_in_truth.empty()) {
      throw InputError(options_.truth_label, 0, "frame",
                       fmt::format("{} frame(s) of the estimate have no truth ({}); allow "
                                   "missing frames to evaluate the common ones (swarmcap eval --allow-missing)",
                                   r.missing_in_truth.size(), FramesPreview(r.missing_in_truth)));
    }
  }
  if (r.per_frame.empty()) {
    throw InputError(options_.estimate_label, 0, "frame",
                     fmt::format("no frame in common with the truth ({} vs {} frames)", estimate_frames,
                                 truth_frames));
  }
  r.num_frames = static_cast<int>(r.per_frame.size());
  if (options_.marker_names.empty()) {
    r.marker_names.reserve(kNumMarkers);
    for (int m = 0; m < kNumMarkers; ++m) r.marker_names.emplace_back(MarkerName(m));
  } else {
    r.marker_names = options_.marker_names;
  }
  r.missing_estimates = r.truth_markers - r.estimated_markers;

  MeanStd(frame_means_, &r.mean_mm, &r.std_mm);
  r.mmta_pct = MeanOf(frame_mmta_);
  r.mmtp_mm = MeanOf(frame_mmtp_);

  MeanStd(all_errors_, &r.pooled.mean_mm, &r.pooled.std_mm);
  r.pooled.mmta_pct =
      r.truth_markers > 0 ? 100.0 * static_cast<double>(r.matched_markers) / r.truth_markers : kEvalNaN;
  r.pooled.mmtp_mm = r.matched_markers > 0 ? matched_sum_ / r.matched_markers : kEvalNaN;

  r.per_marker_mean_mm.resize(r.num_markers);
  for (int m = 0; m < r.num_markers; ++m) {
    r.per_marker_mean_mm[m] = marker_count_[m] > 0 ? marker_sum_[m] / marker_count_[m] : kEvalNaN;
  }
  return r;
}

EvalResult Evaluate(const MarkerTrack& truth, const MarkerTrack& estimate,
                    const EvalOptions& options_in) {
  EvalOptions options = options_in;
  if (options.marker_names.empty()) options.marker_names = truth.names;
  EvalAccumulator acc(options);
  const int num_markers = options.marker_names.empty() ? kNumMarkers : static_cast<int>(options.marker_names.size());
  const std::map<int, int> truth_index = IndexFrames(truth, options.truth_label, num_markers);
  const std::map<int, int> estimate_index = IndexFrames(estimate, options.estimate_label, num_markers);
  std::vector<std::pair<int, int>> common;  // (truth index, estimate index)
  for (const auto& [frame, i] : truth_index) {
    auto it = estimate_index.find(frame);
    if (it == estimate_index.end()) {
      acc.AddMissingInEstimate(frame);
    } else {
      common.emplace_back(i, it->second);
    }
  }
  for (const auto& [frame, i] : estimate_index) {
    if (!truth_index.count(frame)) acc.AddMissingInTruth(frame);
  }
  for (const auto& [ti, ei] : common) acc.Add(truth.frames[ti], truth.positions[ti], estimate.positions[ei]);
  return acc.Finish(truth.size(), estimate.size());
}

nlohmann::json EvalResultToJson(const EvalResult& r) {
  nlohmann::json j;
  j["frames"] = r.num_frames;
  j["markers"] = r.num_markers;
  j["mean_mm"] = Number(r.mean_mm);
  j["std_mm"] = Number(r.std_mm);
  j["mmta_pct"] = Number(r.mmta_pct);
  j["mmtp_mm"] = Number(r.mmtp_mm);
  j["pooled"] = {{"mean_mm", Number(r.pooled.mean_mm)},
                 {"std_mm", Number(r.pooled.std_mm)},
                 {"mmta_pct", Number(r.pooled.mmta_pct)},
                 {"mmtp_mm", Number(r.pooled.mmtp_mm)}};
  nlohmann::json per_marker = nlohmann::json::object();
  for (size_t m = 0; m < r.marker_names.size() && m < r.per_marker_mean_mm.size(); ++m) {
    per_marker[r.marker_names[m]] = Number(r.per_marker_mean_mm[m]);
  }
  j["per_marker_mean_mm"] = per_marker;
  j["threshold_mm"] = r.threshold_mm;
  j["frames_without_match"] = r.frames_without_match;
  j["missing_in_estimate"] = r.missing_in_estimate;
  j["missing_in_truth"] = r.missing_in_truth;
  j["counts"] = {{"frames_without_truth", r.frames_without_truth},
                 {"frames_without_estimate", r.frames_without_estimate},
                 {"missing_in_estimate", r.missing_in_estimate.size()},
                 {"missing_in_truth", r.missing_in_truth.size()},
                 {"truth_markers", r.truth_markers},
                 {"estimated_markers", r.estimated_markers},
                 {"matched_markers", r.matched_markers},
                 {"missing_estimates", r.missing_estimates}};
  return j;
}

std::string EvalResultToText(const EvalResult& r) {
  std::string out;
  out += fmt::format("{} frames, {} markers, threshold {:.1f} mm\n", r.num_frames, r.num_markers,
                     r.threshold_mm);
  out += fmt::format("frame-averaged: mean {}  std {}  MMTA {}  MMTP {}\n", Mm(r.mean_mm),
                     Mm(r.std_mm), Mm(r.mmta_pct, " %"), Mm(r.mmtp_mm));
  out += fmt::format("pooled:         mean {}  std {}  MMTA {}  MMTP {}\n", Mm(r.pooled.mean_mm),
                     Mm(r.pooled.std_mm), Mm(r.pooled.mmta_pct, " %"), Mm(r.pooled.mmtp_mm));
  // The three worst markers, to show where the error is.
  std::vector<int> order;
  for (int m = 0; m < static_cast<int>(r.per_marker_mean_mm.size()); ++m) {
    if (std::isfinite(r.per_marker_mean_mm[m])) order.push_back(m);
  }
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return r.per_marker_mean_mm[a] > r.per_marker_mean_mm[b];
  });
  if (!order.empty()) {
    out += "worst markers:";
    for (size_t i = 0; i < std::min<size_t>(3, order.size()); ++i) {
      out += fmt::format(" {} {}", r.marker_names[order[i]], Mm(r.per_marker_mean_mm[order[i]]));
    }
    out += "\n";
  }
  if (r.frames_without_match > 0) {
    out += fmt::format("{} frame(s) without any match (the paper's tables print MMTP NaN)\n",
                       r.frames_without_match);
  }
  if (r.missing_estimates > 0) {
    out += fmt::format("{} of {} marker estimates missing (counted as misses)\n",
                       r.missing_estimates, r.truth_markers);
  }
  if (!r.missing_in_estimate.empty() || !r.missing_in_truth.empty()) {
    out += fmt::format("frames missing in the estimate: {}, in the truth: {}\n",
                       r.missing_in_estimate.size(), r.missing_in_truth.size());
  }
  return out;
}

void WritePerFrameCsv(const std::string& path, const EvalResult& result) {
  std::string out = std::string(kPerFrameCsvHeader) + "\n";
  for (const FrameEval& f : result.per_frame) {
    out += fmt::format("{},{},{},{},{}\n", f.frame, CsvNumber(f.mean_mm), CsvNumber(f.mmta_pct),
                       CsvNumber(f.mmtp_mm), f.matched);
  }
  WriteFileAtomically(path, out);
}

}  // namespace swarmcap
