// A fast log(1 + x) for the likelihood's kernel and the tracker's point
// prior (their hot loops).
#pragma once

#include <bit>
#include <cmath>
#include <cstdint>

namespace swarmcap::internal {

// log(1 + x) for finite x >= 0, without a libm call and with a short
// dependency chain (the robust kernel is evaluated ~76 times per pose and
// the tracker's point prior once per triangulated point; a libm log1p, or
// a long series, makes the evaluation latency-bound).
// y = 1 + x = 2^e m, m in [1, 2); c = the centre of m's 1/128 interval
// (tabulated with 1/c and log c); r = m / c - 1, |r| < 2^-8; log y =
// e ln 2 + log c + log(1 + r), the last by its series to r^5 (truncation
// < 2e-15). The rounding of 1 + x costs at most ~1.1e-16 absolute, harmless
// for a cost.
struct LogTable {
  static constexpr int kBits = 7;
  double inv_c[1 << kBits];
  double log_c[1 << kBits];
  LogTable() {
    for (int i = 0; i < (1 << kBits); ++i) {
      const double c = 1.0 + (i + 0.5) / (1 << kBits);
      inv_c[i] = 1.0 / c;
      log_c[i] = std::log(c);
    }
  }
};
inline const LogTable kLogTable;

inline double Log1pNonNegative(double x) {
  constexpr double kLn2 = 6.93147180559945309417e-01;
  const double y = 1.0 + x;
  const uint64_t bits = std::bit_cast<uint64_t>(y);
  const int e = static_cast<int>(bits >> 52) - 1023;  // y >= 1: the sign bit is 0
  const int i = static_cast<int>(bits >> (52 - LogTable::kBits)) & ((1 << LogTable::kBits) - 1);
  const double m = std::bit_cast<double>((bits & 0x000fffffffffffffULL) | 0x3ff0000000000000ULL);
  const double r = m * kLogTable.inv_c[i] - 1.0;
  const double r2 = r * r;
  // r - r^2/2 + r^3/3 - r^4/4 + r^5/5, evaluated in two independent halves.
  const double p = r - 0.5 * r2 + r2 * r * ((1.0 / 3) - 0.25 * r + 0.2 * r2);
  return (e * kLn2 + kLogTable.log_c[i]) + p;
}

}  // namespace swarmcap::internal
