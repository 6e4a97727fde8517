// Outside peers through pagmo2 (issue 5): pagmo's particle swarm ("pagmo-pso")
// and CMA-ES ("pagmo-cmaes") behind swarmcap's Optimizer interface, on the
// same objective, from the same start and within the same budget as "apso".
// Built only with -DSWARMCAP_WITH_PAGMO=ON (Debian libpagmo-dev); then
// SWARMCAP_HAVE_PAGMO is defined and MakeOptimizer() knows both names.
// This header does not include pagmo.
//
// What the wrapper does, for both algorithms:
//
//  - Coordinates. pagmo sees each searched parameter with sigma_k > 0 in
//    units of its motion-model sd: z_k = (x_k - c_k) / sigma_k, c the
//    center clamped into [lower, upper]. Parameters with sigma_k = 0 stay
//    at c_k. (CMA-ES starts from an axis-aligned covariance, so the scaling
//    is what makes its start the motion model P0; for pso it only rescales
//    the box.)
//  - Box. Both pagmo algorithms need finite bounds: z_k in
//    [-box_sigmas, box_sigmas] intersected with the parameter's limits. A
//    parameter whose box is empty (lower = upper) stays at c_k.
//  - Start. The initial population is apso's iteration 0 exactly: with
//    include_center, individual 0 at c; individual i ~ N(c, P0) from
//    Rng(DeriveSeed(seed, {0, i})) by ZigguratNormal, clamped into the
//    limits; then clamped into the box (only a draw beyond box_sigmas sds
//    moves).
//  - Budget. particles x iterations evaluations (the initial population
//    counts), the same as apso: pagmo-pso evolves `particles` individuals
//    for iterations - 1 generations; pagmo-cmaes re-splits the budget B into
//    B / lambda generations of lambda (below).
//  - Result. The wrapper records every evaluation itself (pagmo's
//    population is not read): best = the lowest cost evaluated (the
//    earliest wins a tie), best_cost_per_iteration = the running minimum
//    after the initial population and after each generation. A NaN cost is
//    +infinity for pagmo and for the record.
//  - Seeds. pagmo's generator (std::mt19937) is seeded with the low 32 bits
//    of DeriveSeed(seed, {kPagmoStream}); same seed, same result.
//  - Threads. pagmo's pso and cmaes evaluate one individual after another:
//    every evaluation runs on the calling thread with thread id 0, whatever
//    options.threads says. Stateless (pagmo's `memory` is off): one object
//    may serve concurrent calls on distinct objectives.
//  - An exception thrown by the objective propagates out of Minimize().
#pragma once

#include <string>

#include "swarmcap/optim/optimizer.h"

namespace swarmcap {

struct PagmoPeerParams {
  // Half-width of pagmo's box in motion-model sds, > 0. 4 covers the 3.6
  // sigma a running root moves in one frame at 25 fps.
  double box_sigmas = 4.0;
  bool IsValid(std::string* error) const;
};

// "pagmo-pso": pagmo::pso with pagmo's defaults (Clerc's constriction
// variant 5, omega 0.7298, eta1 = eta2 = 2.05, max_vel 0.5 of the box width,
// lbest ring topology of 4 neighbours). Its velocities start uniform in
// +-max_vel x width, so the box's width sets the first steps.
class PagmoPsoOptimizer final : public Optimizer {
 public:
  explicit PagmoPsoOptimizer(const PagmoPeerParams& params = {});
  std::string name() const override { return "pagmo-pso"; }
  OptimizerSummary Minimize(Objective& objective, const SearchSpace& space,
                            const OptimizerOptions& options) override;

 private:
  PagmoPeerParams params_;
};

struct PagmoCmaesParams {
  PagmoPeerParams peer;
  // lambda, the individuals per generation (>= 5), or 0: Hansen's default
  // 4 + floor(3 ln n) for n searched parameters (at least 5), raised to the
  // smallest value up to twice that which divides the budget, so that the
  // whole budget is spent (when none does, the default, and the budget's
  // remainder below one generation is left unspent: evaluations <
  // particles x iterations).
  int population = 0;
  bool IsValid(std::string* error) const;
};

// "pagmo-cmaes": pagmo::cmaes, learning rates automatic (pagmo's -1),
// force_bounds on (the objective is never called outside the box, pagmo
// clamps the samples), ftol = xtol = 0 (no early exit: the likelihood's
// plateaus would otherwise stop it at once). pagmo sets the initial mean to
// the best of the start population and the initial sd of z_k to sigma0 x
// the box's width in z_k; sigma0 = 1 / (2 box_sigmas), so a parameter
// whose box the limits do not cut starts with sd = sigma_k, the motion
// model's. Budget: lambda from the rule above; the start population is
// the first lambda individuals of the start described above, then
// B / lambda - 1 generations.
class PagmoCmaesOptimizer final : public Optimizer {
 public:
  explicit PagmoCmaesOptimizer(const PagmoCmaesParams& params = {});
  std::string name() const override { return "pagmo-cmaes"; }
  OptimizerSummary Minimize(Objective& objective, const SearchSpace& space,
                            const OptimizerOptions& options) override;
  // lambda for n searched parameters and a budget of `budget` evaluations
  // (params.population when set, else the rule above). Exposed for tests.
  static int PopulationSize(int population, int n, long budget);

 private:
  PagmoCmaesParams params_;
};

}  // namespace swarmcap
