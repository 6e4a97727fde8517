// Particle swarm optimizers: the paper's annealed PSO ("apso", section III,
// eq. 10-12, after Wang et al.) and classic global-best PSO ("pso") for
// comparison. Both share one swarm loop:
//
//  iteration 0   every particle i starts at x_i ~ N(center, P0) on the
//                searched parameters (P0 = diag(sigma^2)); with
//                include_center, particle 0 starts at the center itself.
//                Each is evaluated; p_i = x_i; g = the best of them.
//  iteration n   (n = 1 .. M-1) every particle moves (the rule below), is
//                clamped into [lower, upper] where given, is evaluated, and
//                updates p_i when strictly better; then g is updated.
//
// So M iterations make exactly N x M evaluations (80 x 10 = 800 per stage).
// The global best is updated synchronously, once per iteration after all
// particles were evaluated (so that particles can be evaluated in parallel);
// it changes only on a strictly lower cost, the lowest particle index
// winning a tie. A NaN cost counts as +infinity.
//
// Random numbers: particle i at iteration n draws from its own stream
// Rng(DeriveSeed(seed, {n, i})) (normals by ZigguratNormal()), so a result
// depends on the seed only, not on the thread count or schedule.
// Particles are evaluated by `threads` OpenMP threads in one parallel
// region per Minimize() call (one barrier per iteration); the thread id
// (omp_get_thread_num()) is passed to Objective::Evaluate. An exception
// thrown by the objective stops the search and is rethrown by Minimize().
// The optimizers hold no state between calls: one object may serve
// concurrent Minimize() calls on distinct objectives. Nothing is allocated
// inside the iteration loop.
//
// Precision: the annealed noise never falls below sqrt(0.2) sigma, so apso
// locates an optimum to a fraction of sigma (0.3 .. 0.7 sigma per
// coordinate measured on a 6..9-dim sphere), not beyond; the classic rule
// contracts further but stagnates sooner (see optimizer_suite_test.cc).
#pragma once

#include <cmath>
#include <cstdint>
#include <string>

#include "swarmcap/optim/optimizer.h"
#include "swarmcap/util/random.h"

namespace swarmcap {

// A standard normal draw by Marsaglia & Tsang's ziggurat (256 layers) from
// `rng`'s 64-bit output: one NextU64() and no log or trigonometry in ~99 %
// of draws (inline), against Box-Muller's log, sqrt, sin and cos per pair
// in Rng::Normal(), which would cost the swarm a large fraction of a
// likelihood evaluation. Deterministic for a given rng state. The tables
// are built (std::exp / std::log) during static initialisation: do not
// call it from another static initialiser. Candidate for util/random.h.
inline double ZigguratNormal(Rng& rng);

// Two uniforms in [0, 1) with 32 bits each from one NextU64() (the
// swarms' phi1, phi2 per dimension).
inline void TwoUniforms(Rng& rng, double* u1, double* u2) {
  const uint64_t bits = rng.NextU64();
  *u1 = static_cast<double>(bits >> 32) * 0x1.0p-32;
  *u2 = static_cast<double>(bits & 0xffffffffULL) * 0x1.0p-32;
}

namespace internal {
struct ZigguratTables {
  static constexpr int kLayers = 256;
  static constexpr double kR = 3.6541528853610088;  // where the tail starts
  static constexpr double kArea = 4.92867323399e-3;  // of each layer
  // Layer i spans y in [f[i], f[i+1]] for |x| <= x[i]; x[0] = kArea / f(r)
  // is the base strip's virtual width, x[256] = 0, f(x) = exp(-x^2 / 2).
  double x[kLayers + 1];
  double f[kLayers + 1];
  ZigguratTables();
};
extern const ZigguratTables kZiggurat;
// The wedge test and the tail, for a draw whose fast test failed.
double ZigguratSlowPath(Rng& rng, uint64_t bits);
}  // namespace internal

inline double ZigguratNormal(Rng& rng) {
  const uint64_t bits = rng.NextU64();
  const int i = static_cast<int>(bits & 0xff);
  // Symmetric uniform in [-1, 1) from the top 53 bits (independent of i).
  const double u = 2.0 * (static_cast<double>(bits >> 11) * 0x1.0p-53) - 1.0;
  const double x = u * internal::kZiggurat.x[i];
  if (std::abs(x) < internal::kZiggurat.x[i + 1]) [[likely]] {
    return x;  // inside the layer's rectangle
  }
  return internal::ZigguratSlowPath(rng, bits);
}

struct AnnealedPsoParams {
  // a_n = 1 - anneal_drop * n / M (eq. 12: 0.8, so a falls from 1 towards
  // 0.2). In [0, 1).
  double anneal_drop = 0.8;
};

// "apso": the velocity is not kept between iterations (eq. 10):
//   v = r + phi1 (p_i - x) + phi2 (g - x),  x <- x + v,
// with r a sample of N(0, a_n P0) (sd sqrt(a_n) sigma_d per dimension; the
// paper prints P_n itself, a sample is meant) and phi1, phi2 ~ U[0,1] drawn
// per dimension, no acceleration constants.
class AnnealedPsoOptimizer final : public Optimizer {
 public:
  explicit AnnealedPsoOptimizer(const AnnealedPsoParams& params = {});
  std::string name() const override { return "apso"; }
  OptimizerSummary Minimize(Objective& objective, const SearchSpace& space,
                            const OptimizerOptions& options) override;

 private:
  AnnealedPsoParams params_;
};

struct ClassicPsoParams {
  // Clerc & Kennedy's constriction coefficients in inertia form.
  double inertia = 0.7298;
  double cognitive = 1.49618;  // c1
  double social = 1.49618;     // c2
};

// "pso": v <- w v + c1 u1 (p_i - x) + c2 u2 (g - x), x <- x + v, u ~ U[0,1]
// per dimension, v = 0 at the start. A velocity component whose position
// was clamped onto a bound is set to zero.
class ClassicPsoOptimizer final : public Optimizer {
 public:
  explicit ClassicPsoOptimizer(const ClassicPsoParams& params = {});
  std::string name() const override { return "pso"; }
  OptimizerSummary Minimize(Objective& objective, const SearchSpace& space,
                            const OptimizerOptions& options) override;

 private:
  ClassicPsoParams params_;
};

}  // namespace swarmcap
