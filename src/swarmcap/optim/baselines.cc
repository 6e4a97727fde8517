#include "swarmcap/optim/baselines.h"

#include <omp.h>

#include <Eigen/Cholesky>
#include <climits>
#include <cmath>
#include <limits>
#include <vector>

#include "swarmcap/optim/annealing.h"
#include "swarmcap/optim/apso.h"  // ZigguratNormal
#include "swarmcap/optim/first_failure.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/random.h"

namespace swarmcap {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Stream tags: the first key of every stream a baseline derives.
constexpr uint64_t kSample = 0x5341;    // particle draws, {kSample, layer, particle}
constexpr uint64_t kResample = 0x5253;  // systematic resampling, {kResample, layer}

void CheckArguments(const SearchSpace& space, const OptimizerOptions& options) {
  std::string error;
  SWARMCAP_CHECK_MSG(options.IsValid(&error), error);
  SWARMCAP_CHECK_MSG(space.IsValid(&error), error);
}

// The box on the searched parameters, as raw pointers.
struct Box {
  const double* lower = nullptr;  // null: unbounded below
  const double* upper = nullptr;
  explicit Box(const SearchSpace& space)
      : lower(space.lower.size() ? space.lower.data() : nullptr),
        upper(space.upper.size() ? space.upper.data() : nullptr) {}
  double Clamp(int k, double x) const {
    if (lower && x < lower[k]) return lower[k];
    if (upper && x > upper[k]) return upper[k];
    return x;
  }
};

// The center on the searched parameters, clamped into the box.
Eigen::VectorXd Start(const SearchSpace& space, const Box& box) {
  const int dims = static_cast<int>(space.params.size());
  Eigen::VectorXd start(dims);
  for (int k = 0; k < dims; ++k) start[k] = box.Clamp(k, space.center[space.params[k]]);
  return start;
}

// Fills and evaluates the columns of x (one particle each) with `threads`
// OpenMP threads: fill(i, thread, x_i) writes particle i, then the full
// vector (the center with the searched parameters replaced) is evaluated
// with that thread id. NaN costs become +infinity. `full` holds one full
// vector per thread (set to the center). Rethrows the objective's first
// exception after the loop.
template <typename Fill>
void FillAndEvaluate(Objective& objective, const SearchSpace& space, int threads, Eigen::MatrixXd* x,
                     std::vector<double>* costs, std::vector<Eigen::VectorXd>* full, const Fill& fill) {
  const int dims = static_cast<int>(x->rows());
  const int n = static_cast<int>(x->cols());
  const int* params = space.params.data();
  internal::FirstFailure failure;
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
    const int thread = omp_get_thread_num();
    Eigen::VectorXd& q = (*full)[thread];
#pragma omp for schedule(static)
    for (int i = 0; i < n; ++i) {
      if (failure.failed()) continue;
      double* xi = x->data() + static_cast<Eigen::Index>(i) * dims;
      fill(i, thread, xi);
      for (int k = 0; k < dims; ++k) q[params[k]] = xi[k];
      double cost;
      if (!failure.Evaluate(objective, q, thread, &cost)) continue;
      (*costs)[i] = std::isnan(cost) ? kInf : cost;
    }
  }
  failure.RethrowIfFailed();
}

double MinCost(const std::vector<double>& costs) {
  double m = kInf;
  for (double c : costs) m = c < m ? c : m;
  return m;
}

// sum_i w_i x_i over the columns, in particle order, as
// x_0 + sum_i w_i (x_i - x_0): a coordinate on which every particle agrees
// (sigma = 0) comes out exactly, whatever the rounding of sum_i w_i.
Eigen::VectorXd WeightedMean(const Eigen::MatrixXd& x, const std::vector<double>& w) {
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(x.rows());
  for (Eigen::Index i = 1; i < x.cols(); ++i) {
    if (w[i] != 0.0) mean += w[i] * (x.col(i) - x.col(0));
  }
  return mean + x.col(0);
}

// Systematic resampling of the columns of x into *out with the stream of
// `layer`.
void Resample(const Eigen::MatrixXd& x, const std::vector<double>& w, uint64_t seed, int layer,
              std::vector<int>* indices, Eigen::MatrixXd* out) {
  Rng rng(DeriveSeed(seed, {kResample, static_cast<uint64_t>(layer)}));
  SystematicResample(w, rng.Uniform(), indices);
  out->resize(x.rows(), x.cols());
  for (Eigen::Index k = 0; k < x.cols(); ++k) out->col(k) = x.col((*indices)[k]);
}

// Fills the summary around the output point `mean` (searched parameters):
// evaluates it once on thread 0.
OptimizerSummary Finish(Objective& objective, const SearchSpace& space, const Eigen::VectorXd& mean,
                        long evaluations, std::vector<double> best_per_layer) {
  OptimizerSummary summary;
  summary.best = space.center;
  for (size_t k = 0; k < space.params.size(); ++k) summary.best[space.params[k]] = mean[k];
  const double cost = objective.Evaluate(summary.best, 0);
  summary.best_cost = std::isnan(cost) ? kInf : cost;
  summary.evaluations = evaluations + 1;
  summary.best_cost_per_iteration = std::move(best_per_layer);
  return summary;
}

}  // namespace

namespace internal {

void KeptParticles::Clear() {
  params.clear();
  dim = 0;
  set.resize(0, 0);
}

bool KeptParticles::Fits(const SearchSpace& space, int n) const {
  return !params.empty() && params == space.params && dim == space.center.size() && set.cols() == n &&
         set.rows() == static_cast<Eigen::Index>(space.params.size());
}

void KeptParticles::MarkKept(const SearchSpace& space) {
  params = space.params;
  dim = space.center.size();
}

}  // namespace internal

// ---------------------------------------------------------------- pf

ParticleFilterOptimizer::ParticleFilterOptimizer(const ParticleFilterParams& params) : params_(params) {
  SWARMCAP_CHECK_MSG(params.temperature > 0.0 && std::isfinite(params.temperature),
                     "the PF temperature must be finite and > 0");
}

void ParticleFilterOptimizer::Reset() { kept_.Clear(); }

OptimizerSummary ParticleFilterOptimizer::Minimize(Objective& objective, const SearchSpace& space,
                                                   const OptimizerOptions& options) {
  CheckArguments(space, options);
  const long total = long{options.particles} * options.iterations;
  SWARMCAP_CHECK_MSG(total <= INT_MAX, "particles x iterations is too large for the PF");
  const int n = static_cast<int>(total);
  const int dims = static_cast<int>(space.params.size());
  const Box box(space);
  const Eigen::VectorXd start = Start(space, box);
  const double* sigma = space.sigma.data();
  const bool fresh = !kept_.Fits(space, n);
  try {
    Eigen::MatrixXd x(dims, n);
    std::vector<double> costs(n, kInf);
    std::vector<Eigen::VectorXd> full(options.threads, space.center);
    FillAndEvaluate(objective, space, options.threads, &x, &costs, &full, [&](int i, int, double* xi) {
      Rng rng(DeriveSeed(options.seed, {kSample, 0u, static_cast<uint64_t>(i)}));
      const double* base = fresh ? start.data() : kept_.set.data() + static_cast<Eigen::Index>(i) * dims;
      for (int k = 0; k < dims; ++k) xi[k] = box.Clamp(k, base[k] + sigma[k] * ZigguratNormal(rng));
    });
    std::vector<double> w;
    CostWeights(costs, 1.0 / params_.temperature, &w);
    const Eigen::VectorXd mean = WeightedMean(x, w);
    std::vector<int> indices;
    Resample(x, w, options.seed, 0, &indices, &kept_.set);
    kept_.MarkKept(space);
    return Finish(objective, space, mean, total, {MinCost(costs)});
  } catch (...) {
    Reset();
    throw;
  }
}

// ---------------------------------------------------------------- apf

AnnealedParticleFilterOptimizer::AnnealedParticleFilterOptimizer(const AnnealedParticleFilterParams& params)
    : params_(params) {
  SWARMCAP_CHECK_MSG(params.target_survival > 0.0 && params.target_survival < 1.0,
                     "the APF target survival rate must be in (0, 1)");
}

void AnnealedParticleFilterOptimizer::Reset() { kept_.Clear(); }

OptimizerSummary AnnealedParticleFilterOptimizer::Minimize(Objective& objective, const SearchSpace& space,
                                                           const OptimizerOptions& options) {
  CheckArguments(space, options);
  const int n = options.particles;
  const int layers = options.iterations;
  const int dims = static_cast<int>(space.params.size());
  const Box box(space);
  const Eigen::VectorXd start = Start(space, box);
  const double* sigma = space.sigma.data();
  const bool fresh = !params_.keep_particles || !kept_.Fits(space, n);
  try {
    Eigen::MatrixXd x(dims, n);
    Eigen::MatrixXd parents;  // the resampled set the next layer diffuses
    if (!fresh) parents = kept_.set;
    std::vector<double> costs(n, kInf), w;
    std::vector<int> indices;
    std::vector<Eigen::VectorXd> full(options.threads, space.center);
    std::vector<double> best_per_layer(layers, kInf);
    Eigen::VectorXd mean;
    double scale = 1.0;  // sigma_m / sigma
    double best = kInf;
    for (int m = 0; m < layers; ++m) {
      const bool from_start = fresh && m == 0;
      FillAndEvaluate(objective, space, options.threads, &x, &costs, &full, [&](int i, int, double* xi) {
        Rng rng(DeriveSeed(options.seed, {kSample, static_cast<uint64_t>(m), static_cast<uint64_t>(i)}));
        const double* base = from_start ? start.data() : parents.data() + static_cast<Eigen::Index>(i) * dims;
        for (int k = 0; k < dims; ++k) {
          xi[k] = box.Clamp(k, base[k] + scale * sigma[k] * ZigguratNormal(rng));
        }
      });
      best = std::min(best, MinCost(costs));
      best_per_layer[m] = best;
      const AnnealingExponent a = FindAnnealingExponent(costs, params_.target_survival);
      CostWeights(costs, a.beta, &w);
      if (m == layers - 1) mean = WeightedMean(x, w);
      Resample(x, w, options.seed, m, &indices, &parents);
      scale *= std::sqrt(a.survival);
    }
    if (params_.keep_particles) {
      kept_.set = std::move(parents);
      kept_.MarkKept(space);
    }
    return Finish(objective, space, mean, long{n} * layers, std::move(best_per_layer));
  } catch (...) {
    Reset();
    throw;
  }
}

// ---------------------------------------------------------------- pa

ParametricAnnealingOptimizer::ParametricAnnealingOptimizer(const ParametricAnnealingParams& params)
    : params_(params) {
  SWARMCAP_CHECK_MSG(params.target_survival > 0.0 && params.target_survival < 1.0,
                     "the PA target survival rate must be in (0, 1)");
  SWARMCAP_CHECK_MSG(params.ridge > 0.0 && params.ridge <= 1.0, "the PA ridge must be in (0, 1]");
}

OptimizerSummary ParametricAnnealingOptimizer::Minimize(Objective& objective, const SearchSpace& space,
                                                        const OptimizerOptions& options) {
  CheckArguments(space, options);
  const int n = options.particles;
  const int layers = options.iterations;
  const int dims = static_cast<int>(space.params.size());
  const Box box(space);
  const Eigen::VectorXd start = Start(space, box);
  const double* sigma = space.sigma.data();
  // The moving parameters (sigma > 0); the fit works on (x - mu) / sigma.
  std::vector<int> active;
  for (int k = 0; k < dims; ++k) {
    if (sigma[k] > 0.0) active.push_back(k);
  }
  const int na = static_cast<int>(active.size());

  Eigen::MatrixXd x(dims, n);
  std::vector<double> costs(n, kInf), w;
  std::vector<Eigen::VectorXd> full(options.threads, space.center);
  std::vector<Eigen::VectorXd> z(options.threads, Eigen::VectorXd(na));
  std::vector<Eigen::VectorXd> y(options.threads, Eigen::VectorXd(na));
  std::vector<double> best_per_layer(layers, kInf);
  Eigen::VectorXd mu = start;
  Eigen::MatrixXd chol = Eigen::MatrixXd::Identity(na, na);  // of the scaled covariance
  Eigen::MatrixXd cov(na, na);
  Eigen::MatrixXd dev(na, n);
  double best = kInf;
  for (int m = 0; m < layers; ++m) {
    FillAndEvaluate(objective, space, options.threads, &x, &costs, &full, [&](int i, int thread, double* xi) {
      Rng rng(DeriveSeed(options.seed, {kSample, static_cast<uint64_t>(m), static_cast<uint64_t>(i)}));
      Eigen::VectorXd& zi = z[thread];
      Eigen::VectorXd& yi = y[thread];
      for (int a = 0; a < na; ++a) zi[a] = ZigguratNormal(rng);
      yi.noalias() = chol.triangularView<Eigen::Lower>() * zi;
      for (int k = 0; k < dims; ++k) xi[k] = mu[k];  // sigma = 0: stays at the (clamped) center
      for (int a = 0; a < na; ++a) {
        const int k = active[a];
        xi[k] = box.Clamp(k, mu[k] + sigma[k] * yi[a]);
      }
    });
    best = std::min(best, MinCost(costs));
    best_per_layer[m] = best;
    const AnnealingExponent e = FindAnnealingExponent(costs, params_.target_survival);
    CostWeights(costs, e.beta, &w);
    // The weighted Gaussian.
    const Eigen::VectorXd new_mu = WeightedMean(x, w);
    double sum_w2 = 0.0;
    for (double wi : w) sum_w2 += wi * wi;
    // Columns sqrt(w_i) (x_i - mu) / sigma; cov = dev dev^T (a single-threaded
    // rank update, lower triangle).
    cov.setZero();
    const double denom = 1.0 - sum_w2;
    if (denom > 1e-12) {
      for (int i = 0; i < n; ++i) {
        const double r = std::sqrt(w[i] / denom);
        for (int a = 0; a < na; ++a) dev(a, i) = r * (x(active[a], i) - new_mu[active[a]]) / sigma[active[a]];
      }
      cov.selfadjointView<Eigen::Lower>().rankUpdate(dev);
    }
    for (int a = 0; a < na; ++a) {
      cov(a, a) += params_.ridge;
      for (int b = 0; b < a; ++b) cov(b, a) = cov(a, b);
    }
    Eigen::LLT<Eigen::MatrixXd> llt(cov);
    if (llt.info() == Eigen::Success) {
      chol = llt.matrixL();
    } else {  // not positive definite by rounding: keep the variances only
      chol.setZero();
      for (int a = 0; a < na; ++a) chol(a, a) = std::sqrt(std::max(cov(a, a), params_.ridge));
    }
    mu = new_mu;
  }
  return Finish(objective, space, mu, long{n} * layers, std::move(best_per_layer));
}

}  // namespace swarmcap
