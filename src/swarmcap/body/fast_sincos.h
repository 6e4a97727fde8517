// sin and cos of one angle together, for the kinematics' hot loop: about 3x
// faster than std::sin + std::cos and accurate to a few units in the last
// place for |x| < 1e5 (Cody-Waite reduction by pi/2, Taylor polynomials on
// [-pi/4, pi/4]). Larger or non-finite arguments fall back to std::sin/cos.
#pragma once

#include <cmath>
#include <cstdint>

namespace swarmcap::internal {

inline void SinCos(double x, double* sin_x, double* cos_x) {
  if (!(std::abs(x) < 1e5)) {  // also NaN
    *sin_x = std::sin(x);
    *cos_x = std::cos(x);
    return;
  }
  constexpr double kTwoOverPi = 6.36619772367581382433e-01;
  // pi/2 in three parts (fdlibm): p1 has 33 significant bits, so k * p1 is exact.
  constexpr double kPio2_1 = 1.57079632673412561417e+00;
  constexpr double kPio2_2 = 6.07710050630396597660e-11;
  constexpr double kPio2_3 = 2.02226624879595063154e-21;
  constexpr double kRound = 6755399441055744.0;  // 1.5 * 2^52: adding it rounds to an integer
  const double k = (x * kTwoOverPi + kRound) - kRound;
  const double r = ((x - k * kPio2_1) - k * kPio2_2) - k * kPio2_3;
  const double r2 = r * r;
  // sin r = r (1 - r^2/3! + r^4/5! - ... - r^14/15!), cos r = 1 - r^2/2! + ... + r^16/16!.
  const double s =
      r + r * r2 *
              (-1.0 / 6 +
               r2 * (1.0 / 120 +
                     r2 * (-1.0 / 5040 +
                           r2 * (1.0 / 362880 +
                                 r2 * (-1.0 / 39916800 +
                                       r2 * (1.0 / 6227020800 + r2 * (-1.0 / 1307674368000.0)))))));
  const double c =
      1.0 +
      r2 * (-0.5 +
            r2 * (1.0 / 24 +
                  r2 * (-1.0 / 720 +
                        r2 * (1.0 / 40320 +
                              r2 * (-1.0 / 3628800 +
                                    r2 * (1.0 / 479001600 +
                                          r2 * (-1.0 / 87178291200.0 + r2 * (1.0 / 20922789888000.0))))))));
  // Quadrant fix-up without branches (the quadrant of a random angle is not
  // predictable).
  const int64_t quadrant = static_cast<int64_t>(k) & 3;
  const double a = (quadrant & 1) ? c : s;
  const double b = (quadrant & 1) ? s : c;
  *sin_x = (quadrant & 2) ? -a : a;
  *cos_x = ((quadrant + 1) & 2) ? -b : b;
}

}  // namespace swarmcap::internal
