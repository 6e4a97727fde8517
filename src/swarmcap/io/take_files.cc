#include "swarmcap/io/take_files.h"

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <tuple>
#include <numeric>
#include <utility>

#include <fmt/format.h>

#include "swarmcap/io/take_files_internal.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap {
namespace take_files_internal {

std::string JoinNames(const std::vector<std::string>& names) {
  std::string out;
  for (size_t i = 0; i < names.size(); ++i) {
    if (i > 0) out += ',';
    out += names[i];
  }
  return out;
}

}  // namespace take_files_internal

using namespace take_files_internal;  // NOLINT: this file's own helpers

namespace {

// A CSV file split into lines, with header and field-count checks.
class CsvFile {
 public:
  explicit CsvFile(const std::string& path) : path_(path) {
    lines_ = SplitLines(ReadFileToString(path));
  }

  const std::string& path() const { return path_; }

  // The header's fields; throws when the file is empty.
  std::vector<std::string> HeaderFields(const std::vector<std::string>& expected) const {
    if (lines_.empty() || Trim(lines_[0]).empty()) {
      throw InputError(path_, 1, "header",
                       "expected header '" + JoinNames(expected) + "', got an empty line");
    }
    std::vector<std::string> out;
    for (std::string_view f : SplitDelimited(lines_[0], ',')) out.emplace_back(f);
    return out;
  }

  // Throws unless the header is exactly `columns`.
  void CheckHeader(const std::vector<std::string>& columns) const {
    const std::vector<std::string> got = HeaderFields(columns);
    const size_t n = std::max(got.size(), columns.size());
    for (size_t i = 0; i < n; ++i) {
      if (i < got.size() && i < columns.size() && got[i] == columns[i]) continue;
      const std::string field = i < columns.size() ? columns[i] : "header";
      throw InputError(path_, 1, field,
                       "expected header '" + JoinNames(columns) + "', got " + QuoteInput(lines_[0]));
    }
    columns_ = columns;
  }
  void SetColumns(std::vector<std::string> columns) { columns_ = std::move(columns); }

  // Calls fn(line_number, fields) for every non-blank data row, after
  // checking its field count against the header.
  template <typename Fn>
  void ForEachRow(Fn&& fn) const {
    std::vector<std::string_view> fields;
    for (size_t i = 1; i < lines_.size(); ++i) {
      const int line = static_cast<int>(i) + 1;
      if (Trim(lines_[i]).empty()) continue;
      fields = SplitDelimited(lines_[i], ',');
      if (fields.size() != columns_.size()) {
        const std::string field = fields.size() < columns_.size()
                                      ? columns_[fields.size()]
                                      : "(field " + std::to_string(columns_.size() + 1) + ")";
        throw InputError(path_, line, field,
                         fmt::format("expected {} fields ({}), got {}", columns_.size(),
                                     JoinNames(columns_), fields.size()));
      }
      fn(line, fields);
    }
  }

  int NumDataLinesUpperBound() const {
    return lines_.empty() ? 0 : static_cast<int>(lines_.size()) - 1;
  }

 private:
  std::string path_;
  std::vector<std::string> lines_;
  mutable std::vector<std::string> columns_;
};

}  // namespace

namespace take_files_internal {

int ParseId(std::string_view token, const std::string& path, int line, const char* column,
            int limit, const char* what) {
  const SourceLocation where{path, line, column};
  const long v = ParseInt(token, where, what);
  if (v < 0) {
    throw InputError(where, fmt::format("expected {}, got negative {}", what, v));
  }
  if (v > INT_MAX || (limit >= 0 && v >= limit)) {
    throw InputError(where, fmt::format("{} {} is out of range [0, {})", column, v,
                                        limit >= 0 ? limit : INT_MAX));
  }
  return static_cast<int>(v);
}

std::string MarkerNameList() {
  std::string out;
  for (int m = 0; m < kNumMarkers; ++m) {
    if (m > 0) out += ", ";
    out += MarkerName(m);
  }
  return out;
}

}  // namespace take_files_internal

namespace {

// Sorts frames ascending and applies the same permutation to values.
template <typename T>
void SortByFrame(std::vector<int>* frames, std::vector<T>* values) {
  std::vector<int> order(frames->size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return (*frames)[a] < (*frames)[b]; });
  std::vector<int> sorted_frames(frames->size());
  std::vector<T> sorted_values(values->size());
  for (size_t i = 0; i < order.size(); ++i) {
    sorted_frames[i] = (*frames)[order[i]];
    sorted_values[i] = std::move((*values)[order[i]]);
  }
  *frames = std::move(sorted_frames);
  *values = std::move(sorted_values);
}

void CheckUniqueFrames(const std::vector<int>& frames) {
  std::vector<int> sorted = frames;
  std::sort(sorted.begin(), sorted.end());
  SWARMCAP_CHECK_MSG(std::adjacent_find(sorted.begin(), sorted.end()) == sorted.end(),
                     "duplicate frame in a track");
  SWARMCAP_CHECK_MSG(sorted.empty() || sorted.front() >= 0, "negative frame in a track");
}

}  // namespace

Eigen::Matrix3Xd MarkerTrack::AbsentFrame(int num_markers) {
  return Eigen::Matrix3Xd::Constant(3, num_markers,
                                    std::numeric_limits<double>::quiet_NaN());
}

// ---------------------------------------------------------------- markers

MarkerTrack ReadMarkerCsv(const std::string& path, int num_frames) {
  CsvFile csv(path);
  csv.CheckHeader({"frame", "marker", "x", "y", "z"});
  MarkerTrack track;
  std::map<int, int> slot_of_frame;
  std::vector<std::array<int, kNumMarkers>> line_of;  // 0 = not seen
  static const char* const kAxes[3] = {"x", "y", "z"};
  csv.ForEachRow([&](int line, const std::vector<std::string_view>& f) {
    const int frame = ParseId(f[0], path, line, "frame", num_frames, "a frame id (integer >= 0)");
    const std::string name(Trim(f[1]));
    const int m = MarkerIndex(name);
    if (m < 0) {
      throw InputError(path, line, "marker",
                       "unknown marker " + QuoteInput(name) + " (expected one of " + MarkerNameList() + ")");
    }
    auto [it, inserted] = slot_of_frame.emplace(frame, track.size());
    if (inserted) {
      track.frames.push_back(frame);
      track.positions.push_back(MarkerTrack::AbsentFrame());
      line_of.emplace_back();
      line_of.back().fill(0);
    }
    const int slot = it->second;
    if (line_of[slot][m] != 0) {
      throw InputError(path, line, "marker",
                       fmt::format("duplicate (frame {}, marker {}): already given on line {}",
                                   frame, name, line_of[slot][m]));
    }
    line_of[slot][m] = line;
    for (int k = 0; k < 3; ++k) {
      track.positions[slot](k, m) =
          ParseDouble(f[2 + k], SourceLocation{path, line, kAxes[k]}, "a coordinate in metres");
    }
  });
  SortByFrame(&track.frames, &track.positions);
  return track;
}

void AppendMarkerCsvRows(int frame, const Eigen::Matrix3Xd& p, std::string* out,
                         const std::vector<std::string>* names) {
  const int num_markers = names ? static_cast<int>(names->size()) : kNumMarkers;
  SWARMCAP_CHECK(p.cols() == num_markers);
  for (int m = 0; m < num_markers; ++m) {
    if (!p.col(m).allFinite()) continue;
    fmt::format_to(std::back_inserter(*out), "{},{},{:.10f},{:.10f},{:.10f}\n", frame,
                   names ? std::string_view((*names)[m]) : MarkerName(m), p(0, m), p(1, m), p(2, m));
  }
}

void WriteMarkerCsv(const std::string& path, const MarkerTrack& track) {
  SWARMCAP_CHECK(track.frames.size() == track.positions.size());
  CheckUniqueFrames(track.frames);
  std::string out = kMarkerCsvHeader;
  const std::vector<std::string>* names = track.names.empty() ? nullptr : &track.names;
  for (int i = 0; i < track.size(); ++i) AppendMarkerCsvRows(track.frames[i], track.positions[i], &out, names);
  WriteFileAtomically(path, out);
}

// ------------------------------------------------------------------ poses

PoseTrack ReadPoseCsv(const std::string& path, int expected_num_q, int num_frames) {
  CsvFile csv(path);
  const std::vector<std::string> example = {"frame", "root_tx", "...", "neck_rz"};
  const std::vector<std::string> got = csv.HeaderFields(example);
  const int num_q = static_cast<int>(got.size()) - 1;
  if (num_q < 1 || got[0] != "frame") {
    throw InputError(path, 1, got.empty() || got[0] != "frame" ? "frame" : "header",
                     fmt::format("expected header 'frame,<parameter names>' (root_tx,... or q0,...,q{{N-1}}) with N "
                                 ">= 1 parameters, got {}",
                                 QuoteInput(JoinNames(got))));
  }
  // Older files: q0..q{N-1}. Otherwise the parameters' names.
  std::vector<std::string> columns = {"frame"};
  bool numbered = true;
  for (int i = 0; i < num_q; ++i) {
    columns.push_back(fmt::format("q{}", i));
    numbered = numbered && got[1 + i] == columns.back();
  }
  // A q-numbered header with a wrong number is a broken old file, not names.
  auto is_q_number = [](const std::string& n) {
    return n.size() >= 2 && n[0] == 'q' && n.find_first_not_of("0123456789", 1) == std::string::npos;
  };
  if (!numbered && std::any_of(got.begin() + 1, got.end(), is_q_number)) csv.CheckHeader(columns);
  std::vector<std::string> names;
  if (!numbered) {
    std::map<std::string, int> seen;
    for (int i = 0; i < num_q; ++i) {
      const std::string& n = got[1 + i];
      const bool ok = !n.empty() && n.size() <= 64 &&
                      n.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_") ==
                          std::string::npos;
      if (!ok) {
        throw InputError(path, 1, fmt::format("column {}", i + 2),
                         fmt::format("a pose parameter name is letters, digits and '_', got {}", QuoteInput(n)));
      }
      if (!seen.emplace(n, i).second) {
        throw InputError(path, 1, n, fmt::format("pose parameter {} given twice (columns {} and {})", QuoteInput(n),
                                                 seen[n] + 2, i + 2));
      }
      names.push_back(n);
    }
    columns = got;
  }
  csv.SetColumns(columns);
  if (expected_num_q >= 0 && num_q != expected_num_q) {
    throw InputError(path, 1, "header",
                     fmt::format("expected {} pose parameters, got {}", expected_num_q, num_q));
  }
  PoseTrack track;
  std::map<int, int> line_of_frame;
  csv.ForEachRow([&](int line, const std::vector<std::string_view>& f) {
    const int frame = ParseId(f[0], path, line, "frame", num_frames, "a frame id (integer >= 0)");
    auto [it, inserted] = line_of_frame.emplace(frame, line);
    if (!inserted) {
      throw InputError(path, line, "frame",
                       fmt::format("duplicate frame {}: already given on line {}", frame,
                                   it->second));
    }
    Eigen::VectorXd q(num_q);
    for (int i = 0; i < num_q; ++i) {
      q[i] = ParseDouble(f[1 + i], SourceLocation{path, line, columns[1 + i]}, "a number");
    }
    track.frames.push_back(frame);
    track.q.push_back(std::move(q));
  });
  SortByFrame(&track.frames, &track.q);
  track.names = std::move(names);
  return track;
}

std::string PoseCsvHeader(const std::vector<std::string>& names, int num_q) {
  std::string out = "frame";
  if (!names.empty()) {
    for (const std::string& n : names) fmt::format_to(std::back_inserter(out), ",{}", n);
  } else {
    // An empty track still needs N for its header; with none, write q0 only.
    for (int i = 0; i < std::max(num_q, 1); ++i) fmt::format_to(std::back_inserter(out), ",q{}", i);
  }
  out.push_back('\n');
  return out;
}

void AppendPoseCsvRow(int frame, const Eigen::VectorXd& q, std::string* out) {
  SWARMCAP_CHECK_MSG(q.allFinite(), "non-finite pose parameter");
  fmt::format_to(std::back_inserter(*out), "{}", frame);
  for (Eigen::Index k = 0; k < q.size(); ++k) fmt::format_to(std::back_inserter(*out), ",{:.9f}", q[k]);
  out->push_back('\n');
}

void WritePoseCsv(const std::string& path, const PoseTrack& track) {
  SWARMCAP_CHECK(track.frames.size() == track.q.size());
  CheckUniqueFrames(track.frames);
  const int num_q = track.q.empty() ? 0 : static_cast<int>(track.q[0].size());
  SWARMCAP_CHECK_MSG(track.q.empty() || num_q >= 1, "a pose track needs at least one q");
  SWARMCAP_CHECK_MSG(track.names.empty() || track.q.empty() || track.names.size() == static_cast<size_t>(num_q),
                     "a pose track's names must match its parameters");
  std::string out = PoseCsvHeader(track.names, num_q);
  for (int i = 0; i < track.size(); ++i) {
    SWARMCAP_CHECK(track.q[i].size() == num_q);
    AppendPoseCsvRow(track.frames[i], track.q[i], &out);
  }
  WriteFileAtomically(path, out);
}

// ------------------------------------------------------------- detections

Detections::Detections(int num_frames, int num_views) : Detections(num_frames, num_views, 0, num_frames) {}

Detections::Detections(int num_frames, int num_views, int first_frame, int window_frames)
    : num_frames_(num_frames), num_views_(num_views), first_frame_(first_frame), window_frames_(window_frames) {
  SWARMCAP_CHECK(num_frames >= 0 && num_views >= 0);
  SWARMCAP_CHECK(first_frame >= 0 && window_frames >= 0 && first_frame + window_frames <= std::max(num_frames, 0));
  points_.assign(static_cast<size_t>(window_frames) * num_views, Eigen::Matrix2Xd(2, 0));
}

const Eigen::Matrix2Xd& Detections::At(int frame, int view) const {
  SWARMCAP_CHECK(frame >= first_frame_ && frame < first_frame_ + window_frames_ && view >= 0 && view < num_views_);
  return points_[static_cast<size_t>(frame - first_frame_) * num_views_ + view];
}

Eigen::Matrix2Xd& Detections::Mutable(int frame, int view) {
  SWARMCAP_CHECK(frame >= first_frame_ && frame < first_frame_ + window_frames_ && view >= 0 && view < num_views_);
  return points_[static_cast<size_t>(frame - first_frame_) * num_views_ + view];
}

long Detections::TotalCount() const {
  long n = 0;
  for (const auto& p : points_) n += p.cols();
  return n;
}

Detections ReadDetectionsCsv(const std::string& path, int num_frames, int num_views,
                             DetectionsCsvStats* stats) {
  SWARMCAP_CHECK(num_frames >= 0 && num_views >= 0);
  CsvFile csv(path);
  csv.CheckHeader({"frame", "view", "u", "v"});
  struct Row {
    int slot;
    double u, v;
  };
  std::vector<Row> rows;
  rows.reserve(csv.NumDataLinesUpperBound());
  std::vector<int> count(static_cast<size_t>(num_frames) * num_views, 0);
  DetectionsCsvStats st;
  std::set<std::tuple<int, double, double>> seen;
  int last_frame = -1;
  csv.ForEachRow([&](int line, const std::vector<std::string_view>& f) {
    const int frame = ParseId(f[0], path, line, "frame", num_frames, "a frame id (integer >= 0)");
    const int view = ParseId(f[1], path, line, "view", num_views, "a view id (integer >= 0)");
    const double u = ParseDouble(f[2], SourceLocation{path, line, "u"}, "a pixel coordinate");
    const double v = ParseDouble(f[3], SourceLocation{path, line, "v"}, "a pixel coordinate");
    const int slot = frame * num_views + view;
    rows.push_back({slot, u, v});
    ++count[slot];
    ++st.rows;
    if (frame < last_frame && st.out_of_order_rows++ == 0) st.first_out_of_order_line = line;
    last_frame = frame;
    if (!seen.emplace(slot, u, v).second && st.duplicate_rows++ == 0) st.first_duplicate_line = line;
  });
  if (stats) *stats = st;
  Detections det(num_frames, num_views);
  std::vector<int> filled(count.size(), 0);
  for (int f = 0; f < num_frames; ++f) {
    for (int v = 0; v < num_views; ++v) det.Mutable(f, v).resize(2, count[f * num_views + v]);
  }
  for (const Row& r : rows) {
    const int f = r.slot / num_views, v = r.slot % num_views;
    det.Mutable(f, v).col(filled[r.slot]++) << r.u, r.v;
  }
  return det;
}

void WriteDetectionsCsv(const std::string& path, const Detections& detections) {
  fmt::memory_buffer out;
  fmt::format_to(std::back_inserter(out), "frame,view,u,v\n");
  for (int f = 0; f < detections.num_frames(); ++f) {
    for (int v = 0; v < detections.num_views(); ++v) {
      const Eigen::Matrix2Xd& p = detections.At(f, v);
      SWARMCAP_CHECK_MSG(p.allFinite(), "non-finite detection");
      for (Eigen::Index k = 0; k < p.cols(); ++k) {
        fmt::format_to(std::back_inserter(out), "{},{},{:.7f},{:.7f}\n", f, v, p(0, k), p(1, k));
      }
    }
  }
  WriteFileAtomically(path, fmt::to_string(out));
}

std::vector<std::pair<int, int>> DetectionRowSlots(const std::string& detections_path, int num_frames,
                                                   int num_views, std::vector<int>* slot_counts) {
  SWARMCAP_CHECK(num_frames >= 0 && num_views >= 0);
  CsvFile det(detections_path);
  det.CheckHeader({"frame", "view", "u", "v"});
  std::vector<std::pair<int, int>> where;
  std::vector<int> count(static_cast<size_t>(num_frames) * num_views, 0);
  det.ForEachRow([&](int line, const std::vector<std::string_view>& f) {
    const int frame = ParseId(f[0], detections_path, line, "frame", num_frames, "a frame id (integer >= 0)");
    const int view = ParseId(f[1], detections_path, line, "view", num_views, "a view id (integer >= 0)");
    const int slot = frame * num_views + view;
    where.emplace_back(slot, count[slot]++);
  });
  if (slot_counts) *slot_counts = std::move(count);
  return where;
}

void WriteRowLabelsCsv(const std::string& path, const std::vector<std::pair<int, int>>& slots,
                       const std::vector<std::vector<int>>& labels, const std::vector<std::string>& names) {
  fmt::memory_buffer out;
  fmt::format_to(std::back_inserter(out), "row,marker\n");
  for (size_t r = 0; r < slots.size(); ++r) {
    const auto [slot, index] = slots[r];
    SWARMCAP_CHECK(slot >= 0 && static_cast<size_t>(slot) < labels.size());
    SWARMCAP_CHECK(index >= 0 && static_cast<size_t>(index) < labels[slot].size());
    const int m = labels[slot][index];
    SWARMCAP_CHECK(m >= -1 && m < static_cast<int>(names.size()));
    fmt::format_to(std::back_inserter(out), "{},{}\n", r, m < 0 ? std::string_view() : std::string_view(names[m]));
  }
  WriteFileAtomically(path, fmt::to_string(out));
}

DetectionLabels ReadDetectionLabelsCsv(const std::string& path, const std::string& detections_path,
                                       int num_frames, int num_views, const std::vector<std::string>* names) {
  SWARMCAP_CHECK(num_frames >= 0 && num_views >= 0);
  // Where every data row of detections.csv lands in memory: (slot, index).
  std::vector<int> count;
  const std::vector<std::pair<int, int>> where = DetectionRowSlots(detections_path, num_frames, num_views, &count);
  DetectionLabels out;
  out.num_views = num_views;
  if (names) out.names = *names;
  out.labels.resize(count.size());
  for (size_t s = 0; s < count.size(); ++s) out.labels[s].assign(count[s], -1);
  std::vector<int> seen_line(where.size(), 0);
  CsvFile csv(path);
  csv.CheckHeader({"row", "marker"});
  csv.ForEachRow([&](int line, const std::vector<std::string_view>& f) {
    const int row = ParseId(f[0], path, line, "row", static_cast<int>(where.size()),
                            "a data row of detections.csv (integer >= 0)");
    if (seen_line[row] != 0) {
      throw InputError(path, line, "row", fmt::format("row {} is labelled twice (first on line {})", row, seen_line[row]));
    }
    seen_line[row] = line;
    const std::string_view name = Trim(f[1]);
    int marker = -1;
    if (!name.empty()) {
      if (names) {
        const auto it = std::find(names->begin(), names->end(), name);
        if (it == names->end()) {
          throw InputError(path, line, "marker",
                           fmt::format("unknown marker '{}' (not a marker of the take; empty for a ghost or a false "
                                       "positive)",
                                       name));
        }
        marker = static_cast<int>(it - names->begin());
      } else {
        marker = MarkerIndex(name);
      }
      if (marker < 0) {
        throw InputError(path, line, "marker",
                         fmt::format("unknown marker '{}' (known: {}; empty for a false positive)", name, MarkerNameList()));
      }
    }
    out.labels[where[row].first][where[row].second] = marker;
  });
  for (size_t r = 0; r < seen_line.size(); ++r) {
    if (seen_line[r] == 0) {
      throw InputError(path, 0, "row",
                       fmt::format("detections.csv has {} data rows but row {} has no label", where.size(), r));
    }
  }
  return out;
}

void WriteDetectionLabelsCsv(const std::string& path, const Detections& detections, const DetectionLabels& labels) {
  SWARMCAP_CHECK(labels.num_views == detections.num_views());
  SWARMCAP_CHECK(labels.labels.size() == static_cast<size_t>(detections.num_frames()) * detections.num_views());
  fmt::memory_buffer out;
  fmt::format_to(std::back_inserter(out), "row,marker\n");
  long row = 0;
  for (int f = 0; f < detections.num_frames(); ++f) {
    for (int v = 0; v < detections.num_views(); ++v) {
      const std::vector<int>& l = labels.At(f, v);
      SWARMCAP_CHECK(static_cast<Eigen::Index>(l.size()) == detections.At(f, v).cols());
      const int num_markers = labels.names.empty() ? kNumMarkers : static_cast<int>(labels.names.size());
      for (int m : l) {
        SWARMCAP_CHECK(m >= -1 && m < num_markers);
        const std::string_view name =
            m < 0 ? std::string_view() : labels.names.empty() ? MarkerName(m) : std::string_view(labels.names[m]);
        fmt::format_to(std::back_inserter(out), "{},{}\n", row++, name);
      }
    }
  }
  WriteFileAtomically(path, fmt::to_string(out));
}

}  // namespace swarmcap
