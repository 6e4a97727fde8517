#include "swarmcap/optim/apso.h"

#include <cmath>
#include <limits>
#include <vector>

#include <omp.h>

#include "swarmcap/optim/first_failure.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/random.h"

namespace swarmcap {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// What a swarm rule sees of the search space, as raw pointers (the inner
// loops run once per particle and dimension).
struct Box {
  int dims = 0;
  const double* lower = nullptr;  // null: unbounded below
  const double* upper = nullptr;
  // Clamps x[k] into the box; true when it was moved.
  bool Clamp(int k, double* x) const {
    if (lower && *x < lower[k]) {
      *x = lower[k];
      return true;
    }
    if (upper && *x > upper[k]) {
      *x = upper[k];
      return true;
    }
    return false;
  }
};

// The annealed rule of eq. 10-12. The velocity is not carried over.
struct AnnealedRule {
  static constexpr bool kKeepsVelocity = false;
  double anneal_drop;
  // Per-iteration factor on sigma: sqrt(a_n).
  double NoiseScale(int n, int m) const { return std::sqrt(1.0 - anneal_drop * n / m); }
  void Move(double noise_scale, const double* sigma, const double* p, const double* g, const Box& box,
            Rng& rng, double* x, double* /*v*/) const {
    for (int k = 0; k < box.dims; ++k) {
      const double r = noise_scale * sigma[k] * ZigguratNormal(rng);
      double phi1, phi2;
      TwoUniforms(rng, &phi1, &phi2);
      x[k] += r + phi1 * (p[k] - x[k]) + phi2 * (g[k] - x[k]);
      box.Clamp(k, &x[k]);
    }
  }
};

// Classic inertia-weight PSO.
struct ClassicRule {
  static constexpr bool kKeepsVelocity = true;
  ClassicPsoParams params;
  double NoiseScale(int, int) const { return 0.0; }
  void Move(double, const double*, const double* p, const double* g, const Box& box, Rng& rng,
            double* x, double* v) const {
    for (int k = 0; k < box.dims; ++k) {
      double u1, u2;
      TwoUniforms(rng, &u1, &u2);
      v[k] = params.inertia * v[k] + params.cognitive * u1 * (p[k] - x[k]) +
             params.social * u2 * (g[k] - x[k]);
      x[k] += v[k];
      if (box.Clamp(k, &x[k])) v[k] = 0.0;
    }
  }
};

void CheckArguments(const SearchSpace& space, const OptimizerOptions& options) {
  std::string error;
  SWARMCAP_CHECK_MSG(options.IsValid(&error), error);
  SWARMCAP_CHECK_MSG(space.IsValid(&error), error);
}

template <typename Rule>
OptimizerSummary RunSwarm(const Rule& rule, Objective& objective, const SearchSpace& space,
                          const OptimizerOptions& options) {
  CheckArguments(space, options);
  const int dims = static_cast<int>(space.params.size());
  const int num = options.particles;
  const int iters = options.iterations;
  const int threads = options.threads;
  Box box;
  box.dims = dims;
  box.lower = space.lower.size() ? space.lower.data() : nullptr;
  box.upper = space.upper.size() ? space.upper.data() : nullptr;
  const int* params = space.params.data();
  const double* sigma = space.sigma.data();

  // Everything the loop touches is allocated here, once per call.
  //
  // One barrier per iteration: after it, every thread finds the global best
  // itself (the same scan, so the same result) and keeps its own copy of g.
  // The personal bests are double-buffered by iteration parity, so that a
  // thread already moving its particles in iteration n + 1 (writing buffer
  // (n + 1) % 2) never overwrites what a slower thread still scans for the
  // global best of iteration n (buffer n % 2).
  Eigen::MatrixXd x(dims, num);  // positions (searched parameters only)
  Eigen::MatrixXd pbest[2] = {Eigen::MatrixXd(dims, num), Eigen::MatrixXd(dims, num)};
  std::vector<double> pbest_cost[2] = {std::vector<double>(num, kInf), std::vector<double>(num, kInf)};
  Eigen::MatrixXd vel;  // velocities (classic rule only)
  if (Rule::kKeepsVelocity) vel.setZero(dims, num);
  Eigen::VectorXd start(dims);  // the center, clamped into the box
  for (int k = 0; k < dims; ++k) {
    start[k] = space.center[params[k]];
    box.Clamp(k, &start[k]);
  }
  // Per thread: the full vector handed to the objective, the global best.
  std::vector<Eigen::VectorXd> full(threads, space.center);
  std::vector<Eigen::VectorXd> gbest(threads, Eigen::VectorXd::Zero(dims));
  std::vector<double> gbest_cost(threads, kInf);
  OptimizerSummary summary;
  summary.best_cost_per_iteration.assign(iters, kInf);

  internal::FirstFailure failure;

#pragma omp parallel num_threads(threads) if (threads > 1)
  {
    const int thread = omp_get_thread_num();
    Eigen::VectorXd& q = full[thread];
    Eigen::VectorXd& g = gbest[thread];
    double& g_cost = gbest_cost[thread];
    int g_index = -1;
    for (int it = 0; it < iters; ++it) {
      const double noise_scale = rule.NoiseScale(it, iters);
      const double* p_old = pbest[(it + 1) % 2].data();  // iteration it - 1's personal bests
      double* p_new = pbest[it % 2].data();
      const double* c_old = pbest_cost[(it + 1) % 2].data();
      double* c_new = pbest_cost[it % 2].data();
#pragma omp for schedule(static)
      for (int i = 0; i < num; ++i) {
        if (failure.failed()) continue;
        const Eigen::Index col = static_cast<Eigen::Index>(i) * dims;
        double* xi = x.data() + col;
        double* vi = Rule::kKeepsVelocity ? vel.data() + col : nullptr;
        if (it == 0) {
          if (i == 0 && options.include_center) {
            for (int k = 0; k < dims; ++k) xi[k] = start[k];
          } else {
            Rng rng(DeriveSeed(options.seed, {0u, static_cast<uint64_t>(i)}));
            for (int k = 0; k < dims; ++k) {
              xi[k] = start[k] + sigma[k] * ZigguratNormal(rng);
              box.Clamp(k, &xi[k]);
            }
          }
        } else {
          Rng rng(DeriveSeed(options.seed, {static_cast<uint64_t>(it), static_cast<uint64_t>(i)}));
          rule.Move(noise_scale, sigma, p_old + col, g.data(), box, rng, xi, vi);
        }
        for (int k = 0; k < dims; ++k) q[params[k]] = xi[k];
        double cost;
        if (!failure.Evaluate(objective, q, thread, &cost)) continue;
        if (std::isnan(cost)) cost = kInf;
        const bool improved = it == 0 || cost < c_old[i];
        const double* src = improved ? xi : p_old + col;
        for (int k = 0; k < dims; ++k) p_new[col + k] = src[k];
        c_new[i] = improved ? cost : c_old[i];
      }
      // (implicit barrier) The global best, in particle order: the lowest
      // index wins a tie, the incumbent is kept unless strictly beaten.
      int changed = -1;
      for (int i = 0; i < num; ++i) {
        if (c_new[i] < g_cost) {
          g_cost = c_new[i];
          changed = i;
        }
      }
      if (g_index < 0 && changed < 0) changed = 0;  // every cost infinite
      if (changed >= 0) {
        g_index = changed;
        g = pbest[it % 2].col(changed);
      }
      if (thread == 0) {
        summary.best_cost_per_iteration[it] = g_cost;
        if (!failure.failed()) summary.evaluations += num;
      }
    }
  }
  failure.RethrowIfFailed();

  summary.best = space.center;
  for (int k = 0; k < dims; ++k) summary.best[params[k]] = gbest[0][k];
  summary.best_cost = gbest_cost[0];
  return summary;
}

}  // namespace

namespace internal {

ZigguratTables::ZigguratTables() {
  f[1] = std::exp(-0.5 * kR * kR);
  x[0] = kArea / f[1];
  x[1] = kR;
  for (int i = 1; i < kLayers - 1; ++i) {
    x[i + 1] = std::sqrt(-2.0 * std::log(f[i] + kArea / x[i]));
    f[i + 1] = std::exp(-0.5 * x[i + 1] * x[i + 1]);
  }
  x[kLayers] = 0.0;
  f[kLayers] = 1.0;
  f[0] = 0.0;  // unused: layer 0 goes to the tail instead of a wedge test
}

const ZigguratTables kZiggurat;

double ZigguratSlowPath(Rng& rng, uint64_t bits) {
  const ZigguratTables& z = kZiggurat;
  for (;;) {
    const int i = static_cast<int>(bits & 0xff);
    const double u = 2.0 * (static_cast<double>(bits >> 11) * 0x1.0p-53) - 1.0;
    const double xx = u * z.x[i];
    if (std::abs(xx) < z.x[i + 1]) return xx;
    if (i == 0) {
      // The tail beyond r (Marsaglia 1964).
      double t, y;
      do {
        double u1 = rng.Uniform();
        while (u1 <= 0.0) u1 = rng.Uniform();
        double u2 = rng.Uniform();
        while (u2 <= 0.0) u2 = rng.Uniform();
        t = -std::log(u1) / ZigguratTables::kR;
        y = -std::log(u2);
      } while (2.0 * y < t * t);
      return u < 0.0 ? -(ZigguratTables::kR + t) : ZigguratTables::kR + t;
    }
    // The wedge between the layer's rectangle and the curve.
    if (z.f[i] + (z.f[i + 1] - z.f[i]) * rng.Uniform() < std::exp(-0.5 * xx * xx)) return xx;
    bits = rng.NextU64();
  }
}

}  // namespace internal

AnnealedPsoOptimizer::AnnealedPsoOptimizer(const AnnealedPsoParams& params) : params_(params) {
  SWARMCAP_CHECK_MSG(params.anneal_drop >= 0.0 && params.anneal_drop < 1.0,
                     "anneal_drop must be in [0, 1)");
}

OptimizerSummary AnnealedPsoOptimizer::Minimize(Objective& objective, const SearchSpace& space,
                                                const OptimizerOptions& options) {
  return RunSwarm(AnnealedRule{params_.anneal_drop}, objective, space, options);
}

ClassicPsoOptimizer::ClassicPsoOptimizer(const ClassicPsoParams& params) : params_(params) {
  SWARMCAP_CHECK_MSG(std::isfinite(params.inertia) && std::isfinite(params.cognitive) &&
                         std::isfinite(params.social),
                     "PSO coefficients must be finite");
}

OptimizerSummary ClassicPsoOptimizer::Minimize(Objective& objective, const SearchSpace& space,
                                               const OptimizerOptions& options) {
  return RunSwarm(ClassicRule{params_}, objective, space, options);
}

}  // namespace swarmcap
