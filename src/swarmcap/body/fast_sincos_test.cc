#include "swarmcap/body/fast_sincos.h"

#include <limits>
#include <random>

#include <gtest/gtest.h>

namespace swarmcap::internal {
namespace {

TEST(FastSinCos, MatchesTheStandardLibrary) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double worst = 0.0;
  for (int i = 0; i < 200000; ++i) {
    const double scale = i % 4 == 0 ? 5e4 : (i % 4 == 1 ? 1.0 : 10.0);
    const double x = scale * u(rng);
    double s, c;
    SinCos(x, &s, &c);
    worst = std::max({worst, std::abs(s - std::sin(x)), std::abs(c - std::cos(x))});
  }
  EXPECT_LT(worst, 5e-16);
  for (double x : {0.0, -0.0, 1e-300, 1.5707963267948966, 3.141592653589793, -2.356194490192345,
                   1e6, -3e7}) {
    double s, c;
    SinCos(x, &s, &c);
    EXPECT_NEAR(s, std::sin(x), 5e-16) << x;
    EXPECT_NEAR(c, std::cos(x), 5e-16) << x;
  }
  double s, c;
  SinCos(std::numeric_limits<double>::quiet_NaN(), &s, &c);
  EXPECT_TRUE(std::isnan(s) && std::isnan(c));
}

}  // namespace
}  // namespace swarmcap::internal
