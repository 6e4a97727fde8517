// Stochastic optimizers over a subset of the pose parameters (one stage of
// the partitioned search). One small interface; implementations come from
// MakeOptimizer(). They never log or throw on their outcome: it is in the
// summary.
//
// Determinism: every random draw comes from a stream derived from
// (seed, iteration, particle), and particles are evaluated in any order or
// thread, so a result depends on the seed only (for a stateful optimizer,
// see Optimizer::Reset(), on the seeds of the calls since its last reset),
// never on the thread count.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace swarmcap {

// Scores candidate vectors (lower is better). `thread` in [0, num_threads)
// identifies the calling thread, so that an objective can keep one
// workspace per thread. Must be safe to call concurrently with distinct
// `thread` values.
class Objective {
 public:
  virtual ~Objective() = default;
  virtual double Evaluate(const Eigen::VectorXd& x, int thread) = 0;
};

// The search: x has the full dimension (e.g. 45); only `params` move.
struct SearchSpace {
  Eigen::VectorXd center;     // the starting point (the previous estimate)
  std::vector<int> params;    // indices of x that are searched
  Eigen::VectorXd sigma;      // per searched parameter: the motion model's sd (P0 = diag(sigma^2))
  Eigen::VectorXd lower;      // optional per searched parameter (empty = unbounded)
  Eigen::VectorXd upper;      // optional, as lower; lower and upper are independent
  // Sizes agree (sigma, and lower/upper when given, have params.size()
  // entries), every index is in [0, center.size()) and appears once, sigma
  // >= 0, lower <= upper, center finite.
  bool IsValid(std::string* error) const;
};

struct OptimizerOptions {
  int particles = 80;    // >= 1
  int iterations = 10;   // >= 1
  int threads = 1;       // >= 1; OpenMP threads evaluating particles
  // Derive it per frame and stage (DeriveSeed) so stages draw independent streams.
  uint64_t seed = 1;
  // Particle 0 starts exactly at the center (clamped into the bounds) rather
  // than at a sample of N(center, P0). A deviation from the paper, which
  // samples every particle: it guarantees the result is never worse than the
  // previous estimate, at the price of one of the N starting samples.
  bool include_center = true;
  bool IsValid(std::string* error) const;
};

// Budget: `iterations` counts the initial evaluation of the swarm as
// iteration 0, so a swarm run makes exactly particles x iterations
// evaluations (the paper's 80 x 10 = 800 per stage) and iterations - 1
// moves. The filter baselines ("pf", "apf", "pa"; optim/baselines.h) spend
// the same particles x iterations on their particles and evaluate their
// output (a weighted mean, no particle) once more: particles x iterations + 1.
struct OptimizerSummary {
  Eigen::VectorXd best;   // full dimension; parameters not searched equal the center exactly
  double best_cost = 0.0; // Evaluate(best); a NaN cost counts as +infinity
  long evaluations = 0;   // = particles x iterations (+ 1 for the filters, see above)
  // The lowest cost evaluated after each iteration (a filter: each layer;
  // "pf" has one layer); non-increasing. For the swarms its last entry is
  // best_cost; a filter's best_cost (its mean's) may be higher.
  std::vector<double> best_cost_per_iteration;
};

class Optimizer {
 public:
  virtual ~Optimizer() = default;
  Optimizer(const Optimizer&) = delete;
  Optimizer& operator=(const Optimizer&) = delete;
  virtual std::string name() const = 0;
  virtual OptimizerSummary Minimize(Objective& objective, const SearchSpace& space,
                                    const OptimizerOptions& options) = 0;
  // Forgets any state carried from one Minimize() call (frame) to the next;
  // the tracker calls it at the start of a take. A no-op for the stateless
  // optimizers. A STATEFUL optimizer ("pf", "apf": they keep their particle
  // set between calls) must not serve concurrent Minimize() calls, and its
  // result depends on the calls since the last Reset(), not only on the
  // seed; a stateless one may serve concurrent calls on distinct objectives.
  virtual void Reset() {}

 protected:
  Optimizer() = default;
};

// "apso": the paper's annealed PSO (eq. 9-12): particles start at
// x ~ N(center, P0); v = r + phi1 (p_i - x) + phi2 (g - x), r ~ N(0, a_n P0),
// a_n = 1 - 0.8 n / M, phi ~ U[0,1] per dimension; x += v; returns the
// global best.
// "pso": classic global-best PSO (inertia 0.7298, c1 = c2 = 1.49618,
// velocities start at zero), same start, for comparison.
// See optim/apso.h.
// "pf": sampling-importance-resampling particle filter (zero-velocity
// motion model N(0, P0), one population of particles x iterations, weights
// exp(-cost / T)); "apf": Deutscher's annealed particle filter
// (`iterations` layers of `particles`, survival rate 0.5); "pa": parametric
// annealing (a Gaussian fitted per layer). The paper's baselines; they
// return a weighted mean, "pf" and "apf" are stateful (Reset()). See
// optim/baselines.h.
// "pagmo-pso", "pagmo-cmaes": pagmo2's particle swarm and CMA-ES, the
// outside peers (optim/pagmo/pagmo_peers.h); only in a build with
// -DSWARMCAP_WITH_PAGMO=ON (HavePagmo()).
// Throws UsageError for an unknown name, and for a pagmo name in a build
// without pagmo2 (the message says how to build it).
std::unique_ptr<Optimizer> MakeOptimizer(const std::string& name);

// Whether this build has the pagmo2 peers.
bool HavePagmo();
// "WHAT needs pagmo2: ..., configure with -DSWARMCAP_WITH_PAGMO=ON ...":
// the reason given for a pagmo name in a build without it.
std::string PagmoMissingMessage(const std::string& what);

}  // namespace swarmcap
