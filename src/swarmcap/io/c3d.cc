#include "swarmcap/io/c3d.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>

#include <fmt/core.h>

#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap {
namespace {

constexpr size_t kBlock = 512;
constexpr int kParameterKey = 0x50;
constexpr int kProcessorBase = 83;  // + 1 Intel, + 2 DEC, + 3 MIPS
constexpr int kEventLabelKey = 12345;
constexpr int kMaxHeaderEvents = 18;

// Header byte offsets (the User Guide counts 16-bit words from 1).
constexpr size_t kHdrPoints = 2, kHdrAnalogPerFrame = 4, kHdrFirstFrame = 6, kHdrLastFrame = 8,
                 kHdrScale = 12, kHdrDataStart = 16, kHdrAnalogSamples = 18, kHdrRate = 20,
                 kHdrEventKey = 298, kHdrEventCount = 300, kHdrEventTimes = 304, kHdrEventLabels = 396;

std::string Upper(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return out;
}

std::string TrimString(std::string_view s) {
  size_t b = 0, e = s.size();
  auto blank = [](char c) { return c == ' ' || c == '\0' || c == '\t' || c == '\r' || c == '\n'; };
  while (b < e && blank(s[b])) ++b;
  while (e > b && blank(s[e - 1])) --e;
  return std::string(s.substr(b, e - b));
}

// Decodes numbers of one processor format from a byte view, with every
// access bounds-checked.
class Decoder {
 public:
  Decoder(std::string_view bytes, const std::string& file) : b_(bytes), file_(file) {}
  void set_processor(C3dProcessor p) { proc_ = p; }
  C3dProcessor processor() const { return proc_; }
  size_t size() const { return b_.size(); }

  [[noreturn]] void Fail(size_t offset, const std::string& message) const {
    throw InputError(file_, 0, "", fmt::format("byte {}: {}", offset, message));
  }
  void Need(size_t offset, size_t n, const char* what) const {
    if (offset > b_.size() || n > b_.size() - offset) {
      Fail(offset, fmt::format("{} ({} bytes) runs past the end of the file ({} bytes)", what, n, b_.size()));
    }
  }
  std::uint8_t U8(size_t off) const {
    Need(off, 1, "a byte");
    return static_cast<std::uint8_t>(b_[off]);
  }
  std::int8_t I8(size_t off) const { return static_cast<std::int8_t>(U8(off)); }
  std::uint16_t U16(size_t off) const {
    Need(off, 2, "a 16-bit word");
    const auto b0 = static_cast<std::uint8_t>(b_[off]), b1 = static_cast<std::uint8_t>(b_[off + 1]);
    return proc_ == C3dProcessor::kMips ? static_cast<std::uint16_t>(b0 << 8 | b1)
                                        : static_cast<std::uint16_t>(b1 << 8 | b0);
  }
  std::int16_t I16(size_t off) const { return static_cast<std::int16_t>(U16(off)); }
  float F32(size_t off) const {
    Need(off, 4, "a float");
    std::uint8_t b[4];
    std::memcpy(b, b_.data() + off, 4);
    std::uint32_t bits = 0;
    switch (proc_) {
      case C3dProcessor::kIntel:
        bits = std::uint32_t(b[0]) | std::uint32_t(b[1]) << 8 | std::uint32_t(b[2]) << 16 | std::uint32_t(b[3]) << 24;
        break;
      case C3dProcessor::kMips:
        bits = std::uint32_t(b[3]) | std::uint32_t(b[2]) << 8 | std::uint32_t(b[1]) << 16 | std::uint32_t(b[0]) << 24;
        break;
      case C3dProcessor::kDec: {
        // VAX F: two little-endian 16-bit words, the first holding the sign,
        // the exponent (bias 128) and the high fraction bits. Swapping the
        // words gives IEEE's bit layout with an exponent 2 too large.
        bits = std::uint32_t(b[2]) | std::uint32_t(b[3]) << 8 | std::uint32_t(b[0]) << 16 | std::uint32_t(b[1]) << 24;
        if (((bits >> 23) & 0xff) == 0) return 0.0f;  // VAX: exponent 0 is zero
        return std::bit_cast<float>(bits) * 0.25f;
      }
    }
    return std::bit_cast<float>(bits);
  }

 private:
  std::string_view b_;
  const std::string& file_;
  C3dProcessor proc_ = C3dProcessor::kIntel;
};

struct Parameter {
  std::string group, name;
  int type = 0;  // -1 char, 1 byte, 2 int16, 4 float
  std::vector<int> dims;
  size_t data_offset = 0;
  size_t count = 0;  // product of dims (1 for a scalar)
};

// The parameter section: groups and parameters by "GROUP:NAME" (upper case).
// Values are decoded on access from the bytes (never copied whole).
class ParameterSection {
 public:
  ParameterSection(const Decoder& d, const char* raw, const std::string& file, size_t start, size_t end)
      : d_(d), raw_(raw), file_name_(file) {
    Parse(start, end);
  }

  const Parameter* Find(std::string_view group, std::string_view name) const {
    auto it = index_.find(Upper(group) + ":" + Upper(name));
    return it == index_.end() ? nullptr : &params_[it->second];
  }
  bool HasGroup(std::string_view group) const {
    const std::string g = Upper(group);
    for (const auto& [id, name] : groups_) {
      if (name == g) return true;
    }
    return false;
  }

  [[noreturn]] void Fail(const Parameter& p, const std::string& message) const {
    throw InputError(file(), 0, p.group + ":" + p.name, message);
  }
  const std::string& file() const { return file_name_; }

  std::vector<double> Numbers(const Parameter& p) const {
    std::vector<double> out;
    out.reserve(p.count);
    for (size_t i = 0; i < p.count; ++i) {
      switch (p.type) {
        case 1: out.push_back(d_.U8(p.data_offset + i)); break;
        case 2: out.push_back(d_.I16(p.data_offset + 2 * i)); break;
        case 4: out.push_back(d_.F32(p.data_offset + 4 * i)); break;
        default: Fail(p, "expected numbers, found characters");
      }
    }
    return out;
  }
  // The first value as an integer; int16 read as unsigned when it is
  // negative (writers store counts up to 65535 in the signed word).
  std::optional<long> Count(std::string_view group, std::string_view name) const {
    const Parameter* p = Find(group, name);
    if (!p || p->count == 0) return std::nullopt;
    if (p->type == 2) return static_cast<long>(d_.U16(p->data_offset));
    const double v = Numbers(*p)[0];
    if (!std::isfinite(v) || v < 0 || v > 2e9) Fail(*p, fmt::format("expected a count, got {}", v));
    return static_cast<long>(v);
  }
  std::optional<double> Number(std::string_view group, std::string_view name) const {
    const Parameter* p = Find(group, name);
    if (!p || p->count == 0) return std::nullopt;
    return Numbers(*p)[0];
  }
  std::vector<std::string> Strings(const Parameter& p) const {
    if (p.type != -1) Fail(p, "expected characters");
    std::vector<std::string> out;
    if (p.dims.empty()) {
      out.push_back(TrimString(std::string_view(raw_ + p.data_offset, 1)));
      return out;
    }
    const size_t len = static_cast<size_t>(p.dims[0]);
    const size_t n = len == 0 ? 0 : p.count / len;
    out.reserve(n);
    for (size_t i = 0; i < n; ++i) {
      out.push_back(TrimString(std::string_view(raw_ + p.data_offset + i * len, len)));
    }
    return out;
  }
  std::vector<std::string> Strings(std::string_view group, std::string_view name) const {
    const Parameter* p = Find(group, name);
    return p ? Strings(*p) : std::vector<std::string>{};
  }
  // NAME, NAME2, NAME3, ... concatenated (POINT:LABELS continued past 255).
  std::vector<std::string> ContinuedStrings(std::string_view group, std::string_view name) const {
    std::vector<std::string> out = Strings(group, name);
    for (int k = 2; k < 1000; ++k) {
      const Parameter* p = Find(group, fmt::format("{}{}", name, k));
      if (!p) break;
      for (auto& s : Strings(*p)) out.push_back(std::move(s));
    }
    return out;
  }

 private:
  void Parse(size_t start, size_t end) {
    size_t q = start;
    std::vector<std::pair<int, Parameter>> with_ids;
    while (q + 2 <= end) {
      const int name_len = std::abs(static_cast<int>(d_.I8(q)));
      const int id = d_.I8(q + 1);
      if (name_len == 0 || id == 0) break;
      const size_t name_at = q + 2;
      const size_t next_at = name_at + static_cast<size_t>(name_len);
      if (next_at + 2 > end) d_.Fail(q, "parameter record runs past the parameter section");
      std::string name = Upper(TrimString(std::string_view(raw_ + name_at, static_cast<size_t>(name_len))));
      const int next = d_.I16(next_at);
      size_t c = next_at + 2;
      const size_t record_end = next > 0 ? std::min(end, next_at + static_cast<size_t>(next)) : end;
      if (id < 0) {
        groups_[-id] = name;
      } else {
        Parameter p;
        p.name = name;
        if (c + 2 > record_end) d_.Fail(c, fmt::format("parameter '{}': header runs past its record", name));
        p.type = d_.I8(c);
        const int ndims = d_.U8(c + 1);
        if (p.type != -1 && p.type != 1 && p.type != 2 && p.type != 4) {
          d_.Fail(c, fmt::format("parameter '{}': unknown data type {}", name, p.type));
        }
        if (ndims > 7) d_.Fail(c + 1, fmt::format("parameter '{}': {} dimensions (at most 7)", name, ndims));
        c += 2;
        if (c + static_cast<size_t>(ndims) > record_end) {
          d_.Fail(c, fmt::format("parameter '{}': dimensions run past its record", name));
        }
        p.count = 1;
        for (int k = 0; k < ndims; ++k) {
          p.dims.push_back(d_.U8(c + static_cast<size_t>(k)));
          p.count *= static_cast<size_t>(p.dims.back());
        }
        c += static_cast<size_t>(ndims);
        const size_t data_bytes = p.count * static_cast<size_t>(std::abs(p.type));
        if (c > record_end || data_bytes > record_end - c) {
          d_.Fail(c, fmt::format("parameter '{}': {} data bytes run past its record (which ends at byte {})", name,
                                 data_bytes, record_end));
        }
        p.data_offset = c;
        with_ids.emplace_back(id, std::move(p));
      }
      if (next == 0) break;
      if (next < 0) d_.Fail(next_at, fmt::format("record '{}': negative offset {} to the next record", name, next));
      q = next_at + static_cast<size_t>(next);
    }
    for (auto& [id, p] : with_ids) {
      auto it = groups_.find(id);
      p.group = it == groups_.end() ? fmt::format("GROUP{}", id) : it->second;
      const std::string key = p.group + ":" + p.name;
      if (index_.count(key)) continue;  // first definition wins
      index_[key] = params_.size();
      params_.push_back(std::move(p));
    }
  }

  const Decoder& d_;
  const char* raw_ = nullptr;
  std::string file_name_;
  std::map<int, std::string> groups_;
  std::vector<Parameter> params_;
  std::map<std::string, size_t> index_;
};

bool AllZero(float x, float y, float z) { return x == 0.0f && y == 0.0f && z == 0.0f; }

void DecodeResidualWord(long word, double abs_scale, float* residual, std::uint8_t* mask) {
  *mask = static_cast<std::uint8_t>((word >> 8) & 0x7f);
  *residual = static_cast<float>(static_cast<double>(word & 0xff) * abs_scale);
}

}  // namespace

std::string_view C3dProcessorName(C3dProcessor p) {
  switch (p) {
    case C3dProcessor::kIntel: return "intel";
    case C3dProcessor::kDec: return "dec";
    case C3dProcessor::kMips: return "mips";
  }
  return "?";
}

std::string_view C3dSampleTypeName(C3dSampleType s) { return s == C3dSampleType::kInt16 ? "int16" : "float"; }

double C3dData::MetresPerUnit() const {
  const std::string u = ToLower(TrimString(units));
  if (u == "mm" || u == "millimeters" || u == "millimetres") return 0.001;
  if (u == "cm") return 0.01;
  if (u == "m" || u == "meters" || u == "metres") return 1.0;
  if (u == "dm") return 0.1;
  return 0.0;
}

void C3dData::SetMissing(int frame_index, int point) {
  const size_t s = Index(frame_index, point);
  xyz[3 * s] = xyz[3 * s + 1] = xyz[3 * s + 2] = 0.0f;
  residual[s] = -1.0f;
  camera_mask[s] = 0;
}

void C3dData::AllocateSamples() {
  const size_t n = static_cast<size_t>(num_frames) * static_cast<size_t>(num_points);
  xyz.assign(3 * n, 0.0f);
  residual.assign(n, -1.0f);
  camera_mask.assign(n, 0);
}

std::string StripSubjectPrefix(std::string_view label) {
  const size_t colon = label.rfind(':');
  return std::string(colon == std::string_view::npos ? label : label.substr(colon + 1));
}

std::string SubjectPrefix(std::string_view label) {
  const size_t colon = label.rfind(':');
  return colon == std::string_view::npos ? std::string() : std::string(label.substr(0, colon));
}

bool IsUnlabelledPoint(std::string_view label) {
  const std::string s = StripSubjectPrefix(label);
  if (s.empty()) return true;
  if (s[0] == '*') {
    return s.size() > 1 && std::all_of(s.begin() + 1, s.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); });
  }
  const std::string lower = ToLower(s);
  return StartsWith(lower, "unlabeled") || StartsWith(lower, "unlabelled");
}

std::string_view C3dPointKindName(C3dPointKind k) {
  switch (k) {
    case C3dPointKind::kMarker: return "marker";
    case C3dPointKind::kUnlabelled: return "unlabelled";
    case C3dPointKind::kModelOutput: return "model-output";
    case C3dPointKind::kSegmentAxis: return "segment-axis";
  }
  return "?";
}

std::vector<C3dPointKind> ClassifyPoints(const C3dData& data) {
  std::vector<C3dPointKind> kinds(data.labels.size(), C3dPointKind::kMarker);
  std::map<std::string, int> index;
  for (size_t i = 0; i < data.labels.size(); ++i) index.emplace(data.labels[i], static_cast<int>(i));
  for (const auto& [kind, list] : data.model_outputs) {
    for (const auto& m : list) {
      if (auto it = index.find(m); it != index.end()) kinds[static_cast<size_t>(it->second)] = C3dPointKind::kModelOutput;
    }
  }
  for (size_t i = 0; i < data.labels.size(); ++i) {
    const std::string& l = data.labels[i];
    if (IsUnlabelledPoint(l)) {
      kinds[i] = C3dPointKind::kUnlabelled;
      continue;
    }
    const std::string s = StripSubjectPrefix(l);
    if (s.size() == 4 && s[3] == 'O') {
      const std::string stem = l.substr(0, l.size() - 1);
      bool quad = true;
      for (char c : {'A', 'L', 'P'}) quad = quad && index.count(stem + c);
      if (quad) {
        for (char c : {'O', 'A', 'L', 'P'}) kinds[static_cast<size_t>(index[stem + c])] = C3dPointKind::kSegmentAxis;
      }
    }
  }
  return kinds;
}

C3dData ParseC3d(std::string_view bytes, const std::string& file_name) {
  Decoder d(bytes, file_name);
  if (bytes.size() < kBlock) d.Fail(0, fmt::format("{} bytes: too short for a C3D header block (512)", bytes.size()));
  const int param_block = d.U8(0);
  if (d.U8(1) != kParameterKey) {
    d.Fail(1, fmt::format("not a C3D file (byte 2 of the header is {:#04x}, expected 0x50)", d.U8(1)));
  }
  if (param_block < 2) d.Fail(0, fmt::format("parameter section at block {} (must follow the header block)", param_block));
  const size_t param_start = (static_cast<size_t>(param_block) - 1) * kBlock;
  d.Need(param_start, 4, "the parameter section header");
  const int num_param_blocks = d.U8(param_start + 2);
  const int proc_byte = d.U8(param_start + 3);
  switch (proc_byte - kProcessorBase) {
    case 1: d.set_processor(C3dProcessor::kIntel); break;
    case 2: d.set_processor(C3dProcessor::kDec); break;
    case 3: d.set_processor(C3dProcessor::kMips); break;
    default:
      d.Fail(param_start + 3, fmt::format("unknown processor type {} (84 Intel, 85 DEC, 86 MIPS)", proc_byte));
  }
  if (num_param_blocks == 0) d.Fail(param_start + 2, "the parameter section has 0 blocks");
  const size_t param_end = std::min(bytes.size(), param_start + static_cast<size_t>(num_param_blocks) * kBlock);
  const ParameterSection params(d, bytes.data(), file_name, param_start + 4, param_end);

  C3dData c;
  c.path = file_name;
  c.processor = d.processor();
  const long header_points = d.U16(kHdrPoints);
  c.num_points = static_cast<int>(header_points);
  if (auto used = params.Count("POINT", "USED"); used && *used != header_points) {
    throw InputError(file_name, 0, "POINT:USED",
                     fmt::format("{} points, but the header (byte {}) says {}", *used, kHdrPoints, header_points));
  }
  const float header_scale = d.F32(kHdrScale);
  const double scale = params.Number("POINT", "SCALE").value_or(header_scale);
  if (!std::isfinite(scale) || scale == 0.0) {
    throw InputError(file_name, 0, "POINT:SCALE", fmt::format("scale {} (must be non-zero)", scale));
  }
  c.point_scale = scale;
  c.sample_type = scale < 0 ? C3dSampleType::kFloat : C3dSampleType::kInt16;
  const double rate = params.Number("POINT", "RATE").value_or(d.F32(kHdrRate));
  if (!std::isfinite(rate) || rate <= 0.0 || rate > 1e7) {
    throw InputError(file_name, 0, "POINT:RATE", fmt::format("frame rate {} Hz (must be > 0)", rate));
  }
  c.rate_hz = rate;
  if (auto units = params.Strings("POINT", "UNITS"); !units.empty() && !units[0].empty()) c.units = units[0];

  long data_start = d.U16(kHdrDataStart);
  if (data_start == 0) data_start = params.Count("POINT", "DATA_START").value_or(0);
  if (data_start <= param_block) {
    d.Fail(kHdrDataStart, fmt::format("data section at block {} (must follow the parameter section at block {})",
                                      data_start, param_block));
  }
  const size_t data_offset = (static_cast<size_t>(data_start) - 1) * kBlock;

  // The frame range: header words, or TRIAL:ACTUAL_* (two words each) past 65535.
  long first = d.U16(kHdrFirstFrame);
  long last = d.U16(kHdrLastFrame);
  const Parameter* start_field = params.Find("TRIAL", "ACTUAL_START_FIELD");
  const Parameter* end_field = params.Find("TRIAL", "ACTUAL_END_FIELD");
  if (start_field && end_field && start_field->type == 2 && end_field->type == 2 && start_field->count >= 2 &&
      end_field->count >= 2) {
    const long s = d.U16(start_field->data_offset) + 65536L * d.U16(start_field->data_offset + 2);
    const long e = d.U16(end_field->data_offset) + 65536L * d.U16(end_field->data_offset + 2);
    if (e + 1 < s) params.Fail(*end_field, fmt::format("last frame {} before the first {}", e, s));
    first = s;
    last = e;
  }
  if (last + 1 < first) d.Fail(kHdrLastFrame, fmt::format("last frame {} before the first frame {}", last, first));
  constexpr long kMaxFrameNumber = 1L << 30;
  if (last > kMaxFrameNumber) {
    d.Fail(kHdrLastFrame, fmt::format("last frame {} (swarmcap reads frame numbers up to {})", last, kMaxFrameNumber));
  }
  c.first_frame = static_cast<int>(first);
  c.num_frames = static_cast<int>(last - first + 1);

  c.analog_values_per_frame = d.U16(kHdrAnalogPerFrame);
  c.analog_channels = static_cast<int>(params.Count("ANALOG", "USED").value_or(0));
  c.analog_rate_hz = params.Number("ANALOG", "RATE").value_or(0.0);
  if (c.analog_rate_hz == 0.0 && c.analog_channels > 0) {
    c.analog_rate_hz = rate * d.U16(kHdrAnalogSamples);
  }

  const size_t sample_bytes = c.sample_type == C3dSampleType::kFloat ? 4 : 2;
  const size_t frame_bytes =
      (4 * static_cast<size_t>(c.num_points) + static_cast<size_t>(c.analog_values_per_frame)) * sample_bytes;
  const size_t available = data_offset > bytes.size() ? 0 : bytes.size() - data_offset;
  // Compared by division: frames x frame size may not fit in 64 bits.
  const bool fits = frame_bytes == 0 || static_cast<size_t>(c.num_frames) <= available / frame_bytes;
  if (data_offset > bytes.size() || !fits) {
    d.Fail(data_offset, fmt::format("the data section needs {} frames x {} bytes ({} points and {} analog values "
                                    "per frame), the file has {} bytes from here",
                                    c.num_frames, frame_bytes, c.num_points, c.analog_values_per_frame, available));
  }

  c.labels = params.ContinuedStrings("POINT", "LABELS");
  c.labels.resize(static_cast<size_t>(c.num_points));
  c.descriptions = params.ContinuedStrings("POINT", "DESCRIPTIONS");
  c.descriptions.resize(static_cast<size_t>(c.num_points));
  for (const char* kind : {"ANGLES", "FORCES", "MOMENTS", "POWERS", "SCALARS", "REACTIONS", "MODELED_MARKERS"}) {
    std::vector<std::string> list;
    for (auto& s : params.ContinuedStrings("POINT", kind)) {
      if (!s.empty()) list.push_back(std::move(s));
    }
    if (!list.empty()) c.model_outputs[kind] = std::move(list);
  }
  for (auto& s : params.Strings("SUBJECTS", "NAMES")) {
    if (!s.empty()) c.subjects.push_back(std::move(s));
  }

  // Events: the EVENT group, else the header's table.
  if (params.HasGroup("EVENT") && params.Find("EVENT", "TIMES")) {
    const Parameter& times = *params.Find("EVENT", "TIMES");
    const std::vector<double> t = params.Numbers(times);
    long n = params.Count("EVENT", "USED").value_or(static_cast<long>(t.size() / 2));
    if (n < 0 || static_cast<size_t>(n) * 2 > t.size()) {
      params.Fail(times, fmt::format("{} values for {} events (EVENT:USED)", t.size(), n));
    }
    const auto labels = params.Strings("EVENT", "LABELS");
    const auto contexts = params.Strings("EVENT", "CONTEXTS");
    const auto descriptions = params.Strings("EVENT", "DESCRIPTIONS");
    for (long i = 0; i < n; ++i) {
      C3dEvent e;
      const size_t k = static_cast<size_t>(i);
      e.label = k < labels.size() ? labels[k] : "";
      e.context = k < contexts.size() ? contexts[k] : "";
      e.description = k < descriptions.size() ? descriptions[k] : "";
      e.time_s = static_cast<double>(static_cast<float>(t[2 * k] * 60.0 + t[2 * k + 1]));
      c.events.push_back(std::move(e));
    }
  } else if (d.U16(kHdrEventKey) == kEventLabelKey) {
    const int n = d.U16(kHdrEventCount);
    if (n > kMaxHeaderEvents) d.Fail(kHdrEventCount, fmt::format("{} header events (at most 18)", n));
    for (int i = 0; i < n; ++i) {
      C3dEvent e;
      e.label = TrimString(bytes.substr(kHdrEventLabels + 4 * static_cast<size_t>(i), 4));
      e.time_s = static_cast<double>(d.F32(kHdrEventTimes + 4 * static_cast<size_t>(i)));
      c.events.push_back(std::move(e));
    }
  }

  // Samples.
  c.AllocateSamples();
  const double abs_scale = std::abs(scale);
  for (int f = 0; f < c.num_frames; ++f) {
    size_t at = data_offset + static_cast<size_t>(f) * frame_bytes;
    for (int p = 0; p < c.num_points; ++p, at += 4 * sample_bytes) {
      float x, y, z;
      float residual = 0.0f;
      std::uint8_t mask = 0;
      bool missing;
      if (c.sample_type == C3dSampleType::kFloat) {
        x = d.F32(at);
        y = d.F32(at + 4);
        z = d.F32(at + 8);
        const float w = d.F32(at + 12);
        missing = !(w >= 0.0f);  // negative or NaN
        if (!missing) DecodeResidualWord(static_cast<long>(std::min(w, 32767.0f)), abs_scale, &residual, &mask);
      } else {
        x = static_cast<float>(d.I16(at) * scale);
        y = static_cast<float>(d.I16(at + 2) * scale);
        z = static_cast<float>(d.I16(at + 4) * scale);
        const int w = d.I16(at + 6);
        missing = w < 0;
        if (!missing) DecodeResidualWord(w, abs_scale, &residual, &mask);
      }
      if (missing || AllZero(x, y, z) || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) continue;
      const size_t s = c.Index(f, p);
      c.xyz[3 * s] = x;
      c.xyz[3 * s + 1] = y;
      c.xyz[3 * s + 2] = z;
      c.residual[s] = residual;
      c.camera_mask[s] = mask;
    }
  }
  return c;
}

C3dData ReadC3d(const std::string& path) {
  const std::string bytes = ReadFileToString(path);
  return ParseC3d(bytes, path);
}

// ---------------------------------------------------------------- writing

namespace {

class Encoder {
 public:
  Encoder(C3dProcessor p, const std::string& file) : proc_(p), file_(file) {}
  std::string& out() { return out_; }
  void U8(int v) { out_.push_back(static_cast<char>(static_cast<std::uint8_t>(v))); }
  void U16(std::uint16_t v) {
    if (proc_ == C3dProcessor::kMips) {
      U8(v >> 8);
      U8(v & 0xff);
    } else {
      U8(v & 0xff);
      U8(v >> 8);
    }
  }
  void I16(int v) { U16(static_cast<std::uint16_t>(static_cast<std::int16_t>(v))); }
  void F32(float v) {
    std::uint32_t bits = std::bit_cast<std::uint32_t>(v);
    if (proc_ == C3dProcessor::kDec) {
      if (v == 0.0f) {
        bits = 0;
      } else {
        const float scaled = v * 4.0f;
        if (!std::isfinite(scaled)) throw InputError(file_, 0, "", fmt::format("value {} has no DEC float", v));
        const std::uint32_t ieee = std::bit_cast<std::uint32_t>(scaled);
        // word swap: memory bytes = ieee bytes 2, 3, 0, 1
        U8((ieee >> 16) & 0xff);
        U8((ieee >> 24) & 0xff);
        U8(ieee & 0xff);
        U8((ieee >> 8) & 0xff);
        return;
      }
    }
    if (proc_ == C3dProcessor::kMips) {
      for (int k = 3; k >= 0; --k) U8((bits >> (8 * k)) & 0xff);
    } else {
      for (int k = 0; k < 4; ++k) U8((bits >> (8 * k)) & 0xff);
    }
  }
  void Text(std::string_view s) { out_.append(s); }
  void PadTo(size_t size) {
    if (out_.size() < size) out_.append(size - out_.size(), '\0');
  }
  void PutU16At(size_t off, std::uint16_t v) {
    if (proc_ == C3dProcessor::kMips) {
      out_[off] = static_cast<char>(v >> 8);
      out_[off + 1] = static_cast<char>(v & 0xff);
    } else {
      out_[off] = static_cast<char>(v & 0xff);
      out_[off + 1] = static_cast<char>(v >> 8);
    }
  }

 private:
  C3dProcessor proc_;
  const std::string& file_;
  std::string out_;
};

// Writes parameter records; every record's "next" offset is patched when
// the following record starts.
class ParameterWriter {
 public:
  explicit ParameterWriter(Encoder* e, const std::string& file) : e_(*e), file_(file) {}

  void Group(int id, std::string_view name, std::string_view description) {
    Begin(-id, name);
    e_.U8(static_cast<int>(description.size()));
    e_.Text(description);
  }
  void Int16s(int group, std::string_view name, const std::vector<int>& dims, const std::vector<int>& values) {
    Param(group, name, 2, dims);
    for (int v : values) e_.I16(v);
    End();
  }
  void Int16(int group, std::string_view name, int value) { Int16s(group, name, {}, {value}); }
  void Floats(int group, std::string_view name, const std::vector<int>& dims, const std::vector<float>& values) {
    Param(group, name, 4, dims);
    for (float v : values) e_.F32(v);
    End();
  }
  void Float(int group, std::string_view name, float value) { Floats(group, name, {}, {value}); }
  void Strings(int group, std::string_view name, const std::vector<std::string>& values) {
    size_t len = 1;
    for (const auto& s : values) len = std::max(len, s.size());
    if (len > 255) throw InputError(file_, 0, std::string(name), "a string longer than 255 characters");
    if (values.size() > 255) throw InputError(file_, 0, std::string(name), "more than 255 strings in one parameter");
    Param(group, name, -1, {static_cast<int>(len), static_cast<int>(values.size())});
    for (const auto& s : values) {
      e_.Text(s);
      e_.out().append(len - s.size(), ' ');
    }
    End();
  }
  void String(int group, std::string_view name, const std::string& value) {
    const size_t len = std::max<size_t>(1, value.size());
    if (len > 255) throw InputError(file_, 0, std::string(name), "a string longer than 255 characters");
    Param(group, name, -1, {static_cast<int>(len)});
    e_.Text(value);
    e_.out().append(len - value.size(), ' ');
    End();
  }
  // NAME, NAME2, ... holding at most `per_param` strings each (at least one parameter).
  void ContinuedStrings(int group, std::string_view name, const std::vector<std::string>& values) {
    size_t len = 1;
    for (const auto& s : values) len = std::max(len, s.size());
    // A record's offset word is a signed 16-bit number: keep each record below 32 KB.
    const size_t per_param = std::max<size_t>(1, std::min<size_t>(255, 32000 / len));
    size_t k = 0;
    int n = 1;
    do {
      const size_t m = std::min(per_param, values.size() - k);
      std::vector<std::string> part(values.begin() + static_cast<long>(k), values.begin() + static_cast<long>(k + m));
      Strings(group, n == 1 ? std::string(name) : fmt::format("{}{}", name, n), part);
      k += m;
      ++n;
    } while (k < values.size());
  }
  void Finish() {
    // The last record's offset is 0.
    if (last_offset_at_) e_.PutU16At(*last_offset_at_, 0);
  }

 private:
  void Begin(int id, std::string_view name) {
    Close();
    const std::string upper = Upper(name);
    e_.U8(static_cast<int>(upper.size()));
    e_.U8(id);
    e_.Text(upper);
    last_offset_at_ = e_.out().size();
    e_.U16(0);
  }
  void Param(int group, std::string_view name, int type, const std::vector<int>& dims) {
    Begin(group, name);
    e_.U8(type);
    e_.U8(static_cast<int>(dims.size()));
    for (int dim : dims) e_.U8(dim);
  }
  void End() { e_.U8(0); }  // no description
  void Close() {
    if (!last_offset_at_) return;
    const size_t delta = e_.out().size() - *last_offset_at_;
    if (delta > 32767) throw InputError(file_, 0, "", "a parameter record larger than 32 KB");
    e_.PutU16At(*last_offset_at_, static_cast<std::uint16_t>(delta));
  }

  Encoder& e_;
  const std::string& file_;
  std::optional<size_t> last_offset_at_;
};

std::vector<int> TwoWords(long v) { return {static_cast<int>(v & 0xffff), static_cast<int>((v >> 16) & 0xffff)}; }

}  // namespace

std::string C3dToBytes(const C3dData& c, const C3dWriteOptions& options) {
  const std::string& file = c.path;
  const size_t n = static_cast<size_t>(std::max(0, c.num_frames)) * static_cast<size_t>(std::max(0, c.num_points));
  if (c.num_points < 0 || c.num_frames < 0 || c.num_points > 65535) {
    throw InputError(file, 0, "POINT:USED", fmt::format("{} points x {} frames", c.num_points, c.num_frames));
  }
  if (c.xyz.size() != 3 * n || c.residual.size() != n || c.camera_mask.size() != n) {
    throw InputError(file, 0, "", "sample arrays do not match frames x points");
  }
  if (c.labels.size() != static_cast<size_t>(c.num_points)) {
    throw InputError(file, 0, "POINT:LABELS", fmt::format("{} labels for {} points", c.labels.size(), c.num_points));
  }
  if (!(c.rate_hz > 0.0) || !std::isfinite(c.rate_hz)) {
    throw InputError(file, 0, "POINT:RATE", fmt::format("rate {} Hz", c.rate_hz));
  }
  if (c.first_frame < 1) throw InputError(file, 0, "TRIAL:ACTUAL_START_FIELD", "first frame below 1");
  double abs_scale = std::abs(c.point_scale);
  if (!(abs_scale > 0.0) || !std::isfinite(abs_scale)) abs_scale = 1.0;
  const bool is_float = options.sample_type == C3dSampleType::kFloat;
  const float scale_written = static_cast<float>(is_float ? -abs_scale : abs_scale);
  std::vector<std::string> descriptions = c.descriptions;
  descriptions.resize(static_cast<size_t>(c.num_points));

  // Parameters first (their size fixes the data start).
  Encoder pe(options.processor, file);
  pe.U8(1);
  pe.U8(kParameterKey);
  pe.U8(0);  // number of blocks, patched
  pe.U8(kProcessorBase + 1 + static_cast<int>(options.processor));
  ParameterWriter w(&pe, file);
  const long last = static_cast<long>(c.first_frame) + c.num_frames - 1;
  w.Group(1, "POINT", "3-D point parameters");
  w.Int16(1, "USED", c.num_points);
  w.Float(1, "SCALE", scale_written);
  w.Float(1, "RATE", static_cast<float>(c.rate_hz));
  w.Int16(1, "DATA_START", 0);  // patched below
  const size_t data_start_value_at = pe.out().size() - 2 - 1;  // value, then description length byte
  w.Int16(1, "FRAMES", static_cast<int>(std::min<long>(c.num_frames, 65535)));
  w.String(1, "UNITS", c.units);
  w.ContinuedStrings(1, "LABELS", c.labels);
  w.ContinuedStrings(1, "DESCRIPTIONS", descriptions);
  for (const auto& [kind, list] : c.model_outputs) w.ContinuedStrings(1, kind, list);
  w.Group(2, "ANALOG", "analog data (none)");
  w.Int16(2, "USED", 0);
  w.Float(2, "RATE", static_cast<float>(c.rate_hz));
  w.Group(3, "TRIAL", "trial");
  w.Int16s(3, "ACTUAL_START_FIELD", {2}, TwoWords(c.first_frame));
  w.Int16s(3, "ACTUAL_END_FIELD", {2}, TwoWords(last));
  w.Group(5, "MANUFACTURER", "the writer");
  w.String(5, "COMPANY", "swarmcap");
  w.String(5, "SOFTWARE", "swarmcap 0.1.0");
  if (!c.subjects.empty()) {
    w.Group(6, "SUBJECTS", "subjects");
    w.Int16(6, "USED", static_cast<int>(c.subjects.size()));
    w.Strings(6, "NAMES", c.subjects);
  }
  if (!c.events.empty()) {
    if (c.events.size() > 255) throw InputError(file, 0, "EVENT:USED", "more than 255 events");
    std::vector<float> times;
    std::vector<std::string> labels, contexts, descs;
    for (const auto& e : c.events) {
      times.push_back(0.0f);
      times.push_back(static_cast<float>(e.time_s));
      labels.push_back(e.label);
      contexts.push_back(e.context);
      descs.push_back(e.description);
    }
    w.Group(4, "EVENT", "events");
    w.Int16(4, "USED", static_cast<int>(c.events.size()));
    w.Floats(4, "TIMES", {2, static_cast<int>(c.events.size())}, times);
    w.Strings(4, "LABELS", labels);
    w.Strings(4, "CONTEXTS", contexts);
    w.Strings(4, "DESCRIPTIONS", descs);
  }
  w.Finish();
  const size_t param_blocks = (pe.out().size() + kBlock - 1) / kBlock;
  if (param_blocks > 255) throw InputError(file, 0, "POINT:LABELS", "parameters need more than 255 blocks");
  pe.PadTo(param_blocks * kBlock);
  pe.out()[2] = static_cast<char>(param_blocks);
  const size_t data_start = 2 + param_blocks;
  pe.PutU16At(data_start_value_at, static_cast<std::uint16_t>(data_start));

  Encoder e(options.processor, file);
  e.U8(2);
  e.U8(kParameterKey);
  e.U16(static_cast<std::uint16_t>(c.num_points));
  e.U16(0);  // analog values per frame
  e.U16(static_cast<std::uint16_t>(std::min<long>(c.first_frame, 65535)));
  e.U16(static_cast<std::uint16_t>(std::min<long>(last, 65535)));
  e.U16(0);  // max interpolation gap
  e.F32(scale_written);
  e.U16(static_cast<std::uint16_t>(data_start));
  e.U16(0);  // analog samples per frame
  e.F32(static_cast<float>(c.rate_hz));
  e.PadTo(kHdrEventKey);
  e.U16(kEventLabelKey);
  e.U16(0);  // no header events (they are in the EVENT group)
  e.PadTo(kBlock);
  e.Text(pe.out());
  SWARMCAP_CHECK(e.out().size() == (data_start - 1) * kBlock);

  e.out().reserve(e.out().size() + n * (is_float ? 16 : 8));
  for (int f = 0; f < c.num_frames; ++f) {
    for (int p = 0; p < c.num_points; ++p) {
      const size_t s = c.Index(f, p);
      const bool missing = c.residual[s] < 0.0f;
      int word = -1;
      if (!missing) {
        const long byte = std::lround(static_cast<double>(c.residual[s]) / abs_scale);
        word = (static_cast<int>(c.camera_mask[s] & 0x7f) << 8) | static_cast<int>(std::clamp(byte, 0L, 255L));
      }
      if (is_float) {
        for (int k = 0; k < 3; ++k) e.F32(missing ? 0.0f : c.xyz[3 * s + k]);
        e.F32(static_cast<float>(word));
      } else {
        for (int k = 0; k < 3; ++k) {
          const double v = missing ? 0.0 : std::round(static_cast<double>(c.xyz[3 * s + k]) / abs_scale);
          if (v < -32768 || v > 32767) {
            throw InputError(file, 0, "POINT:SCALE",
                             fmt::format("coordinate {} does not fit int16 at scale {}", c.xyz[3 * s + k], abs_scale));
          }
          e.I16(static_cast<int>(v));
        }
        e.I16(word);
      }
    }
  }
  e.PadTo((e.out().size() + kBlock - 1) / kBlock * kBlock);
  return std::move(e.out());
}

void WriteC3d(const C3dData& data, const std::string& path, const C3dWriteOptions& options) {
  WriteFileAtomically(path, C3dToBytes(data, options));
}

bool IsSwarmcapC3d(const std::string& path) {
  try {
    const std::string bytes = ReadFileToString(path);
    Decoder d(bytes, path);
    if (bytes.size() < kBlock || d.U8(1) != kParameterKey || d.U8(0) < 2) return false;
    const size_t start = (static_cast<size_t>(d.U8(0)) - 1) * kBlock;
    const int proc = d.U8(start + 3) - kProcessorBase;
    if (proc < 1 || proc > 3) return false;
    d.set_processor(static_cast<C3dProcessor>(proc - 1));
    const size_t end = std::min(bytes.size(), start + static_cast<size_t>(d.U8(start + 2)) * kBlock);
    const ParameterSection params(d, bytes.data(), path, start + 4, end);
    const auto company = params.Strings("MANUFACTURER", "COMPANY");
    return !company.empty() && company[0] == "swarmcap";
  } catch (const InputError&) {
    return false;
  }
}

}  // namespace swarmcap
