#include "swarmcap/io/marker_export.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/core.h>

#include "swarmcap/body/markers.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double MetresPerTrcUnit(const std::string& units, const std::string& file, int line) {
  const std::string u = ToLower(units);
  if (u == "mm") return 0.001;
  if (u == "cm") return 0.01;
  if (u == "m") return 1.0;
  throw InputError(file, line, "Units", fmt::format("unknown unit '{}' (mm, cm or m)", units));
}

double ExportUnit(const std::string& units) {
  if (units == "mm") return 0.001;
  if (units == "m") return 1.0;
  throw UsageError(fmt::format("unknown units '{}' (mm or m)", units));
}

std::string Basename(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

}  // namespace

MarkerTable MarkerTableFromTrack(const MarkerTrack& track, double fps, const std::string& file) {
  SWARMCAP_CHECK(fps > 0.0);
  MarkerTable t;
  t.fps = fps;
  if (track.names.empty()) {
    for (int i = 0; i < kNumMarkers; ++i) t.names.emplace_back(MarkerName(i));
  } else {
    t.names = track.names;  // a subject's markers
  }
  if (track.size() == 0) return t;
  const auto [lo, hi] = std::minmax_element(track.frames.begin(), track.frames.end());
  const long span = static_cast<long>(*hi) - static_cast<long>(*lo) + 1;
  if (span > 2L * track.size() + 1000) {
    throw InputError(file, 0, "frame", fmt::format("frame ids {}..{} span {} frames for {} rows", *lo, *hi, span,
                                                   track.size()));
  }
  t.first_frame = *lo;
  t.positions.assign(static_cast<size_t>(span), Eigen::Matrix3Xd::Constant(3, track.num_markers(), kNaN));
  for (int i = 0; i < track.size(); ++i) {
    t.positions[static_cast<size_t>(track.frames[i] - *lo)] = track.positions[i];
  }
  return t;
}

std::string TrcToString(const MarkerTable& t, const std::string& units, const std::string& file_name) {
  const double scale = 1.0 / ExportUnit(units);
  const int n = static_cast<int>(t.names.size());
  std::string out;
  out.reserve(static_cast<size_t>(t.rows()) * static_cast<size_t>(n) * 40 + 1024);
  out += fmt::format("PathFileType\t4\t(X/Y/Z)\t{}\tswarmcap\n", Basename(file_name));
  out += "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n";
  out += fmt::format("{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\n", t.fps, t.fps, t.rows(), n, units, t.fps, t.first_frame + 1,
                     t.rows());
  out += "Frame#\tTime";
  for (const auto& name : t.names) out += "\t" + name + "\t\t";
  out += "\n\t";
  for (int i = 1; i <= n; ++i) out += fmt::format("\tX{}\tY{}\tZ{}", i, i, i);
  out += "\n";
  const char* number = units == "mm" ? "\t{:.6f}" : "\t{:.9f}";
  for (int r = 0; r < t.rows(); ++r) {
    out += fmt::format("{}\t{:.8f}", t.first_frame + r + 1, (t.first_frame + r) / t.fps);  // the frame's time in the take
    const Eigen::Matrix3Xd& p = t.positions[static_cast<size_t>(r)];
    for (int m = 0; m < n; ++m) {
      if (!p.col(m).allFinite()) {
        out += "\t\t\t";
        continue;
      }
      for (int k = 0; k < 3; ++k) out += fmt::format(fmt::runtime(number), p(k, m) * scale);
    }
    out += "\n";
  }
  return out;
}

MarkerTable ParseTrc(const std::string& text, const std::string& file) {
  const std::vector<std::string> lines = SplitLines(text);
  auto fields = [&](size_t i) {
    std::vector<std::string_view> f = SplitDelimited(lines[i], '\t');
    return f;
  };
  if (lines.size() < 5) throw InputError(file, static_cast<int>(lines.size()), "", "a TRC file has 5 header lines");
  if (!StartsWith(lines[0], "PathFileType")) throw InputError(file, 1, "PathFileType", "not a TRC file");
  const auto keys = SplitWhitespace(lines[1]);
  const auto values = SplitWhitespace(lines[2]);
  if (keys.size() != values.size()) throw InputError(file, 3, "", "as many values as keys on line 2 expected");
  MarkerTable t;
  int num_frames = -1, num_markers = -1;
  double metres = 0.0;
  for (size_t i = 0; i < keys.size(); ++i) {
    const SourceLocation where{file, 3, std::string(keys[i])};
    if (keys[i] == "DataRate") t.fps = ParseDouble(values[i], where, "a rate");
    if (keys[i] == "NumFrames") num_frames = static_cast<int>(ParseInt(values[i], where));
    if (keys[i] == "NumMarkers") num_markers = static_cast<int>(ParseInt(values[i], where));
    if (keys[i] == "Units") metres = MetresPerTrcUnit(std::string(values[i]), file, 3);
  }
  if (!(t.fps > 0) || num_frames < 0 || num_markers < 0 || metres == 0.0) {
    throw InputError(file, 3, "", "DataRate > 0, NumFrames, NumMarkers and Units are required");
  }
  for (auto name : SplitWhitespace(lines[3])) t.names.emplace_back(name);
  if (t.names.size() != static_cast<size_t>(num_markers) + 2 || t.names[0] != "Frame#" || t.names[1] != "Time") {
    throw InputError(file, 4, "Frame#", fmt::format("expected Frame#, Time and {} marker names", num_markers));
  }
  t.names.erase(t.names.begin(), t.names.begin() + 2);
  const size_t expected = 2 + 3 * static_cast<size_t>(num_markers);
  for (size_t i = 5; i < lines.size(); ++i) {
    if (Trim(lines[i]).empty()) continue;
    auto f = fields(i);
    while (f.size() > expected && f.back().empty()) f.pop_back();  // trailing tabs
    const int line = static_cast<int>(i + 1);
    if (f.size() != expected) {
      throw InputError(file, line, "", fmt::format("{} fields, expected {}", f.size(), expected));
    }
    const int frame = static_cast<int>(ParseInt(f[0], {file, line, "Frame#"})) - 1;
    if (t.positions.empty()) t.first_frame = frame;
    Eigen::Matrix3Xd p(3, num_markers);
    for (int m = 0; m < num_markers; ++m) {
      for (int k = 0; k < 3; ++k) {
        const auto v = f[2 + 3 * static_cast<size_t>(m) + static_cast<size_t>(k)];
        p(k, m) = Trim(v).empty() ? kNaN
                                  : metres * ParseDouble(v, {file, line, t.names[static_cast<size_t>(m)]});
      }
    }
    t.positions.push_back(std::move(p));
  }
  if (t.rows() != num_frames) {
    throw InputError(file, 3, "NumFrames", fmt::format("says {}, the file has {} rows", num_frames, t.rows()));
  }
  return t;
}

std::string WideCsvHeader(const MarkerTable& t) {
  std::string out = "frame,time";
  for (const auto& name : t.names) out += fmt::format(",{0}_x,{0}_y,{0}_z", name);
  return out;
}

std::string WideCsvToString(const MarkerTable& t) {
  std::string out = WideCsvHeader(t) + "\n";
  const int n = static_cast<int>(t.names.size());
  for (int r = 0; r < t.rows(); ++r) {
    out += fmt::format("{},{:.8f}", t.first_frame + r, (t.first_frame + r) / t.fps);
    const Eigen::Matrix3Xd& p = t.positions[static_cast<size_t>(r)];
    for (int m = 0; m < n; ++m) {
      if (!p.col(m).allFinite()) {
        out += ",,,";
        continue;
      }
      out += fmt::format(",{:.10f},{:.10f},{:.10f}", p(0, m), p(1, m), p(2, m));
    }
    out += "\n";
  }
  return out;
}

C3dData C3dFromMarkerTable(const MarkerTable& t, const std::string& units) {
  const double scale = 1.0 / ExportUnit(units);
  C3dData c;
  c.rate_hz = t.fps;
  c.units = units;
  c.point_scale = units == "mm" ? -0.01 : -0.00001;  // residual resolution; residuals are 0
  c.first_frame = t.first_frame + 1;
  c.num_frames = t.rows();
  c.num_points = static_cast<int>(t.names.size());
  c.labels = t.names;
  c.descriptions.assign(t.names.size(), "");
  c.AllocateSamples();
  for (int r = 0; r < t.rows(); ++r) {
    const Eigen::Matrix3Xd& p = t.positions[static_cast<size_t>(r)];
    for (int m = 0; m < c.num_points; ++m) {
      if (!p.col(m).allFinite()) continue;
      const size_t s = c.Index(r, m);
      for (int k = 0; k < 3; ++k) c.xyz[3 * s + static_cast<size_t>(k)] = static_cast<float>(p(k, m) * scale);
      c.residual[s] = 0.0f;
      // An exact origin would read back as missing (all-zero coordinates).
      if (c.xyz[3 * s] == 0.0f && c.xyz[3 * s + 1] == 0.0f && c.xyz[3 * s + 2] == 0.0f) c.SetMissing(r, m);
    }
  }
  return c;
}

}  // namespace swarmcap
