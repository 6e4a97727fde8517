#include "swarmcap/optim/pagmo/pagmo_peers.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <utility>
#include <vector>

#include <fmt/core.h>
#include <pagmo/algorithm.hpp>
#include <pagmo/algorithms/cmaes.hpp>
#include <pagmo/algorithms/pso.hpp>
#include <pagmo/population.hpp>
#include <pagmo/problem.hpp>
#include <pagmo/types.hpp>

#include "swarmcap/optim/apso.h"  // ZigguratNormal
#include "swarmcap/util/error.h"
#include "swarmcap/util/random.h"

namespace swarmcap {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr uint64_t kPagmoStream = 0x5047;  // the stream pagmo's seed is drawn from

// Everything one Minimize() call shares between its pagmo problem (which
// pagmo copies) and the wrapper: the mapping z -> x and the record of
// every evaluation.
struct Session {
  Objective* objective = nullptr;
  Eigen::VectorXd center;            // space.center with the searched parameters clamped into their limits
  Eigen::VectorXd full;              // the full vector evaluated: the clamped center + the moved parameters
  std::vector<int> index;            // per pagmo coordinate: the parameter of x it moves
  std::vector<double> origin, unit;  // x = origin + unit * z on that parameter
  std::vector<double> lower, upper;  // the box in z
  std::vector<double> costs;         // every cost evaluated, in order (NaN as +inf)
  long best_evaluation = -1;         // index into costs of the lowest (earliest on a tie)
  Eigen::VectorXd best;              // the full vector of that evaluation

  double Evaluate(const pagmo::vector_double& z) {
    for (size_t j = 0; j < index.size(); ++j) full[index[j]] = origin[j] + unit[j] * z[j];
    double cost = objective->Evaluate(full, 0);
    if (std::isnan(cost)) cost = kInf;
    costs.push_back(cost);
    if (best_evaluation < 0 || cost < costs[best_evaluation]) {
      best_evaluation = static_cast<long>(costs.size()) - 1;
      best = full;
    }
    return cost;
  }
};

// pagmo's user-defined problem: default-constructible and copyable, as
// pagmo requires; the copies share one Session.
struct PagmoProblem {
  std::shared_ptr<Session> session;
  pagmo::vector_double fitness(const pagmo::vector_double& z) const { return {session->Evaluate(z)}; }
  std::pair<pagmo::vector_double, pagmo::vector_double> get_bounds() const {
    return {session->lower, session->upper};
  }
  std::string get_name() const { return "swarmcap objective"; }
};

// The peers' parameters are checked once, by their constructors.
void CheckArguments(const SearchSpace& space, const OptimizerOptions& options) {
  std::string error;
  SWARMCAP_CHECK_MSG(options.IsValid(&error), error);
  SWARMCAP_CHECK_MSG(space.IsValid(&error), error);
}

// The limits of searched parameter k (infinite where none is given).
std::pair<double, double> Limits(const SearchSpace& space, size_t k) {
  return {space.lower.size() ? space.lower[k] : -kInf, space.upper.size() ? space.upper[k] : kInf};
}

// Sets up the session for this search: the clamped center, the moved
// coordinates and their box.
std::shared_ptr<Session> MakeSession(Objective& objective, const SearchSpace& space,
                                     const PagmoPeerParams& peer) {
  auto s = std::make_shared<Session>();
  s->objective = &objective;
  s->center = space.center;
  for (size_t k = 0; k < space.params.size(); ++k) {
    const int p = space.params[k];
    const auto [lo, hi] = Limits(space, k);
    const double c = std::clamp(space.center[p], lo, hi);
    s->center[p] = c;
    const double sd = space.sigma[k];
    if (!(sd > 0.0) || !(lo < hi)) continue;  // stays at c
    s->index.push_back(p);
    s->origin.push_back(c);
    s->unit.push_back(sd);
    s->lower.push_back(std::max(-peer.box_sigmas, (lo - c) / sd));
    s->upper.push_back(std::min(peer.box_sigmas, (hi - c) / sd));
  }
  s->full = s->center;
  return s;
}

// apso's iteration-0 particle i in z (see the header), clamped into the box.
pagmo::vector_double StartIndividual(const SearchSpace& space, const Session& s, const OptimizerOptions& options,
                                     int i) {
  const int dims = static_cast<int>(space.params.size());
  // Draw the searched parameters exactly as apso does (one normal per
  // searched parameter, in order, also for those pagmo does not move),
  // from the clamped center.
  std::vector<double> x(dims);
  for (int k = 0; k < dims; ++k) x[k] = s.center[space.params[k]];
  if (!(i == 0 && options.include_center)) {
    Rng rng(DeriveSeed(options.seed, {0u, static_cast<uint64_t>(i)}));
    for (int k = 0; k < dims; ++k) {
      const auto [lo, hi] = Limits(space, k);
      x[k] = std::clamp(x[k] + space.sigma[k] * ZigguratNormal(rng), lo, hi);
    }
  }
  pagmo::vector_double z;
  z.reserve(s.index.size());
  size_t j = 0;
  for (int k = 0; k < dims && j < s.index.size(); ++k) {
    if (space.params[k] != s.index[j]) continue;
    z.push_back(std::clamp((x[k] - s.origin[j]) / s.unit[j], s.lower[j], s.upper[j]));
    ++j;
  }
  return z;
}

unsigned PagmoSeed(uint64_t seed) { return static_cast<unsigned>(DeriveSeed(seed, {kPagmoStream}) & 0xffffffffULL); }

// Runs `algorithm` (null: none) on a start population of `size` in
// session `s` (MakeSession) and fills the summary from the session's
// record; best_cost_per_iteration gets an entry after the start population
// and after every further `size` evaluations (a generation of either
// algorithm), and one for a remainder.
template <typename Algorithm>
OptimizerSummary Run(const std::shared_ptr<Session>& s, const SearchSpace& space, const OptimizerOptions& options,
                     int size, const Algorithm* algorithm) {
  OptimizerSummary summary;
  if (s->index.empty()) {
    // Nothing moves: the clamped center is the answer.
    summary.best_cost = s->Evaluate({});
    summary.best = s->full;
    summary.evaluations = 1;
    summary.best_cost_per_iteration = {summary.best_cost};
    return summary;
  }
  pagmo::problem problem{PagmoProblem{s}};
  pagmo::population pop{problem, 0u, PagmoSeed(options.seed)};
  for (int i = 0; i < size; ++i) pop.push_back(StartIndividual(space, *s, options, i));
  if (algorithm != nullptr) pop = algorithm->evolve(pop);

  summary.best = s->best;
  summary.best_cost = s->costs[s->best_evaluation];
  summary.evaluations = static_cast<long>(s->costs.size());
  double running = kInf;
  long recorded = 0;  // evaluations covered by best_cost_per_iteration
  for (long e = 0; e < summary.evaluations; ++e) {
    running = std::min(running, s->costs[e]);
    const long done = e + 1;
    if (done % size == 0) {
      summary.best_cost_per_iteration.push_back(running);
      recorded = done;
    }
  }
  if (recorded != summary.evaluations) summary.best_cost_per_iteration.push_back(running);
  return summary;
}

}  // namespace

bool PagmoPeerParams::IsValid(std::string* error) const {
  if (!(box_sigmas > 0.0) || !std::isfinite(box_sigmas)) {
    if (error) *error = "box_sigmas must be finite and > 0";
    return false;
  }
  return true;
}

bool PagmoCmaesParams::IsValid(std::string* error) const {
  if (!peer.IsValid(error)) return false;
  if (population != 0 && population < 5) {
    if (error) *error = fmt::format("population must be 0 (automatic) or >= 5, got {}", population);
    return false;
  }
  return true;
}

PagmoPsoOptimizer::PagmoPsoOptimizer(const PagmoPeerParams& params) : params_(params) {
  std::string error;
  if (!params_.IsValid(&error)) throw UsageError("pagmo-pso: " + error);
}

OptimizerSummary PagmoPsoOptimizer::Minimize(Objective& objective, const SearchSpace& space,
                                             const OptimizerOptions& options) {
  CheckArguments(space, options);
  const unsigned generations = static_cast<unsigned>(options.iterations - 1);
  // pagmo's defaults apart from the generations and the seed.
  const pagmo::pso pso(generations, 0.7298, 2.05, 2.05, 0.5, 5u, 2u, 4u, false, PagmoSeed(options.seed));
  return Run(MakeSession(objective, space, params_), space, options, options.particles,
             generations > 0 ? &pso : nullptr);
}

PagmoCmaesOptimizer::PagmoCmaesOptimizer(const PagmoCmaesParams& params) : params_(params) {
  std::string error;
  if (!params_.IsValid(&error)) throw UsageError("pagmo-cmaes: " + error);
}

int PagmoCmaesOptimizer::PopulationSize(int population, int n, long budget) {
  if (population > 0) return population;
  const int base = std::max(5, 4 + static_cast<int>(std::floor(3.0 * std::log(std::max(1, n)))));
  for (int lambda = base; lambda <= 2 * base; ++lambda) {
    if (budget % lambda == 0) return lambda;
  }
  return base;
}

OptimizerSummary PagmoCmaesOptimizer::Minimize(Objective& objective, const SearchSpace& space,
                                               const OptimizerOptions& options) {
  CheckArguments(space, options);
  const long budget = static_cast<long>(options.particles) * options.iterations;
  const std::shared_ptr<Session> s = MakeSession(objective, space, params_.peer);
  const int lambda = PopulationSize(params_.population, static_cast<int>(s->index.size()), budget);
  const long generations = budget / lambda - 1;
  if (generations <= 0) {
    // No generation fits: the whole budget is the start population.
    return Run<pagmo::cmaes>(s, space, options, static_cast<int>(budget), nullptr);
  }
  const double sigma0 = 1.0 / (2.0 * params_.peer.box_sigmas);
  const pagmo::cmaes cmaes(static_cast<unsigned>(generations), -1, -1, -1, -1, sigma0, 0.0, 0.0, false, true,
                           PagmoSeed(options.seed));
  return Run(s, space, options, lambda, &cmaes);
}

}  // namespace swarmcap
