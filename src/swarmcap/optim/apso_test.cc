// Tests of the swarm rules themselves (optimizer_suite_test.cc has the
// behaviour every optimizer shares).
#include "swarmcap/optim/apso.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

namespace swarmcap {
namespace {

// The ziggurat's distribution: the empirical CDF against Phi at a grid of
// points (Kolmogorov-Smirnov style; 400k draws give a sd of the CDF below
// 8e-4), the moments, and the mass beyond the base strip (|x| > r = 3.654,
// where the tail sampler takes over) and beyond 3.
TEST(ZigguratNormal, IsStandardNormal) {
  Rng rng(DeriveSeed(5, {1}));
  const int n = 400000;
  std::vector<double> z(n);
  double s1 = 0, s2 = 0, s4 = 0;
  int beyond_r = 0, beyond_3 = 0;
  for (double& v : z) {
    v = ZigguratNormal(rng);
    s1 += v;
    s2 += v * v;
    s4 += v * v * v * v;
    beyond_r += std::abs(v) > 3.6541528853610088;
    beyond_3 += std::abs(v) > 3.0;
  }
  EXPECT_NEAR(s1 / n, 0.0, 0.005);
  EXPECT_NEAR(s2 / n, 1.0, 0.01);
  EXPECT_NEAR(s4 / n, 3.0, 0.05);
  // Expected counts 103.3 (sd 10) and 1079.8 (sd 33): 5 sd.
  EXPECT_NEAR(beyond_r, n * std::erfc(3.6541528853610088 / std::sqrt(2.0)), 50);
  EXPECT_NEAR(beyond_3, n * std::erfc(3.0 / std::sqrt(2.0)), 165);
  std::sort(z.begin(), z.end());
  for (double t = -3.0; t <= 3.0; t += 0.25) {
    const double empirical =
        static_cast<double>(std::upper_bound(z.begin(), z.end(), t) - z.begin()) / n;
    EXPECT_NEAR(empirical, 0.5 * std::erfc(-t / std::sqrt(2.0)), 4e-3) << t;
  }
  // Deterministic for a given stream.
  Rng a(7), b(7);
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(ZigguratNormal(a), ZigguratNormal(b));
}

// Records every evaluated x[0] (single thread: in particle order per
// iteration) and returns a constant, so no personal best ever improves and
// the global best stays particle 0 (the center).
class Recorder : public Objective {
 public:
  double Evaluate(const Eigen::VectorXd& x, int) override {
    xs.push_back(x[0]);
    return 1.0;
  }
  std::vector<double> xs;
};

SearchSpace OneDim(double center, double sigma) {
  SearchSpace s;
  s.center = Eigen::VectorXd::Constant(1, center);
  s.params = {0};
  s.sigma = Eigen::VectorXd::Constant(1, sigma);
  return s;
}

// Mean and variance of (x - c) / sigma over the particles of iteration `it`,
// particle 0 (the center) left out.
void Moments(const std::vector<double>& xs, int n, int it, double c, double sigma, double* mean,
             double* var) {
  double s = 0, s2 = 0;
  for (int i = 1; i < n; ++i) {
    const double z = (xs[it * n + i] - c) / sigma;
    s += z;
    s2 += z * z;
  }
  *mean = s / (n - 1);
  *var = s2 / (n - 1) - *mean * *mean;
}

constexpr int kN = 20001;

// Iteration 0 samples N(c, sigma^2). Iteration 1 (of M = 2), with p_i = x_i
// and g = c: x1 - c = (1 - phi2)(x0 - c) + r, r ~ N(0, a_1 sigma^2),
// a_1 = 1 - 0.8 / 2 = 0.6, so Var = sigma^2 (E(1 - phi2)^2 + a_1)
// = sigma^2 (1/3 + 0.6). Without annealing it would be 4/3, without the
// noise 1/3, with a_0 by an off-by-one 4/3.
TEST(AnnealedPso, StartAndFirstMoveHaveThePapersSpread) {
  Recorder f;
  OptimizerOptions o;
  o.particles = kN;
  o.iterations = 2;
  o.seed = 9;
  const double c = 0.3, sigma = 0.1;
  AnnealedPsoOptimizer apso;
  apso.Minimize(f, OneDim(c, sigma), o);
  ASSERT_EQ(f.xs.size(), 2u * kN);
  EXPECT_EQ(f.xs[0], c);  // include_center
  double mean, var;
  Moments(f.xs, kN, 0, c, sigma, &mean, &var);
  EXPECT_NEAR(mean, 0.0, 0.03);
  EXPECT_NEAR(var, 1.0, 0.04);
  Moments(f.xs, kN, 1, c, sigma, &mean, &var);
  EXPECT_NEAR(mean, 0.0, 0.03);
  EXPECT_NEAR(var, 1.0 / 3.0 + 0.6, 0.04);
}

// A one-particle swarm started at the center, with a constant cost: p = g =
// center = 0 for ever, so x_n = (1 - phi1 - phi2) x_{n-1} + r_n with
// E(1 - phi1 - phi2)^2 = 1/6 and Var r_n = a_n sigma^2:
// Var x_n = Var x_{n-1} / 6 + a_n, a_n = 1 - drop n / M (M = 5). Checked at
// every iteration for the paper's drop 0.8 and for no annealing (drop 0).
TEST(AnnealedPso, NoiseAnnealsWithIterations) {
  for (double drop : {0.8, 0.0}) {
    const int runs = 4000, m = 5;
    std::vector<double> s2(m, 0.0);
    for (int run = 0; run < runs; ++run) {
      Recorder f;
      OptimizerOptions o;
      o.particles = 1;
      o.iterations = m;
      o.seed = 1000 + run;
      AnnealedPsoOptimizer apso(AnnealedPsoParams{drop});
      apso.Minimize(f, OneDim(0.0, 1.0), o);
      ASSERT_EQ(f.xs.size(), static_cast<size_t>(m));
      EXPECT_EQ(f.xs[0], 0.0);
      for (int n = 1; n < m; ++n) s2[n] += f.xs[n] * f.xs[n];
    }
    double expected = 0.0;
    for (int n = 1; n < m; ++n) {
      expected = expected / 6.0 + (1.0 - drop * n / m);
      // 4000 samples: the relative sd of a variance estimate is ~ sqrt(2 / 4000) = 2.2 %.
      EXPECT_NEAR(s2[n] / runs, expected, 0.08 * expected) << "drop " << drop << " n " << n;
    }
  }
}

// Classic PSO from zero velocity: x1 - c = (1 - c2 u2)(x0 - c), so
// Var = sigma^2 E(1 - c2 u)^2 = sigma^2 (1 - c2 + c2^2 / 3) (0.250 for 1.49618).
TEST(ClassicPso, FirstMoveFromZeroVelocity) {
  Recorder f;
  OptimizerOptions o;
  o.particles = kN;
  o.iterations = 2;
  o.seed = 4;
  ClassicPsoOptimizer pso;
  pso.Minimize(f, OneDim(-1.0, 0.5), o);
  double mean, var;
  Moments(f.xs, kN, 1, -1.0, 0.5, &mean, &var);
  const double c2 = ClassicPsoParams{}.social;
  EXPECT_NEAR(mean, 0.0, 0.02);
  EXPECT_NEAR(var, 1.0 - c2 + c2 * c2 / 3.0, 0.015);
}

// Particles are seeded the same way by both rules: same starting swarm.
TEST(ClassicPso, SameStartAsAnnealed) {
  Recorder a, b;
  OptimizerOptions o;
  o.particles = 50;
  o.iterations = 1;
  AnnealedPsoOptimizer().Minimize(a, OneDim(0.0, 1.0), o);
  ClassicPsoOptimizer().Minimize(b, OneDim(0.0, 1.0), o);
  EXPECT_EQ(a.xs, b.xs);
}

}  // namespace
}  // namespace swarmcap
