#include "swarmcap/io/take_stream.h"

#include <sys/stat.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <limits>
#include <set>
#include <tuple>

#include <fmt/format.h>

#include "swarmcap/body/markers.h"
#include "swarmcap/io/take_files_internal.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap {
using namespace take_files_internal;  // NOLINT: the readers' shared helpers

// ---------------------------------------------------------------- lines

LineReader::LineReader(const std::string& path) : path_(path), buffer_(1 << 16) {
  const ReadLimits limits;
  max_bytes_ = limits.max_bytes;
  if (path.empty()) throw InputError("(empty file name)", 0, "", "no file given");
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) {
    const int err = errno;
    throw InputError(path, 0, "", err == ENOENT ? std::string("no such file")
                                                 : std::string("cannot open file: ") + std::strerror(err));
  }
  if (S_ISDIR(st.st_mode)) throw InputError(path, 0, "", "is a folder, not a file");
  if (!S_ISREG(st.st_mode)) throw InputError(path, 0, "", "is not a regular file (a device, FIFO or socket); refused");
  if (st.st_size > limits.max_bytes) {
    throw InputError(path, 0, "", "is " + std::to_string(st.st_size) + " bytes, more than the limit of " +
                                      std::to_string(limits.max_bytes) + " bytes");
  }
  file_ = std::fopen(path.c_str(), "rb");
  if (!file_) throw InputError(path, 0, "", std::string("cannot open file: ") + std::strerror(errno));
  Fill();
  const std::string_view head(buffer_.data(), end_);
  if (StartsWith(head, std::string_view("\xFF\xFE\0\0", 4)) || StartsWith(head, std::string_view("\0\0\xFE\xFF", 4))) {
    throw InputError(path, 1, "", "is UTF-32 text (byte-order mark); save it as UTF-8");
  }
  if (StartsWith(head, "\xFF\xFE") || StartsWith(head, "\xFE\xFF")) {
    throw InputError(path, 1, "", "is UTF-16 text (byte-order mark); save it as UTF-8");
  }
  if (StartsWith(head, "\xEF\xBB\xBF")) pos_ = 3;  // UTF-8 byte-order mark
}

LineReader::~LineReader() {
  if (file_) std::fclose(file_);
}

bool LineReader::Fill() {
  if (eof_) return false;
  end_ = std::fread(buffer_.data(), 1, buffer_.size(), file_);
  pos_ = 0;
  if (end_ == 0) {
    if (std::ferror(file_)) throw InputError(path_, 0, "", std::string("read error: ") + std::strerror(errno));
    eof_ = true;
    return false;
  }
  bytes_ += static_cast<long long>(end_);
  if (bytes_ > max_bytes_) {
    throw InputError(path_, 0, "", "grew past the limit of " + std::to_string(max_bytes_) + " bytes");
  }
  return true;
}

bool LineReader::Next(std::string* line, int* line_number) {
  const long long max_line = ReadLimits{}.max_line_bytes;
  line->clear();
  bool any = false;
  while (true) {
    if (pos_ == end_ && !Fill()) break;
    any = true;
    const char* begin = buffer_.data() + pos_;
    const void* nl = std::memchr(begin, '\n', end_ - pos_);
    const size_t take = nl ? static_cast<const char*>(nl) - begin : end_ - pos_;
    if (static_cast<long long>(line->size() + take) > max_line) {
      throw InputError(path_, line_ + 1, "",
                       "line is longer than the limit of " + std::to_string(max_line) + " bytes");
    }
    line->append(begin, take);
    pos_ += take;
    if (nl) {
      ++pos_;
      break;
    }
  }
  // SplitLines: a last line without '\n' counts, an empty one after the last '\n' does not.
  if (!any) return false;
  if (!line->empty() && line->back() == '\r') line->pop_back();
  *line_number = ++line_;
  return true;
}

namespace {

// The header and row checks of take_files.cc's CsvFile, one line at a time.
class CsvStream {
 public:
  CsvStream(const std::string& path, std::vector<std::string> columns) : lines_(path), columns_(std::move(columns)) {
    std::string header;
    int n = 0;
    const bool any = lines_.Next(&header, &n);
    if (!any || Trim(header).empty()) {
      throw InputError(path, 1, "header", "expected header '" + JoinNames(columns_) + "', got an empty line");
    }
    std::vector<std::string> got;
    for (std::string_view f : SplitDelimited(header, ',')) got.emplace_back(f);
    const size_t count = std::max(got.size(), columns_.size());
    for (size_t i = 0; i < count; ++i) {
      if (i < got.size() && i < columns_.size() && got[i] == columns_[i]) continue;
      const std::string field = i < columns_.size() ? columns_[i] : "header";
      throw InputError(path, 1, field, "expected header '" + JoinNames(columns_) + "', got " + QuoteInput(header));
    }
  }
  const std::string& path() const { return lines_.path(); }

  // The next non-blank data row, its field count checked; false at the end.
  bool Next(int* line, std::vector<std::string_view>* fields) {
    while (lines_.Next(&text_, line)) {
      if (Trim(text_).empty()) continue;
      *fields = SplitDelimited(text_, ',');
      if (fields->size() != columns_.size()) {
        const std::string field = fields->size() < columns_.size()
                                      ? columns_[fields->size()]
                                      : "(field " + std::to_string(columns_.size() + 1) + ")";
        throw InputError(path(), *line, field,
                         fmt::format("expected {} fields ({}), got {}", columns_.size(), JoinNames(columns_),
                                     fields->size()));
      }
      return true;
    }
    return false;
  }

 private:
  LineReader lines_;
  std::vector<std::string> columns_;
  std::string text_;
};

struct DetectionRow {
  int frame, view;
  double u, v;
};

DetectionRow ParseDetectionRow(const std::string& path, int line, const std::vector<std::string_view>& f,
                               int num_frames, int num_views) {
  DetectionRow r;
  r.frame = ParseId(f[0], path, line, "frame", num_frames, "a frame id (integer >= 0)");
  r.view = ParseId(f[1], path, line, "view", num_views, "a view id (integer >= 0)");
  r.u = ParseDouble(f[2], SourceLocation{path, line, "u"}, "a pixel coordinate");
  r.v = ParseDouble(f[3], SourceLocation{path, line, "v"}, "a pixel coordinate");
  return r;
}

const std::vector<std::string> kDetectionColumns = {"frame", "view", "u", "v"};
const std::vector<std::string> kMarkerColumns = {"frame", "marker", "x", "y", "z"};

// One truth row, checked as ReadMarkerCsv checks it (the duplicate check is the caller's).
struct MarkerRow {
  int frame, marker;
  std::string name;
};
MarkerRow ParseMarkerRowId(const std::string& path, int line, const std::vector<std::string_view>& f,
                           int num_frames) {
  MarkerRow r;
  r.frame = ParseId(f[0], path, line, "frame", num_frames, "a frame id (integer >= 0)");
  r.name = std::string(Trim(f[1]));
  r.marker = MarkerIndex(r.name);
  if (r.marker < 0) {
    throw InputError(path, line, "marker",
                     "unknown marker " + QuoteInput(r.name) + " (expected one of " + MarkerNameList() + ")");
  }
  return r;
}
Eigen::Vector3d ParseMarkerXyz(const std::string& path, int line, const std::vector<std::string_view>& f) {
  static const char* const kAxes[3] = {"x", "y", "z"};
  Eigen::Vector3d x;
  for (int k = 0; k < 3; ++k) x[k] = ParseDouble(f[2 + k], SourceLocation{path, line, kAxes[k]}, "a coordinate in metres");
  return x;
}

}  // namespace

// ---------------------------------------------------------------- detections

DetectionsScan ScanDetectionsCsv(const std::string& path, int num_frames, int num_views) {
  SWARMCAP_CHECK(num_frames >= 0 && num_views >= 0);
  CsvStream csv(path, kDetectionColumns);
  DetectionsScan scan;
  scan.per_view.assign(num_views, 0);
  std::set<std::tuple<int, double, double>> seen;  // this frame's (view, u, v)
  int frame = -1, frames_seen = 0;
  int line = 0;
  std::vector<std::string_view> f;
  while (csv.Next(&line, &f)) {
    const DetectionRow r = ParseDetectionRow(path, line, f, num_frames, num_views);
    if (r.frame < frame) {
      scan.sorted = false;  // the rest is the whole-file reader's
      return scan;
    }
    if (r.frame != frame) {
      seen.clear();
      frame = r.frame;
      ++frames_seen;
    }
    ++scan.stats.rows;
    ++scan.per_view[r.view];
    if (!seen.emplace(r.view, r.u, r.v).second && scan.stats.duplicate_rows++ == 0) {
      scan.stats.first_duplicate_line = line;
    }
  }
  scan.frames_without_detections = num_frames - frames_seen;
  return scan;
}

DetectionsFrameReader::DetectionsFrameReader(const std::string& path, int num_frames, int num_views)
    : lines_(path), num_frames_(num_frames), num_views_(num_views), cells_(num_views) {
  std::string header;
  int n = 0;
  lines_.Next(&header, &n);  // checked by the scan
}

bool DetectionsFrameReader::ReadRow(Row* row) {
  std::string text;
  int line = 0;
  while (lines_.Next(&text, &line)) {
    if (Trim(text).empty()) continue;
    const std::vector<std::string_view> f = SplitDelimited(text, ',');
    if (f.size() != kDetectionColumns.size()) {
      throw InputError(lines_.path(), line, "", "changed since it was checked (a row with another field count)");
    }
    const DetectionRow r = ParseDetectionRow(lines_.path(), line, f, num_frames_, num_views_);
    *row = {r.frame, r.view, r.u, r.v};
    return true;
  }
  return false;
}

const Detections& DetectionsFrameReader::Frame(int frame) {
  SWARMCAP_CHECK(frame >= 0 && frame < num_frames_);
  SWARMCAP_CHECK(window_.window_frames() == 0 || frame > window_.first_frame());
  for (auto& c : cells_) c.clear();
  while (!at_end_) {
    if (!has_pending_) {
      has_pending_ = ReadRow(&pending_);
      if (!has_pending_) {
        at_end_ = true;
        break;
      }
    }
    if (pending_.frame > frame) break;
    if (pending_.frame < frame) {
      SWARMCAP_CHECK_MSG(window_.window_frames() == 0 || pending_.frame > window_.first_frame(),
                         "detections.csv rows out of frame order (ScanDetectionsCsv says whether they are)");
    } else {
      cells_[pending_.view].emplace_back(pending_.u, pending_.v);
    }
    has_pending_ = false;
  }
  window_ = Detections(num_frames_, num_views_, frame, 1);
  for (int v = 0; v < num_views_; ++v) {
    Eigen::Matrix2Xd& m = window_.Mutable(frame, v);
    m.resize(2, static_cast<Eigen::Index>(cells_[v].size()));
    for (size_t k = 0; k < cells_[v].size(); ++k) m.col(static_cast<Eigen::Index>(k)) = cells_[v][k];
  }
  return window_;
}

// ---------------------------------------------------------------- markers

MarkerScan ScanMarkerCsv(const std::string& path, int num_frames) {
  CsvStream csv(path, kMarkerColumns);
  MarkerScan scan;
  int frame = -1;
  std::array<int, kNumMarkers> line_of{};  // this frame's; 0 = not seen
  int line = 0;
  std::vector<std::string_view> f;
  while (csv.Next(&line, &f)) {
    const MarkerRow r = ParseMarkerRowId(path, line, f, num_frames);
    if (r.frame < frame) {
      scan.sorted = false;
      return scan;
    }
    if (r.frame != frame) {
      frame = r.frame;
      line_of.fill(0);
      ++scan.frames;
      if (frame == 0) scan.has_frame0 = true;
    }
    if (line_of[r.marker] != 0) {
      throw InputError(path, line, "marker",
                       fmt::format("duplicate (frame {}, marker {}): already given on line {}", r.frame, r.name,
                                   line_of[r.marker]));
    }
    line_of[r.marker] = line;
    ParseMarkerXyz(path, line, f);
  }
  return scan;
}

MarkerFrameReader::MarkerFrameReader(const std::string& path, int num_frames) : lines_(path), num_frames_(num_frames) {
  std::string header;
  int n = 0;
  lines_.Next(&header, &n);  // checked by the scan
}

bool MarkerFrameReader::ReadRow(int* frame, int* marker, Eigen::Vector3d* x) {
  std::string text;
  int line = 0;
  while (lines_.Next(&text, &line)) {
    if (Trim(text).empty()) continue;
    const std::vector<std::string_view> f = SplitDelimited(text, ',');
    if (f.size() != kMarkerColumns.size()) {
      throw InputError(lines_.path(), line, "", "changed since it was checked (a row with another field count)");
    }
    const MarkerRow r = ParseMarkerRowId(lines_.path(), line, f, num_frames_);
    *frame = r.frame;
    *marker = r.marker;
    *x = ParseMarkerXyz(lines_.path(), line, f);
    return true;
  }
  return false;
}

bool MarkerFrameReader::Next(int* frame, Eigen::Matrix3Xd* positions) {
  if (!has_pending_ && !at_end_) {
    has_pending_ = ReadRow(&pending_frame_, &pending_marker_, &pending_x_);
    at_end_ = !has_pending_;
  }
  if (!has_pending_) return false;
  *frame = pending_frame_;
  *positions = MarkerTrack::AbsentFrame();
  while (has_pending_ && pending_frame_ == *frame) {
    positions->col(pending_marker_) = pending_x_;
    has_pending_ = ReadRow(&pending_frame_, &pending_marker_, &pending_x_);
    at_end_ = !has_pending_;
  }
  SWARMCAP_CHECK_MSG(!has_pending_ || pending_frame_ > *frame,
                     "markers CSV rows out of frame order (ScanMarkerCsv says whether they are)");
  return true;
}

}  // namespace swarmcap
