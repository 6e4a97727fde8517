#include "swarmcap/experiment/paper_numbers.h"

#include <limits>

namespace swarmcap {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

const std::vector<PaperMetrics>& PaperTable2() {
  static const std::vector<PaperMetrics> t = {
      {"stretch", 96.78, 7.61, 12.69, 1.00}, {"wave", 99.69, 6.14, 6.51, 4.52},
      {"walk", 99.22, 5.22, 3.38, 4.65},     {"jump", 94.85, 13.53, 19.90, 16.14},
      {"skip", 96.43, 16.02, 21.40, 14.72},  {"mean", 97.39, 9.70, 12.77, 10.21},
  };
  return t;
}

const std::vector<PaperMetrics>& PaperTable4() {
  static const std::vector<PaperMetrics> t = {
      {"base", 97.39, 9.70, 12.77, 10.21},
      {"config1", 68.90, kNaN, 145.51, 121.09},
      {"config2", 95.78, 10.34, 16.49, 13.68},
      {"config3", 80.19, kNaN, 100.16, 98.31},
  };
  return t;
}

const std::vector<PaperMetrics>& PaperTable5() {
  static const std::vector<PaperMetrics> t = {
      {"stretch", 93.57, 8.89, 21.68, 22.46}, {"wave", 100.0, 6.75, 6.75, 1.74},
      {"walk", 90.29, 7.13, 25.49, 22.75},    {"jump", 72.15, 20.85, 73.27, 58.22},
      {"skip", 88.24, 17.95, 41.42, 52.25},   {"mean", 88.85, 12.32, 33.72, 31.48},
  };
  return t;
}

const std::vector<PaperStageTime>& PaperTable6() {
  static const std::vector<PaperStageTime> t = {
      {"torso", 0.4}, {"arms", 0.7}, {"legs", 0.55}, {"head", 0.32}};
  return t;
}

const std::vector<PaperComparison>& PaperTable7() {
  static const std::vector<PaperComparison> t = {
      {"stretch", 10.66, 56.63, 69.08}, {"wave", 6.77, 75.85, 81.94},  {"walk", 5.65, 42.68, 79.67},
      {"jump", 19.87, 138.45, 311.05},  {"skip", 15.48, 69.11, 118.01}, {"mean", 11.69, 76.55, 131.95},
  };
  return t;
}

const PaperMetrics* FindPaperRow(const std::vector<PaperMetrics>& table, std::string_view row) {
  for (const PaperMetrics& m : table) {
    if (m.row == row) return &m;
  }
  return nullptr;
}

const PaperComparison* FindPaperRow(const std::vector<PaperComparison>& table, std::string_view row) {
  for (const PaperComparison& m : table) {
    if (m.row == row) return &m;
  }
  return nullptr;
}

}  // namespace swarmcap
