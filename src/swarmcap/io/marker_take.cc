#include "swarmcap/io/marker_take.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <limits>
#include <map>
#include <set>

#include "swarmcap/camera/calibration_io.h"
#include "swarmcap/io/take_files_internal.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap {
namespace {

using take_files_internal::JoinNames;
using take_files_internal::ParseId;

// Lines of a CSV with an exact header; calls fn(line, fields) per data row.
template <typename Fn>
void ForEachCsvRow(const std::string& path, const std::vector<std::string>& header, Fn&& fn) {
  const std::vector<std::string> lines = SplitLines(ReadFileToString(path));
  const std::string want = JoinNames(header);
  if (lines.empty() || Trim(lines[0]) != want) {
    throw InputError(path, 1, "header",
                     "expected header '" + want + "', got " + QuoteInput(lines.empty() ? "" : lines[0]));
  }
  for (size_t i = 1; i < lines.size(); ++i) {
    const int line = static_cast<int>(i) + 1;
    if (Trim(lines[i]).empty()) continue;
    const std::vector<std::string_view> f = SplitDelimited(lines[i], ',');
    if (f.size() != header.size()) {
      const std::string field =
          f.size() < header.size() ? header[f.size()] : "(field " + std::to_string(header.size() + 1) + ")";
      throw InputError(path, line, field,
                       fmt::format("expected {} fields ({}), got {}", header.size(), want, f.size()));
    }
    fn(line, f);
  }
}

int NameIndex(const std::vector<std::string>& names, std::string_view name) {
  const auto it = std::find(names.begin(), names.end(), name);
  return it == names.end() ? -1 : static_cast<int>(it - names.begin());
}

}  // namespace

long PointFrames::TotalCount() const {
  long n = 0;
  for (const Eigen::Matrix3Xd& p : points) n += p.cols();
  return n;
}

bool IsRecordedMarkerTake(const TakeInfo& info) {
  return info.markers.is_object() && info.markers.value("model", std::string()) == kRecordedMarkerModel;
}

std::vector<std::string> TakeMarkerLabels(const TakeInfo& info, const std::string& take_json_path) {
  const nlohmann::json& m = info.markers;
  if (!m.is_object() || !m.contains("labels") || !m["labels"].is_array() || m["labels"].empty()) {
    throw InputError(take_json_path, 0, "markers.labels", "expected a non-empty array of marker labels");
  }
  std::vector<std::string> names;
  std::set<std::string> seen;
  for (size_t i = 0; i < m["labels"].size(); ++i) {
    const nlohmann::json& l = m["labels"][i];
    const std::string field = fmt::format("markers.labels[{}]", i);
    if (!l.is_string() || l.get<std::string>().empty())
      throw InputError(take_json_path, 0, field, "expected a non-empty string");
    const std::string name = l.get<std::string>();
    if (name.find(',') != std::string::npos)
      throw InputError(take_json_path, 0, field, "a label may not hold ','");
    if (!seen.insert(name).second) throw InputError(take_json_path, 0, field, "repeats " + QuoteInput(name));
    names.push_back(name);
  }
  return names;
}

std::vector<std::string> MarkerCsvNames(const std::string& path) {
  std::vector<std::string> names;
  std::set<std::string, std::less<>> seen;
  ForEachCsvRow(path, {"frame", "marker", "x", "y", "z"}, [&](int line, const std::vector<std::string_view>& f) {
    const std::string_view name = Trim(f[1]);
    if (name.empty()) throw InputError(path, line, "marker", "empty marker name");
    for (const char c : name) {
      const auto u = static_cast<unsigned char>(c);
      if (u < 0x20 || u == 0x7f) {
        throw InputError(path, line, "marker", "marker name " + QuoteInput(name) + " holds a control character");
      }
    }
    if (seen.find(name) == seen.end()) {
      seen.emplace(name);
      names.emplace_back(name);
    }
  });
  return names;
}

NamedMarkerTrack ReadNamedMarkerCsv(const std::string& path, const std::vector<std::string>& names,
                                    int num_frames) {
  NamedMarkerTrack track;
  track.names = names;
  const int m_count = static_cast<int>(names.size());
  std::map<int, int> slot_of_frame;
  std::vector<std::vector<int>> line_of;
  static const char* const kAxes[3] = {"x", "y", "z"};
  ForEachCsvRow(
      path, {"frame", "marker", "x", "y", "z"}, [&](int line, const std::vector<std::string_view>& f) {
        const int frame = ParseId(f[0], path, line, "frame", num_frames, "a frame id (integer >= 0)");
        const std::string_view name = Trim(f[1]);
        const int m = NameIndex(names, name);
        if (m < 0) {
          throw InputError(path, line, "marker",
                           "unknown marker " + QuoteInput(name) + " (not among take.json's markers.labels)");
        }
        auto [it, inserted] = slot_of_frame.emplace(frame, track.size());
        if (inserted) {
          track.frames.push_back(frame);
          track.positions.push_back(
              Eigen::Matrix3Xd::Constant(3, m_count, std::numeric_limits<double>::quiet_NaN()));
          line_of.emplace_back(m_count, 0);
        }
        const int slot = it->second;
        if (line_of[slot][m] != 0) {
          throw InputError(path, line, "marker",
                           fmt::format("duplicate (frame {}, marker {}): already given on line {}", frame,
                                       name, line_of[slot][m]));
        }
        line_of[slot][m] = line;
        for (int k = 0; k < 3; ++k) {
          track.positions[slot](k, m) =
              ParseDouble(f[2 + k], SourceLocation{path, line, kAxes[k]}, "a coordinate in metres");
        }
      });
  // Frames ascending.
  std::vector<int> order(track.frames.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return track.frames[a] < track.frames[b]; });
  NamedMarkerTrack sorted;
  sorted.names = names;
  for (int i : order) {
    sorted.frames.push_back(track.frames[i]);
    sorted.positions.push_back(std::move(track.positions[i]));
  }
  return sorted;
}

void WriteNamedMarkerCsv(const std::string& path, const NamedMarkerTrack& track) {
  SWARMCAP_CHECK(track.frames.size() == track.positions.size());
  fmt::memory_buffer out;
  fmt::format_to(std::back_inserter(out), "frame,marker,x,y,z\n");
  for (int i = 0; i < track.size(); ++i) {
    const Eigen::Matrix3Xd& p = track.positions[i];
    SWARMCAP_CHECK(p.cols() == static_cast<Eigen::Index>(track.names.size()));
    for (Eigen::Index m = 0; m < p.cols(); ++m) {
      if (!p.col(m).allFinite()) continue;
      fmt::format_to(std::back_inserter(out), "{},{},{:.10f},{:.10f},{:.10f}\n", track.frames[i],
                     track.names[m], p(0, m), p(1, m), p(2, m));
    }
  }
  WriteFileAtomically(path, fmt::to_string(out));
}

PointFrames ReadPointsCsv(const std::string& path, int num_frames) {
  SWARMCAP_CHECK(num_frames >= 0);
  std::vector<std::vector<Eigen::Vector3d>> rows(static_cast<size_t>(num_frames));
  static const char* const kAxes[3] = {"x", "y", "z"};
  ForEachCsvRow(path, {"frame", "x", "y", "z"}, [&](int line, const std::vector<std::string_view>& f) {
    const int frame = ParseId(f[0], path, line, "frame", num_frames, "a frame id (integer >= 0)");
    Eigen::Vector3d x;
    for (int k = 0; k < 3; ++k)
      x[k] = ParseDouble(f[1 + k], SourceLocation{path, line, kAxes[k]}, "a coordinate in metres");
    rows[frame].push_back(x);
  });
  PointFrames out;
  out.points.resize(rows.size());
  for (size_t f = 0; f < rows.size(); ++f) {
    out.points[f].resize(3, static_cast<Eigen::Index>(rows[f].size()));
    for (size_t k = 0; k < rows[f].size(); ++k) out.points[f].col(static_cast<Eigen::Index>(k)) = rows[f][k];
  }
  return out;
}

void WritePointsCsv(const std::string& path, const PointFrames& points) {
  fmt::memory_buffer out;
  fmt::format_to(std::back_inserter(out), "frame,x,y,z\n");
  for (int f = 0; f < points.num_frames(); ++f) {
    const Eigen::Matrix3Xd& p = points.points[f];
    SWARMCAP_CHECK_MSG(p.allFinite(), "non-finite point");
    for (Eigen::Index k = 0; k < p.cols(); ++k) {
      fmt::format_to(std::back_inserter(out), "{},{:.10f},{:.10f},{:.10f}\n", f, p(0, k), p(1, k), p(2, k));
    }
  }
  WriteFileAtomically(path, fmt::to_string(out));
}

// PointRowSlots, and the points of every frame (frame_counts).
static std::vector<std::pair<int, int>> PointRowSlotsAndCounts(const std::string& points_path, int num_frames,
                                                               std::vector<int>* frame_counts) {
  std::vector<std::pair<int, int>> where;
  std::vector<int> count(static_cast<size_t>(std::max(num_frames, 0)), 0);
  ForEachCsvRow(points_path, {"frame", "x", "y", "z"}, [&](int line, const std::vector<std::string_view>& f) {
    const int frame = ParseId(f[0], points_path, line, "frame", num_frames, "a frame id (integer >= 0)");
    where.emplace_back(frame, count[frame]++);
  });
  if (frame_counts) *frame_counts = std::move(count);
  return where;
}

std::vector<std::pair<int, int>> PointRowSlots(const std::string& points_path, int num_frames) {
  return PointRowSlotsAndCounts(points_path, num_frames, nullptr);
}

void ReadPointLabelsCsv(const std::string& path, const std::string& points_path,
                        const std::vector<std::string>& names, PointFrames* points) {
  // Where every data row of points.csv lands: (frame, index), as ReadPointsCsv stores it.
  std::vector<int> count;
  const std::vector<std::pair<int, int>> where = PointRowSlotsAndCounts(points_path, points->num_frames(), &count);
  points->names = names;
  points->labels.assign(count.size(), {});
  for (size_t f = 0; f < count.size(); ++f) points->labels[f].assign(count[f], -1);
  std::vector<int> seen_line(where.size(), 0);
  ForEachCsvRow(path, {"row", "marker"}, [&](int line, const std::vector<std::string_view>& f) {
    const int row = ParseId(f[0], path, line, "row", static_cast<int>(where.size()),
                            "a data row of points.csv (integer >= 0)");
    if (seen_line[row] != 0) {
      throw InputError(path, line, "row",
                       fmt::format("row {} is labelled twice (first on line {})", row, seen_line[row]));
    }
    seen_line[row] = line;
    const std::string_view name = Trim(f[1]);
    int m = -1;
    if (!name.empty()) {
      m = NameIndex(names, name);
      if (m < 0) {
        throw InputError(
            path, line, "marker",
            "unknown marker " + QuoteInput(name) + " (not a marker of the take; empty for unlabelled)");
      }
    }
    points->labels[where[row].first][where[row].second] = m;
  });
  for (size_t r = 0; r < seen_line.size(); ++r) {
    if (seen_line[r] == 0) {
      throw InputError(path, 0, "row",
                       fmt::format("points.csv has {} data rows but row {} has no label", where.size(), r));
    }
  }
}

void WritePointLabelsCsv(const std::string& path, const PointFrames& points) {
  SWARMCAP_CHECK(points.labels.size() == points.points.size());
  fmt::memory_buffer out;
  fmt::format_to(std::back_inserter(out), "row,marker\n");
  long row = 0;
  for (int f = 0; f < points.num_frames(); ++f) {
    SWARMCAP_CHECK(static_cast<Eigen::Index>(points.labels[f].size()) == points.points[f].cols());
    for (int m : points.labels[f]) {
      SWARMCAP_CHECK(m >= -1 && m < static_cast<int>(points.names.size()));
      fmt::format_to(std::back_inserter(out), "{},{}\n", row++,
                     m < 0 ? std::string_view() : std::string_view(points.names[m]));
    }
  }
  WriteFileAtomically(path, fmt::to_string(out));
}

void WriteMarkerTakeFiles(const MarkerTake& take, const OutputFolder& out) {
  SWARMCAP_CHECK(take.rig.num_cameras() == static_cast<int>(take.info.views.size()));
  SWARMCAP_CHECK(IsRecordedMarkerTake(take.info));
  SWARMCAP_CHECK(take.detection_labels.names == take.truth.names && take.points.names == take.truth.names);
  WriteFileAtomically(
      out.Path("take.json"),
      TakeInfoToJson(take.info).dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
  WriteCamerasJson(take.rig, out.Path("cameras.json"));
  WriteDetectionsCsv(out.Path("detections.csv"), take.detections);
  WriteDetectionLabelsCsv(out.Path("detection_labels.csv"), take.detections, take.detection_labels);
  WriteNamedMarkerCsv(out.Path("truth.csv"), take.truth);
  WritePointsCsv(out.Path("points.csv"), take.points);
  WritePointLabelsCsv(out.Path("point_labels.csv"), take.points);
  if (!take.joint_centres.names.empty()) WriteNamedMarkerCsv(out.Path("joint_centres.csv"), take.joint_centres);
}

MarkerTake ReadMarkerTake(const std::string& dir) {
  MarkerTake take;
  ReadTakeInfoAndRig(dir, &take.info, &take.rig);
  const std::string info_path = dir + "/take.json";
  if (!IsRecordedMarkerTake(take.info)) {
    throw UsageError(dir +
                     " is a take of the 19 virtual markers, not of recorded markers (read it with ReadTake)");
  }
  const std::vector<std::string> names = TakeMarkerLabels(take.info, info_path);
  const int frames = take.info.num_frames, views = static_cast<int>(take.info.views.size());
  take.detections = ReadDetectionsCsv(dir + "/detections.csv", frames, views);
  take.truth.names = names;
  std::error_code ec;
  if (std::filesystem::exists(dir + "/truth.csv", ec))
    take.truth = ReadNamedMarkerCsv(dir + "/truth.csv", names, frames);
  take.points = ReadPointsCsv(dir + "/points.csv", frames);
  take.points.names = names;
  take.detection_labels.num_views = views;
  take.detection_labels.names = names;
  return take;
}

}  // namespace swarmcap
