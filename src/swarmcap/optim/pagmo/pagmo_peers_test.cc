// Tests of the pagmo2 peers ("pagmo-pso", "pagmo-cmaes"); built only with
// -DSWARMCAP_WITH_PAGMO=ON.
#include "swarmcap/optim/pagmo/pagmo_peers.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include "swarmcap/optim/optimizer.h"
#include "swarmcap/optim/test_objectives.h"
#include "swarmcap/util/error.h"

namespace swarmcap {
namespace {

using optim_testing::FullSpace;
using optim_testing::FunctionObjective;
using optim_testing::Options;
using optim_testing::Rosenbrock;
using optim_testing::Sphere;

TEST(Pagmo, BuiltIn) {
  EXPECT_TRUE(HavePagmo());
  EXPECT_EQ(MakeOptimizer("pagmo-pso")->name(), "pagmo-pso");
  EXPECT_EQ(MakeOptimizer("pagmo-cmaes")->name(), "pagmo-cmaes");
}

class PagmoPeer : public ::testing::TestWithParam<std::string> {
 protected:
  std::unique_ptr<Optimizer> optimizer_ = MakeOptimizer(GetParam());
};

// The budget is spent exactly (pso: particles x iterations; cmaes: lambda
// divides these budgets), every entry of best_cost_per_iteration is a
// running minimum, and the last one is best_cost.
TEST_P(PagmoPeer, SpendsTheBudget) {
  for (auto [n, m, dims] : {std::tuple{80, 10, 6}, std::tuple{40, 5, 3}, std::tuple{430, 10, 45}}) {
    FunctionObjective f(Rosenbrock);
    const OptimizerSummary s =
        optimizer_->Minimize(f, FullSpace(Eigen::VectorXd::Zero(dims), 0.1), Options(n, m, 3));
    EXPECT_EQ(f.count(), long{n} * m) << n << "x" << m;
    EXPECT_EQ(s.evaluations, long{n} * m);
    ASSERT_GE(s.best_cost_per_iteration.size(), 2u);
    for (size_t i = 1; i < s.best_cost_per_iteration.size(); ++i) {
      EXPECT_LE(s.best_cost_per_iteration[i], s.best_cost_per_iteration[i - 1]);
    }
    EXPECT_EQ(s.best_cost_per_iteration.back(), s.best_cost);
    EXPECT_DOUBLE_EQ(s.best_cost, Rosenbrock(s.best));
    EXPECT_EQ(f.max_thread(), 0);  // pagmo evaluates on the calling thread
  }
  if (GetParam() == "pagmo-pso") {
    FunctionObjective f(Rosenbrock);
    const OptimizerSummary s =
        optimizer_->Minimize(f, FullSpace(Eigen::VectorXd::Zero(3), 0.1), Options(80, 10, 3));
    EXPECT_EQ(s.best_cost_per_iteration.size(), 10u);  // one per generation, as apso
  }
}

// A sphere 3 sigma off in every dimension (0.03 per coordinate): within
// 800 evaluations CMA-ES converges (measured worst coordinate of these four
// runs: 2.5e-6), pagmo's pso (lbest ring, contracting slowly) gets within
// one sigma (measured worst: 6.6e-3).
TEST_P(PagmoPeer, FindsAShiftedSphere) {
  const double tolerance = GetParam() == "pagmo-cmaes" ? 1e-4 : 1e-2;
  for (int dims : {4, 6}) {
    const Eigen::VectorXd opt = Eigen::VectorXd::LinSpaced(dims, -0.3, 0.4);
    const Eigen::VectorXd center = opt + Eigen::VectorXd::Constant(dims, 0.03);
    FunctionObjective f([&](const Eigen::VectorXd& x) { return Sphere(x, opt); });
    for (uint64_t seed : {1u, 2u}) {
      const OptimizerSummary s = optimizer_->Minimize(f, FullSpace(center, 0.01), Options(80, 10, seed));
      EXPECT_LT((s.best - opt).cwiseAbs().maxCoeff(), tolerance) << dims << " dims, seed " << seed;
    }
  }
}

// The start is apso's iteration 0: with a box wide enough that no draw is
// moved, the best of the start population equals apso's (same seed, same
// particles; cmaes told to use the same population).
TEST(PagmoPeer, StartsWhereApsoStarts) {
  const Eigen::VectorXd opt = Eigen::VectorXd::LinSpaced(5, -0.2, 0.2);
  const Eigen::VectorXd center = Eigen::VectorXd::Zero(5);
  auto f = [&](const Eigen::VectorXd& x) { return Sphere(x, opt); };
  for (bool include_center : {true, false}) {
    OptimizerOptions o = Options(40, 3, 9);
    o.include_center = include_center;
    FunctionObjective a(f);
    const OptimizerSummary apso = MakeOptimizer("apso")->Minimize(a, FullSpace(center, 0.1), o);
    PagmoPeerParams wide;
    wide.box_sigmas = 50.0;
    FunctionObjective b(f);
    const OptimizerSummary pso = PagmoPsoOptimizer(wide).Minimize(b, FullSpace(center, 0.1), o);
    PagmoCmaesParams cp;
    cp.peer = wide;
    cp.population = 40;
    FunctionObjective c(f);
    const OptimizerSummary cmaes = PagmoCmaesOptimizer(cp).Minimize(c, FullSpace(center, 0.1), o);
    EXPECT_DOUBLE_EQ(pso.best_cost_per_iteration[0], apso.best_cost_per_iteration[0]) << include_center;
    EXPECT_DOUBLE_EQ(cmaes.best_cost_per_iteration[0], apso.best_cost_per_iteration[0]) << include_center;
  }
}

// With include_center the result is never worse than the center.
TEST_P(PagmoPeer, NeverWorseThanCenter) {
  auto rugged = [](const Eigen::VectorXd& x) {
    return x.squaredNorm() + 0.5 * (1.0 - std::cos(40.0 * x.sum()));
  };
  const Eigen::VectorXd center = Eigen::VectorXd::Constant(5, 0.01);
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    FunctionObjective f(rugged);
    const OptimizerSummary s = optimizer_->Minimize(f, FullSpace(center, 0.5), Options(10, 3, seed));
    EXPECT_LE(s.best_cost, rugged(center)) << seed;
  }
}

// Only the searched parameters move; one with sigma 0 and one with an
// empty box (lower = upper) stay at the (clamped) center; nothing is
// evaluated outside the limits or outside box_sigmas sds of the center.
TEST_P(PagmoPeer, LimitsBoxAndFixedParameters) {
  Eigen::VectorXd center(8);
  for (int i = 0; i < 8; ++i) center[i] = 0.1 * i - 0.3;
  const Eigen::VectorXd opt = center + Eigen::VectorXd::Constant(8, 1.0);  // far away
  SearchSpace space;
  space.center = center;
  space.params = {1, 2, 4, 6};
  space.sigma = (Eigen::VectorXd(4) << 0.05, 0.05, 0.0, 0.05).finished();
  space.lower = (Eigen::VectorXd(4) << -1.0, center[2] - 0.01, -1.0, 0.25).finished();
  space.upper = (Eigen::VectorXd(4) << 1.0, 1.0, 1.0, 0.25).finished();
  std::atomic<bool> bad{false};
  FunctionObjective f([&](const Eigen::VectorXd& x) {
    for (int i : {0, 3, 5, 7}) bad = bad || x[i] != center[i];
    bad = bad || x[4] != center[4] || x[6] != 0.25;                        // sigma 0; empty box
    bad = bad || std::abs(x[1] - center[1]) > 4.0 * 0.05 + 1e-12;          // the box
    bad = bad || x[2] < center[2] - 0.01 || x[2] > center[2] + 0.2 + 1e-12;  // limit and box
    return Sphere(x, opt);
  });
  const OptimizerSummary s = optimizer_->Minimize(f, space, Options(20, 10, 4));
  EXPECT_FALSE(bad.load());
  EXPECT_NEAR(s.best[1], center[1] + 0.2, 1e-3);  // pushed onto the box's edge
  EXPECT_NEAR(s.best[2], center[2] + 0.2, 1e-3);
  EXPECT_EQ(s.best[6], 0.25);

  // Nothing can move: the clamped center, evaluated once.
  SearchSpace fixed = space;
  fixed.params = {4, 6};
  fixed.sigma = (Eigen::VectorXd(2) << 0.0, 0.05).finished();
  fixed.lower = (Eigen::VectorXd(2) << -1.0, 0.25).finished();
  fixed.upper = (Eigen::VectorXd(2) << 1.0, 0.25).finished();
  FunctionObjective g([&](const Eigen::VectorXd& x) { return Sphere(x, opt); });
  const OptimizerSummary t = optimizer_->Minimize(g, fixed, Options(20, 10, 4));
  EXPECT_EQ(g.count(), 1);
  EXPECT_EQ(t.evaluations, 1);
  EXPECT_EQ(t.best[6], 0.25);
  EXPECT_EQ(t.best[4], center[4]);
}

TEST_P(PagmoPeer, DeterministicBySeed) {
  const Eigen::VectorXd center = Eigen::VectorXd::Constant(7, 0.2);
  auto run = [&](uint64_t seed, int threads) {
    FunctionObjective f(Rosenbrock);
    return optimizer_->Minimize(f, FullSpace(center, 0.1), Options(37, 9, seed, threads));
  };
  const OptimizerSummary one = run(42, 1);
  const OptimizerSummary again = run(42, 2);
  EXPECT_EQ(again.best, one.best);
  EXPECT_EQ(again.best_cost_per_iteration, one.best_cost_per_iteration);
  EXPECT_NE(run(43, 1).best, one.best);
}

TEST_P(PagmoPeer, NanCostsAndExceptions) {
  optim_testing::ExpectNanCostsLoseAndExceptionsPropagate(*optimizer_, 1);
}

INSTANTIATE_TEST_SUITE_P(Peers, PagmoPeer, ::testing::Values("pagmo-pso", "pagmo-cmaes"),
                         [](const auto& param_info) {
                           std::string n = param_info.param;
                           std::replace(n.begin(), n.end(), '-', '_');
                           return n;
                         });

TEST(PagmoCmaes, PopulationSize) {
  // Hansen's 4 + floor(3 ln n), at least 5, raised to divide the budget.
  EXPECT_EQ(PagmoCmaesOptimizer::PopulationSize(0, 1, 800), 5);
  EXPECT_EQ(PagmoCmaesOptimizer::PopulationSize(0, 6, 800), 10);    // 9 does not divide 800
  EXPECT_EQ(PagmoCmaesOptimizer::PopulationSize(0, 45, 4300), 20);  // 15 .. 19 do not divide 4300
  EXPECT_EQ(PagmoCmaesOptimizer::PopulationSize(0, 45, 4301), 17);  // 4301 = 11 x 17 x 23
  EXPECT_EQ(PagmoCmaesOptimizer::PopulationSize(0, 45, 4297), 15);  // a prime: none does
  EXPECT_EQ(PagmoCmaesOptimizer::PopulationSize(12, 45, 4300), 12);
}

// A budget that fits no generation is spent on the start population alone;
// one that lambda does not divide leaves the remainder unspent.
TEST(PagmoCmaes, SmallAndIndivisibleBudgets) {
  FunctionObjective f(Rosenbrock);
  const OptimizerSummary s =
      MakeOptimizer("pagmo-cmaes")->Minimize(f, FullSpace(Eigen::VectorXd::Zero(3), 0.1), Options(3, 2, 1));
  EXPECT_EQ(s.evaluations, 6);
  EXPECT_EQ(f.count(), 6);
  FunctionObjective g(Rosenbrock);
  const OptimizerSummary t = MakeOptimizer("pagmo-cmaes")
                                 ->Minimize(g, FullSpace(Eigen::VectorXd::Zero(45), 0.1), Options(4297, 1, 1));
  EXPECT_EQ(t.evaluations, 4297 / 15 * 15);
}

TEST(PagmoParams, IsValid) {
  std::string error;
  PagmoPeerParams p;
  EXPECT_TRUE(p.IsValid(&error));
  p.box_sigmas = 0.0;
  EXPECT_FALSE(p.IsValid(&error));
  EXPECT_THROW(PagmoPsoOptimizer{p}, UsageError);
  PagmoCmaesParams c;
  c.population = 4;
  EXPECT_FALSE(c.IsValid(&error));
  EXPECT_NE(error.find("population"), std::string::npos);
  EXPECT_THROW(PagmoCmaesOptimizer{c}, UsageError);
}

}  // namespace
}  // namespace swarmcap
