#include "swarmcap/track/refine.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include <Eigen/Cholesky>

#include "swarmcap/body/kinematics.h"
#include "swarmcap/smooth/reprojection.h"
#include "swarmcap/util/error.h"

namespace swarmcap {

bool RefineOptions::IsValid(std::string* error) const {
  auto fail = [&](const char* m) {
    if (error) *error = m;
    return false;
  };
  if (max_iterations < 1) return fail("refine: max_iterations must be >= 1");
  if (!(gate_px > 0.0)) return fail("refine: gate_px must be > 0");
  if (!(huber_px > 0.0)) return fail("refine: huber_px must be > 0");
  if (!(prior_weight >= 0.0)) return fail("refine: prior_weight must be >= 0");
  if (min_views < 1) return fail("refine: min_views must be >= 1");
  return true;
}

namespace {

using Pair = RefinePair;

void Associate(const FrameObservations& obs, const BodyData& data, const RefineOptions& o,
               std::vector<Pair>* pairs) {
  pairs->clear();
  for (int m = 0; m < static_cast<int>(data.markers.cols()); ++m) {
    const size_t first = pairs->size();
    for (int v = 0; v < obs.num_views(); ++v) {
      Eigen::Vector2d px;
      if (!obs.projector(v).Project(data.markers.col(m), &px)) continue;
      double d2;
      const int k = obs.NearestWithin(v, px, o.gate_px, &d2);
      if (k >= 0) pairs->push_back({m, v, obs.undistorted(v).col(k)});
    }
    if (static_cast<int>(pairs->size() - first) < o.min_views) pairs->resize(first);
  }
}

// Cauchy kernel: rho(r) = h^2 log(1 + r^2 / h^2); its IRLS weight
// 1 / (1 + r^2 / h^2) lets a wrong association fade out instead of pulling.
double RobustCost(double r2, double h) { return h * h * std::log1p(r2 / (h * h)); }

// Robust cost of the pairs at the pose in `data`, plus the prior.
double Cost(const FrameObservations& obs, const BodyData& data, const std::vector<Pair>& pairs,
            const RefineOptions& o) {
  double c = 0.0;
  for (const Pair& p : pairs) {
    Eigen::Vector2d px;
    if (!obs.projector(p.view).Project(data.markers.col(p.marker), &px)) {
      c += RobustCost(o.gate_px * o.gate_px, o.huber_px);
      continue;
    }
    c += RobustCost((px - p.detection).squaredNorm(), o.huber_px);
  }
  return c;
}

double Rms(const FrameObservations& obs, const BodyData& data, const std::vector<Pair>& pairs) {
  if (pairs.empty()) return 0.0;
  double s = 0.0;
  for (const Pair& p : pairs) {
    Eigen::Vector2d px;
    if (obs.projector(p.view).Project(data.markers.col(p.marker), &px)) s += (px - p.detection).squaredNorm();
  }
  return std::sqrt(s / pairs.size());
}

// The parameters that move marker m (the root's 6 and 3 per joint on its
// chain to the root): the only nonzero columns of its Jacobian rows.
struct MarkerParams {
  std::vector<std::array<int, kNumBodyParams>> params;
  std::vector<int> count;
  explicit MarkerParams(const BodyModel& model)
      : params(model.num_markers()), count(model.num_markers(), 0) {
    for (int m = 0; m < model.num_markers(); ++m) {
      int n = 0;
      for (int j = model.marker_joint(m); j >= 0; j = model.parent(j)) {
        const int first = FirstParam(j), last = j == 0 ? 6 : FirstParam(j) + 3;
        for (int i = first; i < last; ++i) params[m][n++] = i;
      }
      std::sort(params[m].begin(), params[m].begin() + n);
      count[m] = n;
    }
  }
};

// The LM of RefinePose and RefinePoseToPairs: `associate` (when set)
// redoes *pairs after every accepted step.
RefineSummary Minimize(const BodyModel& model, const FrameObservations& obs, const RefineOptions& options,
                       bool associate, std::vector<Pair>* pairs_in, Eigen::VectorXd* q, BodyData* data) {
  std::vector<Pair>& pairs = *pairs_in;
  RefineSummary summary;
  summary.initial_rms_px = Rms(obs, *data, pairs);
  summary.pairs = static_cast<int>(pairs.size());
  if (pairs.empty()) return summary;

  const Eigen::VectorXd q0 = *q;
  const double w2 = options.prior_weight * options.prior_weight;
  Eigen::MatrixXd jac(3 * model.num_markers(), kNumBodyParams);
  Eigen::MatrixXd jtj(kNumBodyParams, kNumBodyParams);
  Eigen::VectorXd jtr(kNumBodyParams), step(kNumBodyParams), trial(kNumBodyParams);
  const MarkerParams marker_params(model);
  double jp0[kNumBodyParams], jp1[kNumBodyParams];
  BodyData trial_data(model);
  double lambda = 1e-3;
  double cost = Cost(obs, *data, pairs, options) + w2 * (*q - q0).squaredNorm();
  for (int it = 0; it < options.max_iterations; ++it) {
    MarkerJacobian(model, *data, &jac);
    jtj.setZero();
    jtr.setZero();
    for (const Pair& p : pairs) {
      Eigen::Vector2d px;
      Eigen::Matrix<double, 2, 3> jproj;
      if (!ProjectUndistortedWithJacobian(obs.projector(p.view), data->markers.col(p.marker), &px, &jproj)) continue;
      const Eigen::Vector2d r = px - p.detection;
      const double w = 1.0 / (1.0 + r.squaredNorm() / (options.huber_px * options.huber_px));  // IRLS weight
      // w J_p^T J_p and w J_p^T r over the marker's nonzero columns only
      // (J_p = jproj * the marker's Jacobian rows; the other columns are 0).
      const int n = marker_params.count[p.marker];
      const int* cols = marker_params.params[p.marker].data();
      const auto rows = jac.middleRows<3>(3 * p.marker);
      for (int a = 0; a < n; ++a) {
        const auto c = rows.col(cols[a]);
        jp0[a] = jproj(0, 0) * c[0] + jproj(0, 1) * c[1] + jproj(0, 2) * c[2];
        jp1[a] = jproj(1, 0) * c[0] + jproj(1, 1) * c[1] + jproj(1, 2) * c[2];
      }
      for (int a = 0; a < n; ++a) {
        const double wa0 = w * jp0[a], wa1 = w * jp1[a];
        double* col = jtj.col(cols[a]).data();
        for (int b = 0; b < n; ++b) col[cols[b]] += wa0 * jp0[b] + wa1 * jp1[b];
        jtr[cols[a]] += wa0 * r[0] + wa1 * r[1];
      }
    }
    jtj.diagonal().array() += w2;
    jtr += w2 * (*q - q0);
    bool improved = false;
    for (int tries = 0; tries < 8; ++tries) {
      Eigen::MatrixXd a = jtj;
      a.diagonal() += lambda * jtj.diagonal().cwiseMax(1e-9);
      step = a.ldlt().solve(-jtr);
      trial = *q + step;
      ForwardKinematics(model, trial, &trial_data);
      const double new_cost = Cost(obs, trial_data, pairs, options) + w2 * (trial - q0).squaredNorm();
      if (std::isfinite(new_cost) && new_cost < cost) {
        *q = trial;
        *data = trial_data;
        lambda = std::max(lambda / 3.0, 1e-9);
        improved = true;
        break;
      }
      lambda *= 4.0;
    }
    summary.iterations = it + 1;
    if (!improved) break;
    // Re-associate at the new pose and continue from its cost.
    if (associate) Associate(obs, *data, options, &pairs);
    if (pairs.empty()) break;
    const double before = cost;
    cost = Cost(obs, *data, pairs, options) + w2 * (*q - q0).squaredNorm();
    if (std::abs(before - cost) <= 1e-12 * std::max(1.0, before) && step.norm() < 1e-10) break;
  }
  summary.pairs = static_cast<int>(pairs.size());
  summary.final_rms_px = Rms(obs, *data, pairs);
  return summary;
}

}  // namespace

RefineSummary RefinePose(const BodyModel& model, const FrameObservations& obs, const RefineOptions& options,
                         Eigen::VectorXd* q, BodyData* data) {
  std::string error;
  SWARMCAP_CHECK_MSG(options.IsValid(&error), error);
  model.Check(*data);
  ForwardKinematics(model, *q, data);
  std::vector<Pair> pairs;
  pairs.reserve(model.num_markers() * obs.num_views());
  Associate(obs, *data, options, &pairs);
  return Minimize(model, obs, options, true, &pairs, q, data);
}

RefineSummary RefinePoseToPairs(const BodyModel& model, const FrameObservations& obs, const RefineOptions& options,
                                const std::vector<RefinePair>& pairs, Eigen::VectorXd* q, BodyData* data) {
  std::string error;
  SWARMCAP_CHECK_MSG(options.IsValid(&error), error);
  model.Check(*data);
  for (const RefinePair& p : pairs) SWARMCAP_CHECK(p.marker >= 0 && p.marker < model.num_markers() && p.view >= 0 && p.view < obs.num_views());
  ForwardKinematics(model, *q, data);
  std::vector<Pair> fixed = pairs;
  return Minimize(model, obs, options, false, &fixed, q, data);
}

}  // namespace swarmcap
