// One suite run against every Optimizer that MakeOptimizer() knows.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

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

class OptimizerSuite : public ::testing::TestWithParam<std::string> {
 protected:
  std::unique_ptr<Optimizer> optimizer_ = MakeOptimizer(GetParam());
};

TEST_P(OptimizerSuite, NameRoundTrips) { EXPECT_EQ(optimizer_->name(), GetParam()); }

// The sphere from 5 sigma away in every dimension, "within 1e-2" read as
// every coordinate within 1e-2 of the optimum (from 5e-2 at the start).
// The annealed rule keeps a noise floor of sqrt(0.2) sigma and measured
// precisions of 0.3 .. 0.7 sigma per coordinate (80 x 20, 20 seeds, 6 and
// 9 dims), so 1e-2 needs sigma = 0.01; 80 x 20 evaluations reach it.
TEST_P(OptimizerSuite, SphereFromOffsetStart) {
  for (int dims : {6, 9}) {
    const Eigen::VectorXd opt = Eigen::VectorXd::LinSpaced(dims, -0.3, 0.4);
    const Eigen::VectorXd center = opt + Eigen::VectorXd::Constant(dims, 0.05);
    FunctionObjective f([&](const Eigen::VectorXd& x) { return Sphere(x, opt); });
    for (uint64_t seed : {1u, 2u, 3u}) {
      const OptimizerSummary s = optimizer_->Minimize(f, FullSpace(center, 0.01), Options(80, 20, seed));
      EXPECT_LT((s.best - opt).cwiseAbs().maxCoeff(), 1e-2) << dims << " dims, seed " << seed;
      EXPECT_DOUBLE_EQ(s.best_cost, Sphere(s.best, opt));
    }
  }
}

// Rosenbrock's curved valley, from 0.7 in every dimension (costs 4.5, 9,
// 13.5 for 2, 3, 4 dims; off the valley floor for 3 and 4). At the optimum
// (ones) the Hessian's eigenvalues span 0.40 .. 1002 (2 dims) to
// 0.49 .. 1568 (4 dims): along the valley a cost f allows a distance of
// sqrt(2 f / lambda_min), and both swarms only crawl along it (gbest PSO
// stagnates there: an independent re-implementation of the classic rule
// gives the same median costs). The tolerances are on the cost, growing
// with the dimension, and the position bound follows from it:
//   2 dims: cost < 1e-4, |dx| < 0.022    (measured worst of 20 seeds: 2e-6)
//   3 dims: cost < 5e-3, |dx| < 0.145    (measured worst: 2e-3)
//   4 dims: cost < 5e-2, |dx| < 0.45     (measured worst: 3.7e-2; the local
//                                          minimum near x0 = -0.78 costs 3.7)
TEST_P(OptimizerSuite, RosenbrockTwoToFourDims) {
  const double lambda_min[] = {0.0, 0.0, 0.3994, 0.4752, 0.4930};
  const double cost_tol[] = {0.0, 0.0, 1e-4, 5e-3, 5e-2};
  for (int dims : {2, 3, 4}) {
    const Eigen::VectorXd ones = Eigen::VectorXd::Ones(dims);
    const Eigen::VectorXd center = Eigen::VectorXd::Constant(dims, 0.7);
    FunctionObjective f(Rosenbrock);
    const OptimizerSummary s = optimizer_->Minimize(f, FullSpace(center, 0.02), Options(50, 400, 5));
    EXPECT_LT(s.best_cost, cost_tol[dims]) << dims << " dims";
    EXPECT_LT((s.best - ones).norm(), std::sqrt(2.0 * cost_tol[dims] / lambda_min[dims])) << dims << " dims";
  }
}

// A 12-dim problem where only 4 parameters are searched: the others must
// stay bit-for-bit at the center although the optimum is elsewhere there.
TEST_P(OptimizerSuite, SubsetSearchLeavesOtherParamsAtCenter) {
  Eigen::VectorXd center(12);
  for (int i = 0; i < 12; ++i) center[i] = 0.1 * i - 0.37;
  const Eigen::VectorXd opt = center + Eigen::VectorXd::Constant(12, 0.05);
  SearchSpace space;
  space.center = center;
  space.params = {2, 5, 7, 9};
  space.sigma = Eigen::VectorXd::Constant(4, 0.01);
  std::atomic<bool> moved_other{false};
  FunctionObjective f([&](const Eigen::VectorXd& x) {
    for (int i = 0; i < 12; ++i) {
      if (std::find(space.params.begin(), space.params.end(), i) == space.params.end() &&
          x[i] != center[i]) {
        moved_other = true;
      }
    }
    return Sphere(x, opt);
  });
  const OptimizerSummary s = optimizer_->Minimize(f, space, Options(40, 15, 3, 2));
  EXPECT_FALSE(moved_other.load());
  ASSERT_EQ(s.best.size(), 12);
  for (int i = 0; i < 12; ++i) {
    if (std::find(space.params.begin(), space.params.end(), i) == space.params.end()) {
      EXPECT_EQ(s.best[i], center[i]) << i;
    } else {
      EXPECT_NEAR(s.best[i], opt[i], 1e-2) << i;
    }
  }
}

// The optimum lies outside the box in two dimensions: every evaluated point
// is inside, and the best sits on the bound there.
TEST_P(OptimizerSuite, BoundsRespected) {
  const Eigen::VectorXd opt = (Eigen::VectorXd(3) << 0.5, -0.5, 0.05).finished();
  SearchSpace space = FullSpace(Eigen::VectorXd::Zero(3), 0.2);
  space.lower = Eigen::VectorXd::Constant(3, -0.1);
  space.upper = (Eigen::VectorXd(3) << 0.2, 0.1, 0.1).finished();
  std::atomic<bool> outside{false};
  FunctionObjective f([&](const Eigen::VectorXd& x) {
    if ((x.array() < space.lower.array()).any() || (x.array() > space.upper.array()).any()) outside = true;
    return Sphere(x, opt);
  });
  const OptimizerSummary s = optimizer_->Minimize(f, space, Options(40, 20, 11));
  EXPECT_FALSE(outside.load());
  EXPECT_NEAR(s.best[0], 0.2, 1e-3);
  EXPECT_NEAR(s.best[1], -0.1, 1e-3);
  EXPECT_NEAR(s.best[2], 0.05, 1e-2);

  // Only one side bounded.
  SearchSpace half = FullSpace(Eigen::VectorXd::Zero(3), 0.2);
  half.upper = Eigen::VectorXd::Constant(3, 0.0);
  FunctionObjective g([&](const Eigen::VectorXd& x) {
    if ((x.array() > 0.0).any()) outside = true;
    return Sphere(x, opt);
  });
  const OptimizerSummary h = optimizer_->Minimize(g, half, Options(40, 20, 11));
  EXPECT_FALSE(outside.load());
  EXPECT_NEAR(h.best[0], 0.0, 1e-3);
  EXPECT_NEAR(h.best[1], -0.5, 2e-2);
}

// Bit-identical results for 1, 2 and 3 threads, and different for another seed.
TEST_P(OptimizerSuite, DeterministicAcrossThreadCounts) {
  const Eigen::VectorXd center = Eigen::VectorXd::Constant(7, 0.2);
  auto run = [&](int threads, uint64_t seed, int* max_thread) {
    FunctionObjective f(Rosenbrock);
    OptimizerSummary s = optimizer_->Minimize(f, FullSpace(center, 0.1), Options(37, 9, seed, threads));
    if (max_thread) *max_thread = f.max_thread();
    return s;
  };
  int max_thread = -1;
  const OptimizerSummary one = run(1, 42, &max_thread);
  EXPECT_EQ(max_thread, 0);
  for (int threads : {2, 3}) {
    const OptimizerSummary many = run(threads, 42, &max_thread);
    EXPECT_LT(max_thread, threads);
    EXPECT_EQ(many.best, one.best) << threads << " threads";
    EXPECT_EQ(many.best_cost, one.best_cost) << threads << " threads";
    EXPECT_EQ(many.best_cost_per_iteration, one.best_cost_per_iteration) << threads << " threads";
  }
  EXPECT_NE(run(1, 43, nullptr).best, one.best);
}

TEST_P(OptimizerSuite, EvaluationCountIsParticlesTimesIterations) {
  // (particles, iterations, threads); 2 threads with fewer particles than threads.
  for (auto [n, m, t] : {std::tuple{80, 10, 1}, std::tuple{30, 10, 1}, std::tuple{1, 1, 1},
                         std::tuple{7, 3, 3}, std::tuple{1, 2, 2}}) {
    FunctionObjective f(Rosenbrock);
    const OptimizerSummary s =
        optimizer_->Minimize(f, FullSpace(Eigen::VectorXd::Zero(3), 0.1), Options(n, m, 1, t));
    EXPECT_EQ(f.count(), long{n} * m);
    EXPECT_EQ(s.evaluations, long{n} * m);
    ASSERT_EQ(s.best_cost_per_iteration.size(), static_cast<size_t>(m));
    for (int i = 1; i < m; ++i) EXPECT_LE(s.best_cost_per_iteration[i], s.best_cost_per_iteration[i - 1]);
    EXPECT_EQ(s.best_cost_per_iteration.back(), s.best_cost);
  }
}

// With include_center the result is never worse than the center, even on a
// rugged function where the swarm mostly finds worse points; when the center
// is the optimum it is returned exactly.
TEST_P(OptimizerSuite, NeverWorseThanCenterWithIncludeCenter) {
  auto rugged = [](const Eigen::VectorXd& x) {
    return x.squaredNorm() + 0.5 * (1.0 - std::cos(40.0 * x.sum()));
  };
  const Eigen::VectorXd center = Eigen::VectorXd::Constant(5, 0.01);
  for (uint64_t seed = 1; seed <= 10; ++seed) {
    FunctionObjective f(rugged);
    const OptimizerSummary s = optimizer_->Minimize(f, FullSpace(center, 0.5), Options(5, 2, seed));
    EXPECT_LE(s.best_cost, rugged(center)) << seed;
  }
  FunctionObjective at_opt([](const Eigen::VectorXd& x) { return x.squaredNorm(); });
  OptimizerOptions o = Options(20, 5);
  const OptimizerSummary s = optimizer_->Minimize(at_opt, FullSpace(Eigen::VectorXd::Zero(4), 0.1), o);
  EXPECT_EQ(s.best, Eigen::VectorXd::Zero(4));
  EXPECT_EQ(s.best_cost, 0.0);
  o.include_center = false;
  const OptimizerSummary t = optimizer_->Minimize(at_opt, FullSpace(Eigen::VectorXd::Zero(4), 0.1), o);
  EXPECT_GT(t.best_cost, 0.0);  // no particle lands exactly on the center by chance
}

// NaN costs never win; an objective that throws makes Minimize() throw.
TEST_P(OptimizerSuite, NanCostsAndExceptions) {
  optim_testing::ExpectNanCostsLoseAndExceptionsPropagate(*optimizer_, 2);
}

INSTANTIATE_TEST_SUITE_P(AllOptimizers, OptimizerSuite, ::testing::Values("apso", "pso"),
                         [](const auto& param_info) { return param_info.param; });

TEST(MakeOptimizer, UnknownNameIsUsageError) {
  EXPECT_THROW(MakeOptimizer("cmaes"), UsageError);
  EXPECT_THROW(MakeOptimizer(""), UsageError);
}

// Without pagmo2 the peers' names are known but say how to get them.
TEST(MakeOptimizer, PagmoNamesWithoutPagmo) {
  if (HavePagmo()) GTEST_SKIP() << "built with pagmo2 (optim/pagmo/pagmo_peers_test.cc covers it)";
  for (const char* name : {"pagmo-pso", "pagmo-cmaes"}) {
    try {
      MakeOptimizer(name);
      ADD_FAILURE() << name << " made without pagmo2";
    } catch (const UsageError& e) {
      EXPECT_NE(std::string(e.what()).find("SWARMCAP_WITH_PAGMO"), std::string::npos) << e.what();
    }
  }
}

TEST(OptimizerOptions, IsValid) {
  std::string error;
  EXPECT_TRUE(OptimizerOptions{}.IsValid(&error));
  OptimizerOptions o;
  o.particles = 0;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("particles"), std::string::npos);
  o = OptimizerOptions{};
  o.iterations = 0;
  EXPECT_FALSE(o.IsValid(nullptr));
  o = OptimizerOptions{};
  o.threads = 0;
  EXPECT_FALSE(o.IsValid(nullptr));
}

TEST(SearchSpace, IsValid) {
  std::string error;
  SearchSpace s = FullSpace(Eigen::VectorXd::Zero(3), 0.1);
  EXPECT_TRUE(s.IsValid(&error)) << error;
  SearchSpace bad = s;
  bad.sigma.resize(2);
  EXPECT_FALSE(bad.IsValid(&error));
  bad = s;
  bad.params = {0, 0, 1};
  EXPECT_FALSE(bad.IsValid(&error));
  EXPECT_NE(error.find("twice"), std::string::npos);
  bad = s;
  bad.params = {0, 1, 3};
  EXPECT_FALSE(bad.IsValid(&error));
  bad = s;
  bad.sigma[1] = -1.0;
  EXPECT_FALSE(bad.IsValid(&error));
  bad = s;
  bad.lower = Eigen::VectorXd::Constant(3, 1.0);
  bad.upper = Eigen::VectorXd::Constant(3, 0.0);
  EXPECT_FALSE(bad.IsValid(&error));
  bad = s;
  bad.upper = Eigen::VectorXd::Constant(2, 0.0);
  EXPECT_FALSE(bad.IsValid(&error));
  bad = s;
  bad.center[0] = std::nan("");
  EXPECT_FALSE(bad.IsValid(&error));
}

}  // namespace
}  // namespace swarmcap
