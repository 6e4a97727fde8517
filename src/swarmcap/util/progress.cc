#include "swarmcap/util/progress.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include <fmt/format.h>

namespace swarmcap {

std::string DurationText(double seconds) {
  const long s = std::lround(std::max(0.0, seconds));
  if (s < 60) return fmt::format("{} s", s);
  if (s < 3600) return fmt::format("{} min {:02d} s", s / 60, s % 60);
  return fmt::format("{} h {:02d} min", s / 3600, (s % 3600) / 60);
}

std::string ProgressText(const std::string& what, int done, int total, double elapsed_s, bool bar) {
  std::string text;
  if (bar) {
    constexpr int kWidth = 30;
    const int filled = total > 0 ? std::min(kWidth, static_cast<int>(static_cast<long>(done) * kWidth / total)) : 0;
    text = fmt::format("{} [{}{}] {}/{} frames", what, std::string(filled, '#'), std::string(kWidth - filled, ' '),
                       done, total);
  } else {
    const int pct = total > 0 ? static_cast<int>(100L * done / total) : 100;
    text = fmt::format("{}: {}/{} frames ({} %)", what, done, total, pct);
  }
  text += ", " + DurationText(elapsed_s);
  if (done >= total) return text + ", done";
  if (done > 0) text += ", about " + DurationText(elapsed_s * (total - done) / done) + " left";
  return text;
}

ProgressPrinter::ProgressPrinter(std::string what, bool bar, std::FILE* out, double interval_s)
    : what_(std::move(what)), bar_(bar), out_(out), interval_s_(interval_s), start_(std::chrono::steady_clock::now()) {}

void ProgressPrinter::Update(int done, int total) {
  const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const bool end = done >= total;
  if (bar_) {
    std::fprintf(out_, "\r%s   ", ProgressText(what_, done, total, t, true).c_str());
    if (end) std::fprintf(out_, "\n");
  } else {
    if (!end && last_print_s_ >= 0 && t - last_print_s_ < interval_s_) return;
    if (!end && last_print_s_ < 0 && t < interval_s_) return;  // short work prints only its end
    std::fprintf(out_, "%s\n", ProgressText(what_, done, total, t, false).c_str());
    last_print_s_ = t;
  }
  std::fflush(out_);
}

}  // namespace swarmcap
