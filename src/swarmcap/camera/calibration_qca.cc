// Qualisys QCA calibration (XML). A small scanner for the XML subset QTM
// writes: elements with attributes, no text content that matters.
#include <cctype>
#include <cmath>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "swarmcap/camera/calibration_internal.h"
#include "swarmcap/camera/calibration_io.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap {
namespace {

// Qualisys sensor coordinates are 64 times the pixel coordinates.
constexpr double kSensorUnitsPerPixel = 64.0;

struct XmlElement {
  std::string name;
  std::vector<std::pair<std::string, std::string>> attributes;
  int line = 0;
  int parent = -1;

  const std::string* Find(std::string_view key) const {
    for (const auto& [k, v] : attributes) {
      if (k == key) return &v;
    }
    return nullptr;
  }
};

class XmlScanner {
 public:
  XmlScanner(const std::string& text, const std::string& file) : text_(text), file_(file) {}

  std::vector<XmlElement> Scan() {
    std::vector<XmlElement> elements;
    std::vector<int> open;  // stack of element indices
    while (true) {
      const size_t lt = text_.find('<', pos_);
      if (lt == std::string::npos) break;
      Advance(lt);
      if (text_.compare(pos_, 4, "<!--") == 0) {
        SkipPast("-->", "an unterminated comment");
      } else if (text_.compare(pos_, 2, "<?") == 0) {
        SkipPast("?>", "an unterminated <? ?> declaration");
      } else if (text_.compare(pos_, 9, "<![CDATA[") == 0) {
        SkipPast("]]>", "an unterminated CDATA section");
      } else if (text_.compare(pos_, 2, "<!") == 0) {
        SkipPast(">", "an unterminated <! > declaration");
      } else if (text_.compare(pos_, 2, "</") == 0) {
        const int line = line_;
        Advance(pos_ + 2);
        const std::string name = Name();
        SkipSpace();
        Expect('>');
        if (open.empty() || elements[open.back()].name != name) {
          throw InputError(file_, line, name,
                           fmt::format("unexpected closing tag </{}>{}", name,
                                       open.empty() ? "" : " (expected </" + elements[open.back()].name + ">)"));
        }
        open.pop_back();
      } else {
        XmlElement e;
        e.line = line_;
        e.parent = open.empty() ? -1 : open.back();
        Advance(pos_ + 1);
        e.name = Name();
        bool self_closing = false;
        while (true) {
          SkipSpace();
          if (pos_ >= text_.size()) throw InputError(file_, e.line, e.name, "unterminated tag");
          if (text_[pos_] == '/') {
            Advance(pos_ + 1);
            Expect('>');
            self_closing = true;
            break;
          }
          if (text_[pos_] == '>') {
            Advance(pos_ + 1);
            break;
          }
          std::string key = Name();
          SkipSpace();
          Expect('=');
          SkipSpace();
          if (pos_ >= text_.size() || (text_[pos_] != '"' && text_[pos_] != '\'')) {
            throw InputError(file_, line_, e.name + "@" + key, "expected a quoted attribute value");
          }
          const char q = text_[pos_];
          const size_t end = text_.find(q, pos_ + 1);
          if (end == std::string::npos) throw InputError(file_, line_, e.name + "@" + key, "unterminated attribute value");
          std::string value = Decode(text_.substr(pos_ + 1, end - pos_ - 1));
          Advance(end + 1);
          e.attributes.emplace_back(std::move(key), std::move(value));
        }
        elements.push_back(std::move(e));
        if (!self_closing) open.push_back(static_cast<int>(elements.size()) - 1);
      }
    }
    if (!open.empty()) {
      throw InputError(file_, elements[open.back()].line, elements[open.back()].name,
                       "element <" + elements[open.back()].name + "> is never closed");
    }
    return elements;
  }

 private:
  void Advance(size_t to) {
    for (; pos_ < to && pos_ < text_.size(); ++pos_) {
      if (text_[pos_] == '\n') ++line_;
    }
  }
  void SkipPast(const char* end, const char* what) {
    const size_t p = text_.find(end, pos_);
    if (p == std::string::npos) throw InputError(file_, line_, "", std::string("XML: ") + what);
    Advance(p + std::char_traits<char>::length(end));
  }
  void SkipSpace() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) Advance(pos_ + 1);
  }
  void Expect(char c) {
    if (pos_ >= text_.size() || text_[pos_] != c) {
      throw InputError(file_, line_, "", fmt::format("XML: expected '{}'", c));
    }
    Advance(pos_ + 1);
  }
  std::string Name() {
    const size_t start = pos_;
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == ':' || c == '.') {
        ++pos_;
      } else {
        break;
      }
    }
    if (pos_ == start) throw InputError(file_, line_, "", "XML: expected a name");
    return text_.substr(start, pos_ - start);
  }
  static std::string Decode(const std::string& s) {
    if (s.find('&') == std::string::npos) return s;
    std::string out;
    for (size_t k = 0; k < s.size(); ++k) {
      static const std::pair<const char*, char> kEntities[] = {
          {"&lt;", '<'}, {"&gt;", '>'}, {"&amp;", '&'}, {"&quot;", '"'}, {"&apos;", '\''}};
      bool done = false;
      for (const auto& [entity, c] : kEntities) {
        if (s.compare(k, std::char_traits<char>::length(entity), entity) == 0) {
          out += c;
          k += std::char_traits<char>::length(entity) - 1;
          done = true;
          break;
        }
      }
      if (!done) out += s[k];
    }
    return out;
  }

  const std::string& text_;
  const std::string& file_;
  size_t pos_ = 0;
  int line_ = 1;
};

}  // namespace

Rig ParseQualisysQca(const std::string& text, const std::string& file) {
  const std::vector<XmlElement> elements = XmlScanner(text, file).Scan();
  if (elements.empty() || elements[0].name != "calibration") {
    throw InputError(file, elements.empty() ? 0 : elements[0].line, "",
                     "expected a Qualisys <calibration> document");
  }
  auto child = [&](int parent, const char* name) -> const XmlElement* {
    for (const XmlElement& e : elements) {
      if (e.parent == parent && e.name == name) return &e;
    }
    return nullptr;
  };
  Rig rig;
  std::vector<int> lines;
  int index = 0;
  for (int i = 0; i < static_cast<int>(elements.size()); ++i) {
    const XmlElement& cam = elements[i];
    if (cam.name != "camera" || cam.parent < 0 || elements[cam.parent].name != "cameras") continue;
    const std::string serial = cam.Find("serial") ? *cam.Find("serial") : fmt::format("cam{}", index + 1);
    const std::string prefix = fmt::format("camera[{}]", index);
    auto need = [&](const char* name) -> const XmlElement& {
      const XmlElement* e = child(i, name);
      if (!e) throw InputError(file, cam.line, prefix + "." + name, fmt::format("camera '{}': missing <{}>", serial, name));
      return *e;
    };
    auto number = [&](const XmlElement& e, const char* key) {
      const std::string field = prefix + "." + e.name + "." + key;
      const std::string* v = e.Find(key);
      if (!v) throw InputError(file, e.line, field, fmt::format("camera '{}': missing attribute {}", serial, key));
      return ParseDouble(*v, {file, e.line, field}, "a number");
    };
    if (const std::string* rot = cam.Find("viewrotation")) {
      if (ParseDouble(*rot, {file, cam.line, prefix + ".viewrotation"}) != 0.0) {
        throw InputError(file, cam.line, prefix + ".viewrotation",
                         fmt::format("camera '{}': rotated views (viewrotation {}) are not supported", serial, *rot));
      }
    }
    const XmlElement& fov = need("fov_video");
    const XmlElement& transform = need("transform");
    const XmlElement& intrinsic = need("intrinsic");
    const double left = number(fov, "left"), top = number(fov, "top");
    const double right = number(fov, "right"), bottom = number(fov, "bottom");
    Camera c;
    c.name = serial;
    const double w = right - left + 1.0, h = bottom - top + 1.0;
    if (!(w >= 1.0 && h >= 1.0 && w <= 1e6 && h <= 1e6) || w != std::round(w) || h != std::round(h)) {
      throw InputError(file, fov.line, prefix + ".fov_video",
                       fmt::format("camera '{}': bad video rectangle {}x{}", serial, w, h));
    }
    c.width = static_cast<int>(w);
    c.height = static_cast<int>(h);
    // (Every value is read before any comma initializer: a throw inside one
    // trips Eigen's assertion on too few coefficients.)
    const double fx = number(intrinsic, "focalLengthU") / kSensorUnitsPerPixel;
    const double fy = number(intrinsic, "focalLengthV") / kSensorUnitsPerPixel;
    const double cx = number(intrinsic, "centerPointU") / kSensorUnitsPerPixel - left;
    const double cy = number(intrinsic, "centerPointV") / kSensorUnitsPerPixel - top;
    const double skew = (intrinsic.Find("skew") ? number(intrinsic, "skew") : 0.0) / kSensorUnitsPerPixel;
    c.K << fx, skew, cx, 0.0, fy, cy, 0.0, 0.0, 1.0;
    c.dist[0] = number(intrinsic, "radialDistortion1");
    c.dist[1] = number(intrinsic, "radialDistortion2");
    c.dist[2] = number(intrinsic, "tangentalDistortion1");
    c.dist[3] = number(intrinsic, "tangentalDistortion2");
    c.dist[4] = number(intrinsic, "radialDistortion3");
    Eigen::Matrix3d r;
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) r(a, b) = number(transform, fmt::format("r{}{}", a + 1, b + 1).c_str());
    }
    const double x_mm = number(transform, "x"), y_mm = number(transform, "y"), z_mm = number(transform, "z");
    const Eigen::Vector3d centre_m = Eigen::Vector3d(x_mm, y_mm, z_mm) / 1000.0;
    // QTM camera frame: x right, y up, looking along -z; ours: y down, +z.
    c.R = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal() * r;
    c.t = -c.R * centre_m;
    rig.cameras.push_back(std::move(c));
    lines.push_back(cam.line);
    ++index;
  }
  if (rig.cameras.empty()) throw InputError(file, elements[0].line, "cameras", "no <camera> in <cameras>");
  internal::ValidateRig(
      rig, file,
      [](int i, const std::string& f) {
        const std::string element = f == "K" || f == "dist" ? "intrinsic"
                                    : f == "R" || f == "t"  ? "transform"
                                    : f == "name"           ? "serial"
                                                            : "fov_video";
        return fmt::format("camera[{}].{}", i, element);
      },
      [&](int i) { return lines[i]; });
  return rig;
}

Rig ReadQualisysQca(const std::string& path) { return ParseQualisysQca(ReadFileToString(path), path); }

}  // namespace swarmcap
