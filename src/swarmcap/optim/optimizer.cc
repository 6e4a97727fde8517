#include "swarmcap/optim/optimizer.h"

#include <cmath>

#include <fmt/core.h>

#include "swarmcap/optim/apso.h"
#include "swarmcap/optim/baselines.h"
#include "swarmcap/util/error.h"
#ifdef SWARMCAP_HAVE_PAGMO
#include "swarmcap/optim/pagmo/pagmo_peers.h"
#endif

namespace swarmcap {

bool SearchSpace::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  const Eigen::Index d = static_cast<Eigen::Index>(params.size());
  if (!center.allFinite()) return fail("center must be finite");
  if (sigma.size() != d) {
    return fail(fmt::format("sigma has {} entries, params {}", sigma.size(), d));
  }
  if (lower.size() != 0 && lower.size() != d) {
    return fail(fmt::format("lower has {} entries, params {}", lower.size(), d));
  }
  if (upper.size() != 0 && upper.size() != d) {
    return fail(fmt::format("upper has {} entries, params {}", upper.size(), d));
  }
  std::vector<bool> seen(center.size(), false);
  for (Eigen::Index k = 0; k < d; ++k) {
    const int p = params[k];
    if (p < 0 || p >= center.size()) {
      return fail(fmt::format("params[{}] = {} is outside [0, {})", k, p, center.size()));
    }
    if (seen[p]) return fail(fmt::format("parameter {} is listed twice", p));
    seen[p] = true;
    if (!(sigma[k] >= 0.0) || !std::isfinite(sigma[k])) {
      return fail(fmt::format("sigma[{}] must be finite and >= 0", k));
    }
    if (lower.size() && upper.size() && !(lower[k] <= upper[k])) {
      return fail(fmt::format("lower[{}] > upper[{}]", k, k));
    }
    if ((lower.size() && std::isnan(lower[k])) || (upper.size() && std::isnan(upper[k]))) {
      return fail(fmt::format("bound {} is NaN", k));
    }
  }
  return true;
}

bool OptimizerOptions::IsValid(std::string* error) const {
  auto fail = [&](const char* m) {
    if (error) *error = m;
    return false;
  };
  if (particles < 1) return fail("particles must be >= 1");
  if (iterations < 1) return fail("iterations must be >= 1");
  if (threads < 1) return fail("threads must be >= 1");
  return true;
}

bool HavePagmo() {
#ifdef SWARMCAP_HAVE_PAGMO
  return true;
#else
  return false;
#endif
}

std::string PagmoMissingMessage(const std::string& what) {
  return what +
         " needs pagmo2: this swarmcap was built without it (configure with -DSWARMCAP_WITH_PAGMO=ON; Debian "
         "package libpagmo-dev)";
}

std::unique_ptr<Optimizer> MakeOptimizer(const std::string& name) {
  if (name == "apso") return std::make_unique<AnnealedPsoOptimizer>();
  if (name == "pso") return std::make_unique<ClassicPsoOptimizer>();
  if (name == "pf") return std::make_unique<ParticleFilterOptimizer>();
  if (name == "apf") return std::make_unique<AnnealedParticleFilterOptimizer>();
  if (name == "pa") return std::make_unique<ParametricAnnealingOptimizer>();
  if (name == "pagmo-pso" || name == "pagmo-cmaes") {
#ifdef SWARMCAP_HAVE_PAGMO
    if (name == "pagmo-pso") return std::make_unique<PagmoPsoOptimizer>();
    return std::make_unique<PagmoCmaesOptimizer>();
#else
    throw UsageError(PagmoMissingMessage("optimizer '" + name + "'"));
#endif
  }
  throw UsageError(fmt::format(
      "unknown optimizer '{}' (expected apso, pso, pf, apf, pa, pagmo-pso or pagmo-cmaes)", name));
}

}  // namespace swarmcap
