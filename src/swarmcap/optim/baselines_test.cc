// Tests of the filter baselines ("pf", "apf", "pa") and of their building
// blocks in optim/annealing.h.
#include "swarmcap/optim/baselines.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include "swarmcap/optim/annealing.h"
#include "swarmcap/optim/optimizer.h"
#include "swarmcap/optim/test_objectives.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/random.h"

namespace swarmcap {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

// ---------------------------------------------------------------- annealing.h

// Two cost levels, n1 at 0 and n2 at 1: with q = exp(-beta),
// alpha = (n1 + n2 q)^2 / (N (n1 + n2 q^2)). For n1 = 2, n2 = 8, alpha = 0.5
// gives 12 q^2 + 16 q - 3 = 0, q = 1/6: beta = ln 6.
TEST(Annealing, BisectionHitsHalfOnTwoLevels) {
  std::vector<double> costs = {0.0, 0.0, 1, 1, 1, 1, 1, 1, 1, 1};
  EXPECT_NEAR(SurvivalRate(costs, std::log(6.0)), 0.5, 1e-15);
  const AnnealingExponent a = FindAnnealingExponent(costs, 0.5, 1e-9);
  EXPECT_NEAR(a.beta, std::log(6.0), 1e-7);
  EXPECT_NEAR(a.survival, 0.5, 1e-9);
  EXPECT_GT(a.steps, 0);
  // Shifted and scaled costs: the same weights, beta scales inversely.
  for (double& c : costs) c = 1000.0 * c + 1e6;
  const AnnealingExponent b = FindAnnealingExponent(costs, 0.5, 1e-9);
  EXPECT_NEAR(b.beta * 1000.0, std::log(6.0), 1e-7);
  // Another target: q for alpha = 0.3 solves (2 + 8q)^2 = 3 (2 + 8 q^2).
  const AnnealingExponent c = FindAnnealingExponent(costs, 0.3, 1e-10);
  const double q = std::exp(-c.beta * 1000.0);
  EXPECT_NEAR((2 + 8 * q) * (2 + 8 * q), 3.0 * (2 + 8 * q * q), 1e-7);
}

// A spread of 700 costs (a sum-of-squares like a likelihood's), with some
// infinite and NaN ones: the target is met and alpha falls with beta.
TEST(Annealing, BisectionHitsTargetOnManyCosts) {
  Rng rng(3);
  std::vector<double> costs(700);
  for (double& c : costs) {
    const double u = rng.Normal(), v = rng.Normal(), w = rng.Normal();
    c = 2.0 + 0.01 * (u * u + v * v + w * w);
  }
  costs[5] = kInf;
  costs[9] = kNan;
  for (double target : {0.5, 0.2, 0.8}) {
    const AnnealingExponent a = FindAnnealingExponent(costs, target);
    EXPECT_NEAR(a.survival, target, 1e-6) << target;
    EXPECT_NEAR(SurvivalRate(costs, a.beta), a.survival, 1e-15);
  }
  double previous = 1.0;
  for (double beta = 0.0; beta < 1e4; beta = beta * 1.5 + 1.0) {
    const double s = SurvivalRate(costs, beta);
    EXPECT_LE(s, previous + 1e-15) << beta;
    previous = s;
  }
  EXPECT_NEAR(SurvivalRate(costs, 0.0), 698.0 / 700.0, 1e-15);  // the infinite ones have weight 0
}

TEST(Annealing, BisectionBoundaries) {
  // Equal costs: no beta changes the weights.
  AnnealingExponent a = FindAnnealingExponent({3.0, 3.0, 3.0, 3.0});
  EXPECT_EQ(a.beta, 0.0);
  EXPECT_EQ(a.survival, 1.0);
  // More than half infinite: even beta = 0 keeps only 4 / 10.
  a = FindAnnealingExponent({1, 2, 3, 4, kInf, kInf, kNan, kInf, kInf, kInf});
  EXPECT_EQ(a.beta, 0.0);
  EXPECT_NEAR(a.survival, 0.4, 1e-15);
  // Six of ten share the minimum: alpha never falls below 0.6; the weights
  // end up uniform over the minima.
  const std::vector<double> tied = {0, 0, 0, 0, 0, 0, 1, 2, 3, 4};
  a = FindAnnealingExponent(tied);
  EXPECT_GT(a.beta, 100.0);
  EXPECT_NEAR(a.survival, 0.6, 1e-12);
  std::vector<double> w;
  CostWeights(tied, a.beta, &w);
  for (int i = 0; i < 10; ++i) EXPECT_NEAR(w[i], i < 6 ? 1.0 / 6.0 : 0.0, 1e-12) << i;
  // Nothing finite: uniform, beta 0.
  a = FindAnnealingExponent({kInf, kNan});
  EXPECT_EQ(a.beta, 0.0);
  EXPECT_EQ(a.survival, 1.0);
}

TEST(Annealing, CostWeights) {
  std::vector<double> w;
  // Large costs do not underflow; the weights are exp(-(c - c_min)) normalised.
  CostWeights({1e6, 1e6 + 1.0, kNan, kInf, 1e6 + 2.0}, 1.0, &w);
  const double z = 1.0 + std::exp(-1.0) + std::exp(-2.0);
  EXPECT_NEAR(w[0], 1.0 / z, 1e-15);
  EXPECT_NEAR(w[1], std::exp(-1.0) / z, 1e-15);
  EXPECT_EQ(w[2], 0.0);
  EXPECT_EQ(w[3], 0.0);
  EXPECT_NEAR(w[4], std::exp(-2.0) / z, 1e-15);
  CostWeights({5.0, 1.0, 3.0}, 0.0, &w);
  for (double v : w) EXPECT_DOUBLE_EQ(v, 1.0 / 3.0);
  CostWeights({kInf, kNan}, 2.0, &w);
  EXPECT_EQ(w, (std::vector<double>{0.5, 0.5}));
}

// Particle i is drawn floor or ceil of N w_i times, never when w_i = 0,
// and the indices are sorted.
TEST(Annealing, SystematicResample) {
  const std::vector<double> w = {0.0, 0.35, 0.05, 0.0, 0.1, 0.5, 0.0};
  std::vector<int> idx;
  for (double u : {0.0, 0.1, 0.5, 0.9999}) {
    SystematicResample(w, u, &idx);
    ASSERT_EQ(idx.size(), w.size());
    std::vector<int> count(w.size(), 0);
    for (size_t k = 0; k < idx.size(); ++k) {
      ++count[idx[k]];
      if (k > 0) {
        EXPECT_LE(idx[k - 1], idx[k]);
      }
    }
    for (size_t i = 0; i < w.size(); ++i) {
      const double expected = w.size() * w[i];
      EXPECT_GE(count[i], std::floor(expected - 1e-12)) << i << " u " << u;
      EXPECT_LE(count[i], std::ceil(expected + 1e-12)) << i << " u " << u;
      if (w[i] == 0.0) {
        EXPECT_EQ(count[i], 0) << i;
      }
    }
  }
  // The mass at the end: a zero weight after it is never picked.
  SystematicResample({0.0, 1.0, 0.0}, 0.9999999, &idx);
  EXPECT_EQ(idx, (std::vector<int>{1, 1, 1}));
}

// ---------------------------------------------------------------- the filters

using optim_testing::FullSpace;
using optim_testing::FunctionObjective;
using optim_testing::Options;
using optim_testing::Rosenbrock;
using optim_testing::Sphere;

class Baseline : public ::testing::TestWithParam<std::string> {
 protected:
  std::unique_ptr<Optimizer> Make() const { return MakeOptimizer(GetParam()); }
  bool stateful() const { return GetParam() != "pa"; }
};

TEST_P(Baseline, NameRoundTrips) { EXPECT_EQ(Make()->name(), GetParam()); }

// The summary: particles x iterations + 1 evaluations, best_cost is the
// output's own cost, one entry per layer, non-increasing.
TEST_P(Baseline, SummaryAndEvaluationCount) {
  for (auto [n, m, t] :
       {std::tuple{80, 10, 1}, std::tuple{7, 3, 3}, std::tuple{1, 1, 1}, std::tuple{1, 2, 2}}) {
    auto opt = Make();
    FunctionObjective f(Rosenbrock);
    const OptimizerSummary s =
        opt->Minimize(f, FullSpace(Eigen::VectorXd::Zero(3), 0.1), Options(n, m, 1, t));
    EXPECT_EQ(f.count(), long{n} * m + 1);
    EXPECT_EQ(s.evaluations, long{n} * m + 1);
    EXPECT_EQ(s.best_cost, Rosenbrock(s.best));
    ASSERT_EQ(s.best_cost_per_iteration.size(), GetParam() == "pf" ? 1u : static_cast<size_t>(m));
    for (size_t i = 1; i < s.best_cost_per_iteration.size(); ++i) {
      EXPECT_LE(s.best_cost_per_iteration[i], s.best_cost_per_iteration[i - 1]);
    }
  }
}

// The sphere from 1.5 sigma away in every one of 4 dimensions. The APF and
// PA get there in one call (700 x 5). The PF is a filter with one
// weighting a frame: it is run for 15 frames on the same objective (its
// set carries; the center stays at the start), with T = sigma^2 (a
// likelihood of sd sigma / sqrt(2)); its posterior then centres on the
// optimum. A filter's mean keeps some of the prior's pull: the largest
// coordinate errors measured (3 seeds) are 0.05 .. 0.10 sigma (pf),
// 0.12 .. 0.15 (apf), 0.18 (pa, the same for every seed: a bias, not
// noise); the tolerance is 0.3 sigma.
TEST_P(Baseline, SphereFromOffsetStart) {
  const double sigma = 0.05;
  const Eigen::VectorXd opt = (Eigen::VectorXd(4) << 0.1, -0.2, 0.3, 0.05).finished();
  const Eigen::VectorXd center = opt + Eigen::VectorXd::Constant(4, 1.5 * sigma);
  FunctionObjective f([&](const Eigen::VectorXd& x) { return Sphere(x, opt); });
  for (uint64_t seed : {1u, 2u, 3u}) {
    OptimizerSummary s;
    if (GetParam() == "pf") {
      ParticleFilterOptimizer pf(ParticleFilterParams{sigma * sigma});
      for (int frame = 0; frame < 15; ++frame) {
        s = pf.Minimize(f, FullSpace(center, sigma), Options(70, 10, DeriveSeed(seed, {uint64_t(frame)})));
      }
    } else {
      s = Make()->Minimize(f, FullSpace(center, sigma), Options(700, 5, seed));
    }
    EXPECT_LT((s.best - opt).cwiseAbs().maxCoeff(), 0.3 * sigma) << "seed " << seed;
    EXPECT_EQ(s.best_cost, Sphere(s.best, opt));
  }
}

// Rosenbrock from 0.7 in every dimension (cost 4.5 / 9 / 13.5), 2 sigma
// from the optimum (ones) with sigma = 0.15 (700 x 5, one call; the PF 15
// frames of 700 with T = 0.01 and sigma = 0.1). Looser: a cost tolerance
// of 0.1 / 0.3 / 0.6 for 2 / 3 / 4 dims. Worst of 5 seeds measured:
//   pf  0.0012 / 0.017 / 0.24
//   apf 0.054  / 0.14  / 0.39
//   pa  0.023  / 0.083 / 0.25
// (the filters' means sit in the curved valley, short of the optimum).
TEST_P(Baseline, RosenbrockTwoToFourDims) {
  const double cost_tol[] = {0.0, 0.0, 0.1, 0.3, 0.6};
  for (int dims : {2, 3, 4}) {
    const Eigen::VectorXd center = Eigen::VectorXd::Constant(dims, 0.7);
    for (uint64_t seed : {5u, 6u, 7u, 8u, 9u}) {
      FunctionObjective f(Rosenbrock);
      OptimizerSummary s;
      if (GetParam() == "pf") {
        ParticleFilterOptimizer pf(ParticleFilterParams{0.01});
        for (int frame = 0; frame < 15; ++frame) {
          s = pf.Minimize(f, FullSpace(center, 0.1), Options(70, 10, DeriveSeed(seed, {uint64_t(frame)})));
        }
      } else {
        s = Make()->Minimize(f, FullSpace(center, 0.15), Options(700, 5, seed));
      }
      EXPECT_LT(s.best_cost, cost_tol[dims]) << dims << " dims, seed " << seed;
    }
  }
}

// Bit-identical for 1, 2 and 3 threads over a sequence of calls (the
// stateful filters carry their set through it), different for another seed.
TEST_P(Baseline, DeterministicAcrossThreadCounts) {
  const Eigen::VectorXd center = Eigen::VectorXd::Constant(7, 0.2);
  auto run = [&](int threads, uint64_t seed) {
    auto opt = Make();
    FunctionObjective f(Rosenbrock);
    std::vector<OptimizerSummary> out;
    for (int frame = 0; frame < 3; ++frame) {
      out.push_back(opt->Minimize(f, FullSpace(center, 0.1),
                                  Options(37, 4, DeriveSeed(seed, {uint64_t(frame)}), threads)));
    }
    return out;
  };
  const auto one = run(1, 42);
  for (int threads : {2, 3}) {
    const auto many = run(threads, 42);
    for (int frame = 0; frame < 3; ++frame) {
      EXPECT_EQ(many[frame].best, one[frame].best) << threads << " threads, frame " << frame;
      EXPECT_EQ(many[frame].best_cost, one[frame].best_cost) << threads << " threads";
      EXPECT_EQ(many[frame].best_cost_per_iteration, one[frame].best_cost_per_iteration)
          << threads << " threads";
    }
  }
  EXPECT_NE(run(1, 43)[0].best, one[0].best);
}

// The optimum lies outside the box in two dimensions: every evaluated point
// is inside, the output (a mean of points inside) too, and it lies near the
// bound there (within a quarter of sigma = 0.05).
TEST_P(Baseline, BoundsRespected) {
  const Eigen::VectorXd opt = (Eigen::VectorXd(3) << 0.5, -0.5, 0.05).finished();
  SearchSpace space = FullSpace((Eigen::VectorXd(3) << 0.15, -0.05, 0.0).finished(), 0.05);
  space.lower = Eigen::VectorXd::Constant(3, -0.1);
  space.upper = (Eigen::VectorXd(3) << 0.2, 0.1, 0.1).finished();
  std::atomic<bool> outside{false};
  FunctionObjective f([&](const Eigen::VectorXd& x) {
    if ((x.array() < space.lower.array()).any() || (x.array() > space.upper.array()).any()) outside = true;
    return Sphere(x, opt) / 0.0025;  // T = 1 for the PF: a likelihood of sd 0.035
  });
  auto optimizer = Make();
  OptimizerSummary s;
  for (int frame = 0; frame < 5; ++frame) {
    s = optimizer->Minimize(f, space, Options(100, 5, DeriveSeed(11, {uint64_t(frame)}), 2));
    if (!stateful()) space.center = s.best;
  }
  EXPECT_FALSE(outside.load());
  EXPECT_TRUE((s.best.array() >= space.lower.array()).all() && (s.best.array() <= space.upper.array()).all());
  EXPECT_NEAR(s.best[0], 0.2, 0.0125);
  EXPECT_NEAR(s.best[1], -0.1, 0.0125);
  EXPECT_NEAR(s.best[2], 0.05, 0.0125);
}

// 12 parameters, 4 searched (one of them with sigma = 0): the others reach
// the objective bit-for-bit at the center, and so does the sigma = 0 one.
TEST_P(Baseline, SubsetSearchLeavesOtherParamsAtCenter) {
  Eigen::VectorXd center(12);
  for (int i = 0; i < 12; ++i) center[i] = 0.1 * i - 0.37;
  const Eigen::VectorXd opt = center + Eigen::VectorXd::Constant(12, 0.01);
  SearchSpace space;
  space.center = center;
  space.params = {2, 5, 7, 9};
  space.sigma = (Eigen::VectorXd(4) << 0.01, 0.01, 0.0, 0.01).finished();
  auto fixed = [&](int i) {
    return i == 7 || std::find(space.params.begin(), space.params.end(), i) == space.params.end();
  };
  std::atomic<bool> moved_other{false};
  FunctionObjective f([&](const Eigen::VectorXd& x) {
    for (int i = 0; i < 12; ++i) {
      if (fixed(i) && x[i] != center[i]) moved_other = true;
    }
    return Sphere(x, opt) / 2e-4;
  });
  auto optimizer = Make();
  const OptimizerSummary s = optimizer->Minimize(f, space, Options(200, 5, 3, 2));
  EXPECT_FALSE(moved_other.load());
  ASSERT_EQ(s.best.size(), 12);
  for (int i = 0; i < 12; ++i) {
    if (fixed(i)) {
      EXPECT_EQ(s.best[i], center[i]) << i;
    } else {
      EXPECT_NEAR(s.best[i], opt[i], 0.006) << i;  // from 0.01 away
    }
  }
}

// NaN costs get no weight; an objective that throws makes Minimize() throw,
// and a stateful filter then starts afresh.
TEST_P(Baseline, NanCostsAndExceptions) {
  FunctionObjective nan_right(optim_testing::NanRightOfZero);
  const OptimizerSummary s =
      Make()->Minimize(nan_right, FullSpace(Eigen::VectorXd::Zero(2), 0.3), Options(20, 5, 1));
  EXPECT_LE(s.best[0], 0.0);
  EXPECT_TRUE(std::isfinite(s.best_cost));

  FunctionObjective sphere([](const Eigen::VectorXd& x) { return x.squaredNorm(); });
  FunctionObjective thrower(optim_testing::ThrowsBeyondPointTwo);
  const SearchSpace space = FullSpace(Eigen::VectorXd::Zero(2), 0.3);
  auto optimizer = Make();
  optimizer->Minimize(sphere, space, Options(20, 3, 1, 2));
  EXPECT_THROW(optimizer->Minimize(thrower, space, Options(20, 3, 1, 2)), InputError);
  const OptimizerSummary after = optimizer->Minimize(sphere, space, Options(20, 3, 9));
  const OptimizerSummary fresh = Make()->Minimize(sphere, space, Options(20, 3, 9));
  EXPECT_EQ(after.best, fresh.best);
}

// The state: a stateful filter's second call differs from a fresh one's
// (its set carries); after Reset(), or when the searched parameters change,
// it equals a fresh filter's call bit for bit. "pa" keeps nothing.
TEST_P(Baseline, ResetForgetsTheCarriedSet) {
  const Eigen::VectorXd center = Eigen::VectorXd::Constant(4, 0.3);
  FunctionObjective f([](const Eigen::VectorXd& x) { return x.squaredNorm() / 0.01; });
  const SearchSpace space = FullSpace(center, 0.1);
  auto optimizer = Make();
  optimizer->Minimize(f, space, Options(50, 4, 1));
  const OptimizerSummary second = optimizer->Minimize(f, space, Options(50, 4, 2));
  const OptimizerSummary fresh = Make()->Minimize(f, space, Options(50, 4, 2));
  if (stateful()) {
    EXPECT_NE(second.best, fresh.best);
  } else {
    EXPECT_EQ(second.best, fresh.best);
  }
  optimizer->Reset();
  EXPECT_EQ(optimizer->Minimize(f, space, Options(50, 4, 2)).best, fresh.best);
  // Other searched parameters: the kept set does not fit and is redrawn.
  SearchSpace other = space;
  other.params = {0, 1, 3};
  other.sigma.resize(3);
  other.sigma.setConstant(0.1);
  auto reference = Make();
  EXPECT_EQ(optimizer->Minimize(f, other, Options(50, 4, 3)).best,
            reference->Minimize(f, other, Options(50, 4, 3)).best);
}

// A single PF call with T = 1 on a Gaussian likelihood exp(-|x - o|^2 /
// (2 s^2)) and the prior N(c, sigma^2) (the first call's set): the output
// is the posterior mean (c s^2 + o sigma^2) / (s^2 + sigma^2) per
// coordinate, to Monte Carlo error (4000 particles, ESS about 2600; the
// posterior sd / sqrt(ESS) is 0.014 sigma).
TEST(ParticleFilter, OneCallIsThePosteriorMean) {
  const double sigma = 0.1, s = 0.1;
  const Eigen::VectorXd c = Eigen::VectorXd::Zero(2);
  const Eigen::VectorXd o = (Eigen::VectorXd(2) << 0.1, -0.05).finished();
  FunctionObjective f([&](const Eigen::VectorXd& x) { return (x - o).squaredNorm() / (2 * s * s); });
  const Eigen::VectorXd expected = (c * s * s + o * sigma * sigma) / (s * s + sigma * sigma);
  for (uint64_t seed : {1u, 2u, 3u}) {
    ParticleFilterOptimizer pf;
    const OptimizerSummary r = pf.Minimize(f, FullSpace(c, sigma), Options(400, 10, seed));
    EXPECT_LT((r.best - expected).cwiseAbs().maxCoeff(), 0.06 * sigma) << seed;
  }
}

// The optimum moves 0.4 sigma a frame for 25 frames (10 sigma in all) while
// the center passed in stays at the start: the PF follows with its own set
// (no call could reach 10 sigma from the center; measured worst error
// 0.30 sigma after the first 3 frames). After Reset() it starts
// again around the center, far from the optimum, exactly as a fresh one.
TEST(ParticleFilter, TracksAMovingOptimumAndResetForgets) {
  const double sigma = 0.05;
  const Eigen::VectorXd start = Eigen::VectorXd::Zero(3);
  const Eigen::VectorXd step = (Eigen::VectorXd(3) << 0.4, -0.4, 0.2).finished() * sigma;
  Eigen::VectorXd opt = start;
  FunctionObjective f([&](const Eigen::VectorXd& x) { return Sphere(x, opt) / (sigma * sigma); });
  ParticleFilterOptimizer pf;
  OptimizerSummary s;
  double worst = 0.0;
  for (int frame = 0; frame < 25; ++frame) {
    opt += step;
    s = pf.Minimize(f, FullSpace(start, sigma), Options(80, 10, DeriveSeed(4, {uint64_t(frame)})));
    if (frame >= 3) worst = std::max(worst, (s.best - opt).norm());
  }
  EXPECT_GT((opt - start).norm(), 10 * sigma);
  EXPECT_LT(worst, 1.0 * sigma);
  pf.Reset();
  const OptimizerSummary after = pf.Minimize(f, FullSpace(start, sigma), Options(80, 10, 99));
  ParticleFilterOptimizer fresh;
  EXPECT_EQ(after.best, fresh.Minimize(f, FullSpace(start, sigma), Options(80, 10, 99)).best);
  EXPECT_GT((after.best - opt).norm(), 5 * sigma);
}

// The APF keeps its set too: the same moving optimum, 700 x 5 (measured
// worst error 0.05 sigma).
TEST(AnnealedParticleFilter, TracksAMovingOptimum) {
  const double sigma = 0.05;
  const Eigen::VectorXd start = Eigen::VectorXd::Zero(3);
  const Eigen::VectorXd step = (Eigen::VectorXd(3) << 0.4, -0.4, 0.2).finished() * sigma;
  Eigen::VectorXd opt = start;
  FunctionObjective f([&](const Eigen::VectorXd& x) { return Sphere(x, opt); });
  AnnealedParticleFilterOptimizer apf;
  double worst = 0.0;
  for (int frame = 0; frame < 25; ++frame) {
    opt += step;
    const OptimizerSummary s =
        apf.Minimize(f, FullSpace(start, sigma), Options(700, 5, DeriveSeed(4, {uint64_t(frame)})));
    worst = std::max(worst, (s.best - opt).norm());
  }
  EXPECT_LT(worst, 0.5 * sigma);
  // Without the kept set every call starts at the center: lost.
  AnnealedParticleFilterOptimizer forgetful(AnnealedParticleFilterParams{0.5, false});
  const OptimizerSummary lost = forgetful.Minimize(f, FullSpace(start, sigma), Options(700, 5, 1));
  EXPECT_GT((lost.best - opt).norm(), 5 * sigma);
}

TEST(MakeOptimizer, KnowsTheBaselines) {
  for (const char* name : {"pf", "apf", "pa"}) EXPECT_EQ(MakeOptimizer(name)->name(), name);
}

INSTANTIATE_TEST_SUITE_P(Filters, Baseline, ::testing::Values("pf", "apf", "pa"),
                         [](const auto& param_info) { return param_info.param; });

}  // namespace
}  // namespace swarmcap
