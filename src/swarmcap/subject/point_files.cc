#include "swarmcap/subject/point_files.h"

#include <fmt/core.h>

#include "swarmcap/io/take.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap {
namespace {

// The frames of a take (take.json's limit): a frame number is checked
// before the per-frame lists grow to it, so a tiny file cannot ask for
// gigabytes.
constexpr long kMaxFrames = kMaxTakeFrames;

// The data lines of a CSV whose header must be `header`.
std::vector<std::string> DataLines(const std::string& path, const std::string& header, size_t columns,
                                   std::vector<std::vector<std::string_view>>* fields, std::vector<int>* line_no) {
  std::vector<std::string> lines = SplitLines(ReadFileToString(path));
  if (lines.empty() || Trim(lines[0]) != header) {
    throw InputError(path, 1, "header",
                     fmt::format("expected '{}', got {}", header, QuoteInput(lines.empty() ? "" : lines[0])));
  }
  for (size_t i = 1; i < lines.size(); ++i) {
    if (Trim(lines[i]).empty()) continue;
    std::vector<std::string_view> f = SplitDelimited(lines[i], ',');
    if (f.size() != columns) {
      throw InputError(path, static_cast<int>(i + 1), "",
                       fmt::format("expected {} comma-separated fields, got {}", columns, f.size()));
    }
    fields->push_back(std::move(f));
    line_no->push_back(static_cast<int>(i + 1));
  }
  return lines;
}

}  // namespace

PointRows ReadPointsCsv(const std::string& path) {
  std::vector<std::vector<std::string_view>> fields;
  std::vector<int> line_no;
  const std::vector<std::string> keep = DataLines(path, "frame,x,y,z", 4, &fields, &line_no);
  PointRows out;
  for (size_t i = 0; i < fields.size(); ++i) {
    const std::vector<std::string_view>& f = fields[i];
    const long frame = ParseInt(Trim(f[0]), {path, line_no[i], "frame"}, "a frame number (integer >= 0)");
    if (frame < 0 || frame >= kMaxFrames) {
      throw InputError(path, line_no[i], "frame", fmt::format("frame {} is outside [0, {})", frame, kMaxFrames));
    }
    Eigen::Vector3d x;
    const char* names[] = {"x", "y", "z"};
    for (int a = 0; a < 3; ++a) x[a] = ParseDouble(Trim(f[1 + a]), {path, line_no[i], names[a]}, "a coordinate (m)");
    if (frame >= static_cast<long>(out.points.size())) {
      out.points.resize(frame + 1);
      out.row.resize(frame + 1);
    }
    out.points[frame].push_back(x);
    out.row[frame].push_back(static_cast<long>(i));
  }
  out.num_rows = static_cast<long>(fields.size());
  return out;
}

std::string PointLabelsCsv(const std::vector<std::string>& label_of_row) {
  std::string out = "row,marker\n";
  for (size_t r = 0; r < label_of_row.size(); ++r) out += fmt::format("{},{}\n", r, label_of_row[r]);
  return out;
}

std::string PointsCsv(const std::vector<std::vector<Eigen::Vector3d>>& points) {
  std::string out = "frame,x,y,z\n";
  for (size_t f = 0; f < points.size(); ++f) {
    for (const Eigen::Vector3d& x : points[f]) out += fmt::format("{},{:.6f},{:.6f},{:.6f}\n", f, x.x(), x.y(), x.z());
  }
  return out;
}

}  // namespace swarmcap
