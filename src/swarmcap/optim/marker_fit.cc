#include "swarmcap/optim/marker_fit.h"

#include <cmath>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/SVD>

#include "swarmcap/body/kinematics.h"
#include "swarmcap/geometry/rotation.h"
#include "swarmcap/util/error.h"

namespace swarmcap {

bool MarkerFitOptions::IsValid(std::string* error) const {
  auto fail = [&](const char* m) {
    if (error) *error = m;
    return false;
  };
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (!(initial_lambda > 0.0)) return fail("initial_lambda must be > 0");
  if (!(function_tolerance >= 0.0)) return fail("function_tolerance must be >= 0");
  if (!(prior_weight >= 0.0)) return fail("prior_weight must be >= 0");
  return true;
}

namespace {

// Residuals and cost of the markers that have a finite target.
double MarkerCost(const BodyData& data, const Eigen::Matrix3Xd& target, const std::vector<int>& used) {
  double c = 0.0;
  for (int m : used) c += (data.markers.col(m) - target.col(m)).squaredNorm();
  return c;
}

}  // namespace

MarkerFitSummary FitPoseToMarkers(const BodyModel& model, const Eigen::Matrix3Xd& target,
                                  const MarkerFitOptions& options, Eigen::VectorXd* q,
                                  BodyData* data) {
  std::string error;
  SWARMCAP_CHECK_MSG(options.IsValid(&error), error);
  SWARMCAP_CHECK(target.cols() == model.num_markers());
  SWARMCAP_CHECK(q->size() == kNumBodyParams);
  model.Check(*data);
  MarkerFitSummary summary;
  std::vector<int> used;
  for (int m = 0; m < model.num_markers(); ++m) {
    if (target.col(m).allFinite()) used.push_back(m);
  }
  summary.markers_used = static_cast<int>(used.size());
  ForwardKinematics(model, *q, data);
  if (used.empty()) {
    summary.message = "no finite target marker";
    return summary;
  }
  const Eigen::VectorXd q0 = *q;
  const double w2 = options.prior_weight * options.prior_weight;
  auto total_cost = [&](const Eigen::VectorXd& qq) {
    return MarkerCost(*data, target, used) + w2 * (qq - q0).squaredNorm();
  };
  double cost = total_cost(*q);
  summary.initial_rms_m = std::sqrt(MarkerCost(*data, target, used) / used.size());
  double lambda = options.initial_lambda;
  Eigen::MatrixXd jac(3 * model.num_markers(), kNumBodyParams);
  Eigen::MatrixXd jtj(kNumBodyParams, kNumBodyParams);
  Eigen::VectorXd jtr(kNumBodyParams), step(kNumBodyParams), trial(kNumBodyParams);
  BodyData trial_data(model);
  int it = 0;
  for (; it < options.max_iterations; ++it) {
    MarkerJacobian(model, *data, &jac);
    jtj.setZero();
    jtr.setZero();
    for (int m : used) {
      const auto jm = jac.middleRows<3>(3 * m);
      jtj.noalias() += jm.transpose() * jm;
      jtr.noalias() += jm.transpose() * (data->markers.col(m) - target.col(m));
    }
    jtj.diagonal().array() += w2;
    jtr += w2 * (*q - q0);
    bool improved = false;
    for (int tries = 0; tries < 12; ++tries) {
      Eigen::MatrixXd a = jtj;
      a.diagonal() += lambda * jtj.diagonal().cwiseMax(1e-9);
      step = a.ldlt().solve(-jtr);
      trial = *q + step;
      ForwardKinematics(model, trial, &trial_data);
      const double new_cost = MarkerCost(trial_data, target, used) + w2 * (trial - q0).squaredNorm();
      if (std::isfinite(new_cost) && new_cost < cost) {
        const double rel = (cost - new_cost) / std::max(cost, 1e-300);
        *q = trial;
        *data = trial_data;
        cost = new_cost;
        lambda = std::max(lambda / 3.0, 1e-12);
        improved = true;
        if (rel < options.function_tolerance) {
          summary.converged = true;
        }
        break;
      }
      lambda *= 4.0;
    }
    if (!improved) {
      summary.converged = true;  // no step lowers the cost: a local minimum
      break;
    }
    if (summary.converged) break;
  }
  summary.iterations = it + (summary.converged ? 1 : 0);
  if (summary.iterations > options.max_iterations) summary.iterations = options.max_iterations;
  summary.final_rms_m = std::sqrt(MarkerCost(*data, target, used) / used.size());
  summary.message = summary.converged ? "converged" : "iteration limit reached";
  (void)total_cost;
  return summary;
}

Eigen::VectorXd InitialPoseFromMarkers(const BodyModel& model, const Eigen::Matrix3Xd& target) {
  SWARMCAP_CHECK(target.cols() == model.num_markers());
  Eigen::VectorXd q = model.RestPose();
  BodyData data(model);
  ForwardKinematics(model, q, &data);
  std::vector<int> used;
  if (model.builtin_markers()) {
    const int torso[] = {MarkerIndex("pelvis"), MarkerIndex("neck"), MarkerIndex("l_shoulder"),
                         MarkerIndex("r_shoulder"), MarkerIndex("l_hip"), MarkerIndex("r_hip")};
    for (int m : torso) {
      if (m >= 0 && target.col(m).allFinite()) used.push_back(m);
    }
  } else {
    // A subject's markers: those riding on the root (the pelvis), rigid
    // with it; with fewer than 3 recorded, also those of the joints that
    // hang from the root (hips, shoulders, neck).
    for (int m = 0; m < model.num_markers(); ++m) {
      if (model.marker_joint(m) == kRootJoint && target.col(m).allFinite()) used.push_back(m);
    }
    if (used.size() < 3) {
      for (int m = 0; m < model.num_markers(); ++m) {
        const int j = model.marker_joint(m);
        if (j != kRootJoint && model.parent(j) == kRootJoint && target.col(m).allFinite()) used.push_back(m);
      }
    }
  }
  if (used.size() < 3) return q;
  Eigen::Vector3d mean_src = Eigen::Vector3d::Zero(), mean_dst = Eigen::Vector3d::Zero();
  for (int m : used) {
    mean_src += data.markers.col(m);
    mean_dst += target.col(m);
  }
  mean_src /= used.size();
  mean_dst /= used.size();
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int m : used) cov += (target.col(m) - mean_dst) * (data.markers.col(m) - mean_src).transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) d(2, 2) = -1.0;
  const Eigen::Matrix3d r = svd.matrixU() * d * svd.matrixV().transpose();
  // World rotation r about the rest pose: the root's Euler part becomes r
  // times its rest value (identity), its origin moves accordingly.
  const Eigen::Vector3d origin = data.joint_origin[kRootJoint];
  const Eigen::Vector3d new_origin = mean_dst + r * (origin - mean_src);
  const int order[3] = {1, 0, 2};
  double a[3];
  MatrixToEuler(r, order, a);
  q[0] = new_origin.x();
  q[1] = new_origin.y();
  q[2] = new_origin.z();
  q[3] = a[0];
  q[4] = a[1];
  q[5] = a[2];
  return q;
}

}  // namespace swarmcap
