// Building blocks of the particle-filter baselines (optim/baselines.h):
// importance weights from costs, the annealing exponent chosen by the
// survival rate (Deutscher et al. 2000), and systematic resampling.
//
// Costs are "lower is better"; a weight is w_i = exp(-scale (c_i - c_min)),
// i.e. exp(-scale c_i) up to a common factor that cancels on
// normalisation (subtracting c_min keeps the best weight at 1, so nothing
// underflows however large the costs). A NaN or +infinite cost gets weight
// 0; when no cost is finite every particle gets the same weight.
#pragma once

#include <cstdint>
#include <vector>

namespace swarmcap {

// Normalised weights w_i proportional to exp(-scale (c_i - c_min)),
// scale >= 0 (the annealing exponent beta, or 1 / temperature), summing to
// 1. Resizes *weights to costs.size().
void CostWeights(const std::vector<double>& costs, double scale, std::vector<double>* weights);

// The survival rate of the weights w^beta over all N particles:
// alpha = (sum w_i)^2 / (N sum w_i^2), in [1/N, 1]; 1 means uniform
// weights, 1/N a single surviving particle. Particles with infinite or NaN
// costs count in N with weight 0. alpha is non-increasing in beta
// (d log alpha / d beta = 2 (E_2beta[c] - E_beta[c]) <= 0).
double SurvivalRate(const std::vector<double>& costs, double beta);

struct AnnealingExponent {
  double beta = 0.0;      // the exponent, >= 0
  double survival = 1.0;  // SurvivalRate(costs, beta)
  int steps = 0;          // bisection steps taken
};

// The beta >= 0 whose survival rate is `target` (in (0, 1); Deutscher's
// 0.5), found by bisection on log(beta), so the result does not depend on
// the cost units (costs scaled by k give beta / k). The bracket is found
// from the costs themselves, not fixed (PARSEC's bodytrack bisects in
// [0, 1000], which presumes a cost scale). Stops when
// |alpha - target| <= tolerance or after 200 steps.
// At the boundaries no beta gives the target; then:
//  - alpha(0+) = n_finite / N <= target (half or more of the costs are
//    infinite/NaN, or every finite cost is equal): beta = 0, the weights
//    are uniform over the finite costs;
//  - alpha(infinity) = n_min / N >= target (half or more of the particles
//    share the lowest cost): beta is set so large that every other weight
//    underflows to 0 (exp(-beta (c - c_min)) < 1e-300), i.e. the weights
//    are uniform over the minima. (The survival then exceeds the target.)
AnnealingExponent FindAnnealingExponent(const std::vector<double>& costs, double target = 0.5,
                                        double tolerance = 1e-6);

// Systematic resampling: N indices drawn with probabilities `weights`
// (normalised, as from CostWeights) using one uniform u in [0, 1): index k
// is the particle whose cumulative-weight interval holds (k + u) / N.
// Returns them non-decreasing; particle i appears floor or ceil of
// N w_i times. Resizes *indices to weights.size().
void SystematicResample(const std::vector<double>& weights, double u, std::vector<int>* indices);

}  // namespace swarmcap
