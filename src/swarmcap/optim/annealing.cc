#include "swarmcap/optim/annealing.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "swarmcap/util/error.h"

namespace swarmcap {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

bool Finite(double c) { return std::isfinite(c); }  // false for NaN and +-inf

double MinFiniteCost(const std::vector<double>& costs) {
  double m = kInf;
  for (double c : costs) {
    if (Finite(c) && c < m) m = c;
  }
  return m;
}

// alpha(beta) with the costs' minimum already known.
double Survival(const std::vector<double>& costs, double c_min, double beta) {
  double s1 = 0.0, s2 = 0.0;
  for (double c : costs) {
    if (!Finite(c)) continue;
    const double w = std::exp(-beta * (c - c_min));
    s1 += w;
    s2 += w * w;
  }
  if (s2 <= 0.0) return 1.0;  // no finite cost: uniform weights
  return s1 * s1 / (static_cast<double>(costs.size()) * s2);
}

}  // namespace

void CostWeights(const std::vector<double>& costs, double scale, std::vector<double>* weights) {
  SWARMCAP_CHECK(scale >= 0.0 && std::isfinite(scale));
  const size_t n = costs.size();
  weights->resize(n);
  const double c_min = MinFiniteCost(costs);
  if (!Finite(c_min)) {
    std::fill(weights->begin(), weights->end(), n ? 1.0 / static_cast<double>(n) : 0.0);
    return;
  }
  double sum = 0.0;
  for (size_t i = 0; i < n; ++i) {
    const double w = Finite(costs[i]) ? std::exp(-scale * (costs[i] - c_min)) : 0.0;
    (*weights)[i] = w;
    sum += w;
  }
  // sum >= 1: the best particle's weight is exp(0).
  for (double& w : *weights) w /= sum;
}

double SurvivalRate(const std::vector<double>& costs, double beta) {
  SWARMCAP_CHECK(beta >= 0.0);
  if (costs.empty()) return 1.0;
  const double c_min = MinFiniteCost(costs);
  if (!Finite(c_min)) return 1.0;
  return Survival(costs, c_min, beta);
}

AnnealingExponent FindAnnealingExponent(const std::vector<double>& costs, double target, double tolerance) {
  SWARMCAP_CHECK_MSG(target > 0.0 && target < 1.0, "the target survival rate must be in (0, 1)");
  SWARMCAP_CHECK(tolerance >= 0.0);
  AnnealingExponent out;
  const double n = static_cast<double>(costs.size());
  const double c_min = MinFiniteCost(costs);
  if (costs.empty() || !Finite(c_min)) return out;  // beta 0, survival 1
  int n_finite = 0, n_min = 0;
  double gap = kInf;  // the smallest positive c - c_min
  for (double c : costs) {
    if (!Finite(c)) continue;
    ++n_finite;
    if (c == c_min) {
      ++n_min;
    } else {
      gap = std::min(gap, c - c_min);
    }
  }
  auto alpha = [&](double beta) { return Survival(costs, c_min, beta); };
  // Boundary 1: even the flattest weights (beta -> 0+) keep no more than
  // the target.
  if (n_finite / n <= target || !Finite(gap)) {
    out.beta = 0.0;
    out.survival = alpha(0.0);
    return out;
  }
  // exp(-kUnderflow) < 1e-300: weights this small are zero for our sums.
  constexpr double kUnderflow = 691.0;
  // Boundary 2: the minima alone keep at least the target.
  if (n_min / n >= target) {
    out.beta = kUnderflow / gap;
    out.survival = alpha(out.beta);
    return out;
  }
  // alpha(0+) > target > alpha(infinity): bracket, then bisect on log(beta).
  double hi = kUnderflow / gap;  // alpha(hi) = n_min / N up to 1e-300
  double lo = hi;
  for (int k = 0; k < 4000 && alpha(lo) <= target; ++k) lo *= 0.5;
  if (!(alpha(lo) > target)) lo = 0.0;
  double beta = lo, a = alpha(lo);
  for (int step = 0; step < 200; ++step) {
    beta = lo > 0.0 ? std::sqrt(lo * hi) : 0.5 * hi;
    a = alpha(beta);
    out.steps = step + 1;
    if (std::abs(a - target) <= tolerance) break;
    if (a > target) {
      lo = beta;
    } else {
      hi = beta;
    }
  }
  out.beta = beta;
  out.survival = a;
  return out;
}

void SystematicResample(const std::vector<double>& weights, double u, std::vector<int>* indices) {
  SWARMCAP_CHECK(u >= 0.0 && u < 1.0);
  const int n = static_cast<int>(weights.size());
  indices->resize(n);
  if (n == 0) return;
  double total = 0.0;
  for (double w : weights) total += w;
  if (!(total > 0.0) || !std::isfinite(total)) {
    for (int k = 0; k < n; ++k) (*indices)[k] = k;  // degenerate: keep every particle
    return;
  }
  // Pointer k at (k + u) / N of the total mass; walk the cumulative sum.
  // A zero weight is never picked: when rounding runs the walk past the
  // last positive weight, the pointer goes to that one.
  int i = 0, last_positive = -1;
  double cumulative = weights[0];
  if (weights[0] > 0.0) last_positive = 0;
  for (int k = 0; k < n; ++k) {
    const double pointer = (k + u) / n * total;
    while (cumulative <= pointer && i + 1 < n) {
      cumulative += weights[++i];
      if (weights[i] > 0.0) last_positive = i;
    }
    (*indices)[k] = weights[i] > 0.0 ? i : last_positive;
  }
}

}  // namespace swarmcap
