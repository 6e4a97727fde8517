// A naive scalar evaluation of the tracker's fitness, written plainly as a
// yardstick for the tracker's hot path (issue 13: the tracker should be at
// least 10x faster per frame than this code doing the same evaluations).
//
// Per pose: full forward kinematics with one rotation matrix per Euler
// factor (Eigen::AngleAxisd, std::sin / std::cos), every marker projected
// into every view through P = K [R | t], the nearest detection found by a
// brute-force scan of the view's undistorted detections, the robust
// kernel log(1 + d^2 / c^2) by std::log1p (a miss outside the gate costs
// rho(gate) / c^2), and with a point prior every triangulated point
// compared with every marker. No cache, no grid, no partial kinematics.
// It gives the tracker's cost (Tracker::Cost) up to rounding; the bench
// checks that.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "swarmcap/body/body_model.h"
#include "swarmcap/likelihood/likelihood.h"

namespace swarmcap::bench {

struct NaiveFitness {
  const BodyModel* model = nullptr;
  const FrameObservations* obs = nullptr;
  double gate_px = 25.0;
  double kernel_scale_px = 5.0;
  // The point prior (weight 0: none).
  Eigen::Matrix3Xd prior_points;
  double prior_scale_m = 0.02;
  double prior_weight = 0.0;
  double prior_full_points = 10.0;

  double operator()(const Eigen::VectorXd& q) const {
    // Forward kinematics.
    std::array<Eigen::Matrix3d, kNumModelJoints> rot;
    std::array<Eigen::Vector3d, kNumModelJoints> origin;
    for (int k = 0; k < kNumModelJoints; ++k) {
      Eigen::Matrix3d r;
      const double* angles;
      if (k == 0) {
        origin[0] = q.head<3>();
        r.setIdentity();
        angles = q.data() + 3;
      } else {
        const int p = model->parent(k);
        origin[k] = origin[p] + rot[p] * model->euler_offset(k);
        r = rot[p] * model->euler_pre(k);
        angles = q.data() + FirstParam(k);
      }
      for (int f = 0; f < 3; ++f) {
        const int axis = model->axis_order(k)[f];
        r = r * Eigen::AngleAxisd(angles[f], Eigen::Vector3d::Unit(axis)).toRotationMatrix();
      }
      rot[k] = r;
    }
    Eigen::Matrix<double, 3, kNumMarkers> markers;
    for (int m = 0; m < kNumMarkers; ++m) {
      const int k = model->marker_joint(m);
      markers.col(m) = rot[k] * model->euler_marker_point(m) + origin[k];
    }
    // The robust likelihood.
    const double c2 = kernel_scale_px * kernel_scale_px;
    const double miss = std::log1p(gate_px * gate_px / c2);
    const int views = obs->num_views();
    double cost = 0.0;
    for (int m = 0; m < kNumMarkers; ++m) {
      double score = 0.0;
      for (int v = 0; v < views; ++v) {
        const std::array<double, 12>& p = obs->projection(v);
        const Eigen::Vector3d x = markers.col(m);
        const double z = p[8] * x[0] + p[9] * x[1] + p[10] * x[2] + p[11];
        double best = std::numeric_limits<double>::infinity();
        if (z > kMinDepthM) {
          const double u = (p[0] * x[0] + p[1] * x[1] + p[2] * x[2] + p[3]) / z;
          const double w = (p[4] * x[0] + p[5] * x[1] + p[6] * x[2] + p[7]) / z;
          const Eigen::Matrix2Xd& d = obs->undistorted(v);
          for (Eigen::Index i = 0; i < d.cols(); ++i) {
            const double du = d(0, i) - u, dw = d(1, i) - w;
            best = std::min(best, du * du + dw * dw);
          }
        }
        score += best <= gate_px * gate_px ? std::log1p(best / c2) : miss;
      }
      cost += score / views;
    }
    cost /= kNumMarkers;
    // The point prior.
    if (prior_weight > 0.0 && prior_points.cols() > 0) {
      double sum = 0.0;
      for (Eigen::Index i = 0; i < prior_points.cols(); ++i) {
        double best = std::numeric_limits<double>::infinity();
        for (int m = 0; m < kNumMarkers; ++m) best = std::min(best, (markers.col(m) - prior_points.col(i)).squaredNorm());
        sum += std::log1p(best / (prior_scale_m * prior_scale_m));
      }
      cost += prior_weight * sum / std::max(static_cast<double>(prior_points.cols()), prior_full_points);
    }
    return cost;
  }
};

}  // namespace swarmcap::bench
