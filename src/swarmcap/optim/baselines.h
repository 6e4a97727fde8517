// The paper's baselines (section IV.E, Table VII): the standard particle
// filter ("pf"), Deutscher's annealed particle filter ("apf") and
// Kaliamoorthi & Kakarala's parametric annealing ("pa"). They are filters,
// not optimizers: each returns a weighted MEAN (the posterior-mean
// estimate), not the best particle, and searches only as far as the motion
// model P0 = diag(sigma^2) reaches (an APF layer's diffusion shrinks, so a
// call moves a few sigma at most). Conventions shared by the three:
//
//  - Weights: w_i = exp(-c_i / T) up to normalisation, c_i the objective's
//    cost. The paper's likelihood is w = exp(-(1/M) sum_m s_m) and our
//    likelihood's cost is (1/M) sum_m s_m, so T = 1 is the paper's weight.
//    T matters for the PF only: the APF and PA raise the weights to a power
//    beta chosen by the survival rate (optim/annealing.h), which absorbs T.
//    A NaN or infinite cost gets weight 0.
//  - Output: summary.best is the weighted mean on the searched parameters
//    (a mean of points inside the bounds is inside them), the other
//    parameters equal space.center exactly. The mean is evaluated once more
//    so that best_cost = Evaluate(best): evaluations = particles x
//    iterations + 1. best_cost_per_iteration has one entry per layer (the
//    PF has one layer): the lowest cost evaluated so far in the call, so it
//    is non-increasing, but best_cost (the mean's cost) may exceed its
//    last entry.
//  - options.include_center is ignored: every particle is sampled, as in
//    the methods' papers (a mean output gives no never-worse guarantee).
//  - Random numbers: particle i of layer m draws from
//    Rng(DeriveSeed(seed, {kSample, m, i})) (ZigguratNormal), the
//    resampling of layer m from Rng(DeriveSeed(seed, {kResample, m})).
//    Particles are evaluated by `threads` OpenMP threads (the thread id is
//    passed to Objective::Evaluate); every reduction (weights, means,
//    covariances) runs on one thread in particle order, so a result depends
//    on the seed (and, for "pf" and "apf", on the calls since the last
//    Reset()) only, never on the thread count. An exception thrown by the
//    objective is rethrown by Minimize(); a stateful filter then forgets
//    its state, as after Reset().
//
// "pf" and "apf" are STATEFUL: they keep their particle set from one
// Minimize() call (frame) to the next and must not serve concurrent calls
// (see Optimizer::Reset()). "pa" keeps nothing and may.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "swarmcap/optim/optimizer.h"

namespace swarmcap {

namespace internal {
// The particle set a filter carries from one Minimize() call to the next.
struct KeptParticles {
  std::vector<int> params;  // space.params of the kept set; empty: none kept
  Eigen::Index dim = 0;     // space.center.size() of the kept set
  Eigen::MatrixXd set;      // searched parameters x N, resampled
  void Clear();
  // A set is kept for this search space and N particles.
  bool Fits(const SearchSpace& space, int n) const;
  // `set` now holds the particles for this search space.
  void MarkKept(const SearchSpace& space);
};
}  // namespace internal

struct ParticleFilterParams {
  // T in w = exp(-cost / T), > 0. 1 gives the paper's w = exp(-(1/M) sum s_m).
  double temperature = 1.0;
};

// "pf": sampling-importance-resampling with the zero-velocity motion model
// x_t = x_{t-1} + N(0, P0). The whole budget is ONE population of
// N = particles x iterations particles (the paper's PF baseline is one
// weighting per frame; 80 x 10 gives 800 particles), one layer.
// Per call:
//  1. At the first call, after Reset(), or when space.params, the
//     dimension of space.center or N changed: the particles are drawn from
//     N(center, P0) (the previous estimate propagated by the motion model)
//     and clamped into the bounds. Otherwise each kept (resampled) particle
//     is propagated, x_i += N(0, P0), and clamped. space.center is then
//     not used for the searched parameters: the filter's own particles
//     carry the previous frame.
//  2. Evaluate; w_i = exp(-c_i / T), normalised.
//  3. Output the weighted mean (evaluated once more).
//  4. Resample systematically (one seeded uniform) and keep the set for the
//     next call.
class ParticleFilterOptimizer final : public Optimizer {
 public:
  explicit ParticleFilterOptimizer(const ParticleFilterParams& params = {});
  std::string name() const override { return "pf"; }
  OptimizerSummary Minimize(Objective& objective, const SearchSpace& space,
                            const OptimizerOptions& options) override;
  void Reset() override;

 private:
  ParticleFilterParams params_;
  internal::KeptParticles kept_;
};

struct AnnealedParticleFilterParams {
  // The survival rate each layer's beta aims at (Deutscher's 0.5), in (0, 1).
  double target_survival = 0.5;
  // Keep the final layer's (resampled) set for the next call, as
  // Deutscher's APF does; false: every call starts from N(center, P0).
  bool keep_particles = true;
};

// "apf": `iterations` layers m = 1 .. M of `particles` particles (the
// paper: 700 x 5). Layer 1 diffuses the kept set (or, as the PF, draws the
// first set from N(center, P0)) with sd sigma_1 = sigma (the motion model
// P0); layer m > 1 diffuses the previous layer's resampled set with
// sigma_m = sqrt(alpha_{m-1}) sigma_{m-1}, alpha the survival rate reached
// there (so the covariance shrinks by alpha, about 0.5, a layer: PARSEC's
// bodytrack rule). Each layer is evaluated, weighted by w^beta_m with beta_m
// from FindAnnealingExponent(costs, target_survival) (see annealing.h for
// the boundaries: beta = 0 or "only the minima"), and resampled
// systematically. The output is the weighted mean of the last layer; its
// resampled set is kept for the next call (keep_particles). Diffusion is
// clamped into the bounds. Deutscher & Reid's 2005 additions (covariance
// from the particle set, crossover) are not included.
class AnnealedParticleFilterOptimizer final : public Optimizer {
 public:
  explicit AnnealedParticleFilterOptimizer(const AnnealedParticleFilterParams& params = {});
  std::string name() const override { return "apf"; }
  OptimizerSummary Minimize(Objective& objective, const SearchSpace& space,
                            const OptimizerOptions& options) override;
  void Reset() override;

 private:
  AnnealedParticleFilterParams params_;
  internal::KeptParticles kept_;
};

struct ParametricAnnealingParams {
  // The survival rate each layer's beta aims at, in (0, 1).
  double target_survival = 0.5;
  // Ridge added to each fitted covariance, as a fraction of P0:
  // Sigma + ridge diag(sigma^2). Keeps it positive definite when the
  // effective sample size (about N alpha) is below the dimension or the
  // particles collapse; it floors the sampling sd at sqrt(ridge) sigma
  // (0.1 sigma). In (0, 1].
  double ridge = 0.01;
};

// "pa": parametric annealing, our reading of Kaliamoorthi & Kakarala 2012
// (the paper's "vh" setup is not described; these are our settings).
// `iterations` layers of `particles` particles:
//  layer 1   x_i ~ N(center, P0), clamped into the bounds;
//  layer m   x_i ~ N(mu_{m-1}, Sigma_{m-1}), clamped;
// after each layer, beta_m by FindAnnealingExponent(costs, target_survival)
// and the Gaussian fitted to the layer weighted by w_i^beta_m (normalised):
//   mu = sum w_i x_i,
//   Sigma = sum w_i (x_i - mu)(x_i - mu)^T / (1 - sum w_i^2)  (the unbiased
//           weighted estimate; 0 when one particle holds all the weight)
//           + ridge P0.
// Parameters with sigma = 0 stay at the center. The fit is done in
// coordinates scaled by sigma (Cholesky of the scaled covariance). Only
// the current layer enters a fit (the original's reuse of earlier layers'
// samples is not reproduced). Output: the last fit's mean mu_M: the
// filter's estimate, and on this likelihood's plateaus (NOTES.md: the
// weight is piecewise constant in the pose) it is the middle of the best
// plateau where the best particle would be an arbitrary point on it.
// Stateless: every call starts from N(center, P0) with center = the
// previous estimate, so Reset() has nothing to forget.
class ParametricAnnealingOptimizer final : public Optimizer {
 public:
  explicit ParametricAnnealingOptimizer(const ParametricAnnealingParams& params = {});
  std::string name() const override { return "pa"; }
  OptimizerSummary Minimize(Objective& objective, const SearchSpace& space,
                            const OptimizerOptions& options) override;

 private:
  ParametricAnnealingParams params_;
};

}  // namespace swarmcap
