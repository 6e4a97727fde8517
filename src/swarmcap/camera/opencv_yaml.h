// A reader for the subset of YAML that OpenCV's FileStorage writes (and that
// EasyMocap's calibration files use):
//
//   %YAML:1.0                      (or %YAML 1.0; required first line)
//   ---                            (optional)
//   names:                         (a block list of scalars ...)
//      - "1"
//   names2: [ "1", "2" ]           (... or a flow list, may span lines)
//   K_1: !!opencv-matrix           (a matrix: rows, cols, dt, data)
//      rows: 3
//      cols: 3
//      dt: d
//      data: [ 1., 0., 2., 0.,     (data may span several lines)
//          1., 3., 0., 0., 1. ]
//   H_1: 576                       (a scalar, quotes optional)
//
// Comments (# ...) and blank lines are ignored. Anything else (nested maps,
// anchors, multi-document files) is an InputError naming file and line.
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace swarmcap {

struct OpenCvYamlValue {
  enum class Kind { kScalar, kList, kMatrix };
  Kind kind = Kind::kScalar;
  int line = 0;                    // 1-based line of the key
  std::string scalar;              // kScalar, unquoted
  std::vector<std::string> items;  // kList, unquoted
  // kMatrix: rows x cols values, row-major (data.size() == rows * cols).
  int rows = 0;
  int cols = 0;
  std::string dt;
  std::vector<double> data;
};

struct OpenCvYaml {
  std::string file;
  std::vector<std::pair<std::string, OpenCvYamlValue>> entries;  // file order

  // nullptr when absent.
  const OpenCvYamlValue* Find(std::string_view key) const;
};

OpenCvYaml ParseOpenCvYaml(const std::string& text, const std::string& file);
OpenCvYaml ReadOpenCvYaml(const std::string& path);

}  // namespace swarmcap
