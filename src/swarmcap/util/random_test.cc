#include "swarmcap/util/random.h"

#include <gtest/gtest.h>

#include <cmath>

namespace swarmcap {
namespace {

TEST(Rng, SameSeedSameStream) {
  Rng a(42), b(42), c(43);
  for (int i = 0; i < 100; ++i) {
    uint64_t x = a.NextU64();
    EXPECT_EQ(x, b.NextU64());
    (void)c;
  }
  EXPECT_NE(Rng(42).NextU64(), Rng(43).NextU64());
}

TEST(Rng, DeriveSeedDependsOnEveryKey) {
  EXPECT_NE(DeriveSeed(1, {2, 3}), DeriveSeed(1, {3, 2}));
  EXPECT_NE(DeriveSeed(1, {2, 3}), DeriveSeed(2, {2, 3}));
  EXPECT_EQ(DeriveSeed(1, {2, 3}), DeriveSeed(1, {2, 3}));
}

TEST(Rng, MomentsOfDistributions) {
  Rng rng(7);
  const int n = 200000;
  double sum = 0, sum2 = 0, usum = 0, psum = 0;
  for (int i = 0; i < n; ++i) {
    double x = rng.Normal();
    sum += x;
    sum2 += x * x;
    usum += rng.Uniform();
    psum += rng.Poisson(3.8);
  }
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sum2 / n, 1.0, 0.01);
  EXPECT_NEAR(usum / n, 0.5, 0.005);
  EXPECT_NEAR(psum / n, 3.8, 0.03);
}

}  // namespace
}  // namespace swarmcap
