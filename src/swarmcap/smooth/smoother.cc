#include "swarmcap/smooth/smoother.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>

#include <ceres/ceres.h>

#include "swarmcap/body/kinematics.h"
#include "swarmcap/smooth/reprojection.h"
#include "swarmcap/util/error.h"

namespace swarmcap {

bool SmootherOptions::IsValid(std::string* error) const {
  auto fail = [&](const char* m) {
    if (error) *error = m;
    return false;
  };
  if (lag < 1) return fail("smooth: lag must be >= 1");
  if (!(gate_px > 0.0) || !std::isfinite(gate_px)) return fail("smooth: gate_px must be > 0");
  if (!(kernel_px > 0.0) || !std::isfinite(kernel_px)) return fail("smooth: kernel_px must be > 0");
  if (min_views < 1) return fail("smooth: min_views must be >= 1");
  for (double w : {velocity_weight_translation, velocity_weight_root_rotation, velocity_weight_joint}) {
    if (!(w >= 0.0) || !std::isfinite(w)) return fail("smooth: velocity weights must be >= 0");
  }
  if (!(anchor_weight >= 0.0) || !std::isfinite(anchor_weight)) return fail("smooth: anchor_weight must be >= 0");
  if (offline_window < 3) return fail("smooth: offline_window must be >= 3");
  if (offline_margin < 0 || offline_margin >= offline_window - 1) {
    return fail("smooth: offline_margin must be in [0, offline_window - 1)");
  }
  if (outer_iterations < 1) return fail("smooth: outer_iterations must be >= 1");
  if (max_iterations < 1) return fail("smooth: max_iterations must be >= 1");
  return true;
}

bool ParseSmoothMode(const std::string& text, SmootherOptions* options, std::string* error) {
  auto fail = [&] {
    if (error) *error = "--smooth: expected off, lag:N (N >= 1 frames) or offline, got '" + text + "'";
    return false;
  };
  if (text == "off") {
    options->mode = SmoothMode::kOff;
    return true;
  }
  if (text == "offline") {
    options->mode = SmoothMode::kOffline;
    return true;
  }
  if (text.rfind("lag:", 0) != 0) return fail();
  const std::string n = text.substr(4);
  if (n.empty() || n.size() > 6 || n.find_first_not_of("0123456789") != std::string::npos) return fail();
  const int lag = std::stoi(n);
  if (lag < 1) return fail();
  options->mode = SmoothMode::kFixedLag;
  options->lag = lag;
  return true;
}

std::string SmoothModeString(const SmootherOptions& options) {
  switch (options.mode) {
    case SmoothMode::kOff: return "off";
    case SmoothMode::kFixedLag: return "lag:" + std::to_string(options.lag);
    case SmoothMode::kOffline: return "offline";
  }
  return "off";
}

Eigen::VectorXd VelocityWeights(const SmootherOptions& options, double fps) {
  SWARMCAP_CHECK(fps > 0.0);
  const double s = std::pow(fps / 25.0, 1.5);
  Eigen::VectorXd w(kNumBodyParams);
  w.head<3>().setConstant(s * options.velocity_weight_translation);
  w.segment<3>(3).setConstant(s * options.velocity_weight_root_rotation);
  w.tail(kNumBodyParams - 6).setConstant(s * options.velocity_weight_joint);
  return w;
}

std::string SmootherLinearSolverName() {
  const bool suite = ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE);
  return std::string("SPARSE_NORMAL_CHOLESKY (") + (suite ? "SUITE_SPARSE" : "EIGEN_SPARSE") + ")";
}

namespace {

using Clock = std::chrono::steady_clock;
double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

double Rho(double s, double k) { return k * k * std::log1p(s / (k * k)); }

struct Pair {
  int marker, view;
  Eigen::Vector2d detection;
};

// Every marker's nearest detection within the gate in every view, at the
// pose in `data`; markers gated in fewer than min_views views are left
// out. Returns the number of (marker, view) slots left unexplained.
int Associate(const FrameObservations& obs, const BodyData& data, const SmootherOptions& o,
              std::vector<Pair>* pairs) {
  pairs->clear();
  int missed = 0;
  for (int m = 0; m < static_cast<int>(data.markers.cols()); ++m) {
    const size_t first = pairs->size();
    for (int v = 0; v < obs.num_views(); ++v) {
      Eigen::Vector2d px;
      if (!obs.Project(v, data.markers.col(m), &px)) continue;
      double d2;
      const int k = obs.NearestWithin(v, px, o.gate_px, &d2);
      if (k >= 0) pairs->push_back({m, v, obs.undistorted(v).col(k)});
    }
    const int n = static_cast<int>(pairs->size() - first);
    if (n < o.min_views) {
      pairs->resize(first);
      missed += obs.num_views();
    } else {
      missed += obs.num_views() - n;
    }
  }
  return missed;
}

// The reprojection part of E for one frame at the pose in `data`.
double FrameReprojectionCost(const FrameObservations& obs, const BodyData& data, const SmootherOptions& o,
                             std::vector<Pair>* scratch) {
  const int missed = Associate(obs, data, o, scratch);
  double c = missed * Rho(o.gate_px * o.gate_px, o.kernel_px);
  for (const Pair& p : *scratch) {
    Eigen::Vector2d px;
    // Associate only pairs markers in front of the camera.
    obs.Project(p.view, data.markers.col(p.marker), &px);
    c += Rho((px - p.detection).squaredNorm(), o.kernel_px);
  }
  return 0.5 * c;
}

// The pose of the frame at index i of the combined sequence before + poses.
const Eigen::VectorXd& At(const SmootherWindow& w, std::span<const Eigen::VectorXd> poses, int i) {
  const int nb = static_cast<int>(w.before.size());
  return i < nb ? w.before[i] : poses[i - nb];
}

double PriorCost(const SmootherWindow& w, std::span<const Eigen::VectorXd> poses, const Eigen::VectorXd& wcv,
                 double anchor) {
  double c = 0.0;
  const int nb = static_cast<int>(w.before.size());
  const int total = nb + static_cast<int>(poses.size());
  // Every triple with at least one free pose (its last one).
  for (int i = std::max(1, nb - 1); i + 1 < total; ++i) {
    c += (wcv.array() * (At(w, poses, i - 1) - 2.0 * At(w, poses, i) + At(w, poses, i + 1)).array())
             .matrix()
             .squaredNorm();
  }
  for (size_t t = 0; t < poses.size(); ++t) c += anchor * anchor * (poses[t] - w.tracked[t]).squaredNorm();
  return 0.5 * c;
}

// The kinematics of one frame's pose, shared by that frame's residual
// blocks: recomputed when Ceres evaluates at another pose. Ceres runs on
// one thread (see the header), so the cache is never raced.
class FrameKinematics {
 public:
  explicit FrameKinematics(const BodyModel& model) : model_(model), data_(model) {
    q_.setConstant(std::numeric_limits<double>::quiet_NaN());
  }
  const BodyData& Update(const double* q, bool need_jacobian) {
    if (std::memcmp(q, q_.data(), sizeof(double) * kNumBodyParams) != 0) {
      std::memcpy(q_.data(), q, sizeof(double) * kNumBodyParams);
      ForwardKinematics(model_, q_, &data_);
      has_jacobian_ = false;
    }
    if (need_jacobian && !has_jacobian_) {
      MarkerJacobian(model_, data_, &jacobian_);
      has_jacobian_ = true;
    }
    return data_;
  }
  const Eigen::MatrixXd& jacobian() const { return jacobian_; }

 private:
  const BodyModel& model_;
  BodyData data_;
  Eigen::VectorXd q_ = Eigen::VectorXd(kNumBodyParams);
  Eigen::MatrixXd jacobian_;
  bool has_jacobian_ = false;
};

// r = projection of marker m in one view - its detection (px).
class MarkerReprojection final : public ceres::SizedCostFunction<2, kNumBodyParams> {
 public:
  MarkerReprojection(FrameKinematics* kin, const CameraProjector* projector, int marker,
                     const Eigen::Vector2d& detection)
      : kin_(kin), projector_(projector), marker_(marker), detection_(detection) {}

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const bool need_j = jacobians != nullptr && jacobians[0] != nullptr;
    const BodyData& data = kin_->Update(parameters[0], need_j);
    Eigen::Vector2d px;
    Eigen::Matrix<double, 2, 3> jproj;
    if (!ProjectUndistortedWithJacobian(*projector_, data.markers.col(marker_), &px, &jproj)) return false;
    residuals[0] = px.x() - detection_.x();
    residuals[1] = px.y() - detection_.y();
    if (need_j) {
      Eigen::Map<Eigen::Matrix<double, 2, kNumBodyParams, Eigen::RowMajor>> j(jacobians[0]);
      j.noalias() = jproj * kin_->jacobian().middleRows<3>(3 * marker_);
    }
    return true;
  }

 private:
  FrameKinematics* kin_;
  const CameraProjector* projector_;
  int marker_;
  Eigen::Vector2d detection_;
};

// r = w .* (a - 2 b + c): the constant-velocity prior on three consecutive poses.
class SecondDifference final : public ceres::SizedCostFunction<kNumBodyParams, kNumBodyParams, kNumBodyParams,
                                                                kNumBodyParams> {
 public:
  explicit SecondDifference(const Eigen::VectorXd& w) : w_(w) {}
  bool Evaluate(double const* const* p, double* residuals, double** jacobians) const override {
    for (int k = 0; k < kNumBodyParams; ++k) residuals[k] = w_[k] * (p[0][k] - 2.0 * p[1][k] + p[2][k]);
    if (jacobians) {
      const double factor[3] = {1.0, -2.0, 1.0};
      for (int b = 0; b < 3; ++b) {
        if (!jacobians[b]) continue;
        Eigen::Map<Eigen::Matrix<double, kNumBodyParams, kNumBodyParams, Eigen::RowMajor>> j(jacobians[b]);
        j.setZero();
        j.diagonal() = factor[b] * w_;
      }
    }
    return true;
  }

 private:
  Eigen::VectorXd w_;
};

// r = w (q - qhat).
class Anchor final : public ceres::SizedCostFunction<kNumBodyParams, kNumBodyParams> {
 public:
  Anchor(const Eigen::VectorXd& target, double w) : target_(target), w_(w) {}
  bool Evaluate(double const* const* p, double* residuals, double** jacobians) const override {
    for (int k = 0; k < kNumBodyParams; ++k) residuals[k] = w_ * (p[0][k] - target_[k]);
    if (jacobians && jacobians[0]) {
      Eigen::Map<Eigen::Matrix<double, kNumBodyParams, kNumBodyParams, Eigen::RowMajor>> j(jacobians[0]);
      j.setZero();
      j.diagonal().setConstant(w_);
    }
    return true;
  }

 private:
  Eigen::VectorXd target_;
  double w_;
};

void CheckWindow(const SmootherWindow& w, size_t num_poses) {
  SWARMCAP_CHECK(w.obs.size() == w.tracked.size());
  SWARMCAP_CHECK(w.obs.size() == num_poses);
  SWARMCAP_CHECK(w.before.size() <= 2);
}

}  // namespace

double SmoothingCost(const BodyModel& model, double fps, const SmootherOptions& options,
                     const SmootherWindow& window, std::span<const Eigen::VectorXd> poses) {
  CheckWindow(window, poses.size());
  BodyData data(model);
  std::vector<Pair> scratch;
  double c = 0.0;
  for (size_t t = 0; t < poses.size(); ++t) {
    ForwardKinematics(model, poses[t], &data);
    c += FrameReprojectionCost(*window.obs[t], data, options, &scratch);
  }
  return c + PriorCost(window, poses, VelocityWeights(options, fps), options.anchor_weight);
}

SmootherSolveSummary SolveSmoothingWindow(const BodyModel& model, double fps, const SmootherOptions& options,
                                          const SmootherWindow& window, std::vector<Eigen::VectorXd>* poses) {
  std::string error;
  SWARMCAP_CHECK_MSG(options.IsValid(&error), error);
  CheckWindow(window, poses->size());
  const int n = static_cast<int>(poses->size());
  SmootherSolveSummary summary;
  if (n == 0) return summary;
  for (Eigen::VectorXd& q : *poses) {
    SWARMCAP_CHECK(q.size() == kNumBodyParams);
    model.ClampToLimits(&q);
  }
  const Eigen::VectorXd wcv = VelocityWeights(options, fps);
  const bool use_prior = wcv.maxCoeff() > 0.0;
  std::vector<Eigen::VectorXd> before = window.before;  // Ceres wants mutable blocks; held constant
  const JointLimits& limits = model.limits();

  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.sparse_linear_algebra_library_type = ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)
                                              ? ceres::SUITE_SPARSE
                                              : ceres::EIGEN_SPARSE;
  so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  so.max_num_iterations = options.max_iterations;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  SWARMCAP_CHECK_MSG(so.IsValid(&error), error);

  std::vector<std::unique_ptr<FrameKinematics>> kin;
  for (int t = 0; t < n; ++t) kin.push_back(std::make_unique<FrameKinematics>(model));
  BodyData data(model);
  std::vector<std::vector<Pair>> pairs(n);
  double cost = SmoothingCost(model, fps, options, window, *poses);
  summary.initial_cost = cost;
  ceres::CauchyLoss loss(options.kernel_px);
  std::vector<Eigen::VectorXd> trial;
  for (int round = 0; round < options.outer_iterations; ++round) {
    trial = *poses;
    ceres::Problem::Options po;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    int num_pairs = 0;
    for (int t = 0; t < n; ++t) {
      ForwardKinematics(model, trial[t], &data);
      Associate(*window.obs[t], data, options, &pairs[t]);
      double* q = trial[t].data();
      problem.AddParameterBlock(q, kNumBodyParams);
      for (const Pair& p : pairs[t]) {
        problem.AddResidualBlock(
            new MarkerReprojection(kin[t].get(), &window.obs[t]->projector(p.view), p.marker, p.detection), &loss,
            q);
      }
      num_pairs += static_cast<int>(pairs[t].size());
      if (options.anchor_weight > 0.0) {
        problem.AddResidualBlock(new Anchor(window.tracked[t], options.anchor_weight), nullptr, q);
      }
      for (int k = 0; k < kNumBodyParams; ++k) {
        if (std::isfinite(limits.lower[k])) problem.SetParameterLowerBound(q, k, limits.lower[k]);
        if (std::isfinite(limits.upper[k])) problem.SetParameterUpperBound(q, k, limits.upper[k]);
      }
    }
    const int nb = static_cast<int>(before.size());
    for (Eigen::VectorXd& b : before) {
      problem.AddParameterBlock(b.data(), kNumBodyParams);
      problem.SetParameterBlockConstant(b.data());
    }
    auto block = [&](int i) { return i < nb ? before[i].data() : trial[i - nb].data(); };
    if (use_prior) {
      // Every triple with at least one free pose (its last one), as PriorCost.
      for (int i = std::max(1, nb - 1); i + 1 < nb + n; ++i) {
        problem.AddResidualBlock(new SecondDifference(wcv), nullptr, block(i - 1), block(i), block(i + 1));
      }
    }
    if (problem.NumResidualBlocks() == 0) break;
    ceres::Solver::Summary cs;
    ceres::Solve(so, &problem, &cs);
    summary.solver_iterations += static_cast<int>(cs.iterations.size());
    summary.pairs = num_pairs;
    if (!cs.IsSolutionUsable()) break;
    const double new_cost = SmoothingCost(model, fps, options, window, trial);
    if (!(new_cost <= cost)) break;  // a round never raises E
    const double gain = cost - new_cost;
    *poses = trial;
    cost = new_cost;
    ++summary.outer_iterations;
    if (gain <= 1e-9 * std::max(1.0, cost)) break;
  }
  summary.final_cost = cost;
  return summary;
}

// ---- the fixed-lag smoother ----

struct FixedLagSmoother::Entry {
  int frame = 0;
  std::unique_ptr<FrameObservations> obs;
  Eigen::VectorXd tracked;
  Eigen::VectorXd q;  // the latest smoothed value
};

FixedLagSmoother::FixedLagSmoother(const BodyModel& model, const Rig& rig, double fps,
                                   const SmootherOptions& options)
    : model_(model), rig_(rig), fps_(fps), options_(options) {
  std::string error;
  if (!options.IsValid(&error)) throw UsageError(error);
  SWARMCAP_CHECK(fps > 0.0);
}

FixedLagSmoother::~FixedLagSmoother() = default;

std::vector<SmoothedFrame> FixedLagSmoother::Push(const Detections& detections, int frame,
                                                  const Eigen::VectorXd& tracked) {
  SWARMCAP_CHECK(window_.empty() || frame > window_.back()->frame);
  auto e = std::make_unique<Entry>();
  e->frame = frame;
  if (!spare_.empty()) {
    e->obs = std::move(spare_.back());
    spare_.pop_back();
  } else {
    e->obs = std::make_unique<FrameObservations>();
    e->obs->SetRig(rig_);
    e->obs->set_nearest_grid(false);  // (NearestWithin only)
    e->obs->set_gate_px(options_.gate_px);
  }
  e->obs->SetFrame(detections, frame);
  e->tracked = tracked;
  e->q = tracked;
  window_.push_back(std::move(e));

  SmootherWindow w;
  std::vector<Eigen::VectorXd> poses;
  for (const auto& x : window_) {
    w.obs.push_back(x->obs.get());
    w.tracked.push_back(x->tracked);
    poses.push_back(x->q);
  }
  w.before = final_;
  const SmootherSolveSummary s = SolveSmoothingWindow(model_, fps_, options_, w, &poses);
  ++solves_;
  solver_iterations_ += s.solver_iterations;
  for (size_t i = 0; i < window_.size(); ++i) window_[i]->q = poses[i];

  std::vector<SmoothedFrame> out;
  if (static_cast<int>(window_.size()) > options_.lag) {
    out.push_back({window_.front()->frame, window_.front()->q});
    final_.push_back(window_.front()->q);
    if (final_.size() > 2) final_.erase(final_.begin());
    spare_.push_back(std::move(window_.front()->obs));
    window_.erase(window_.begin());
  }
  return out;
}

std::vector<SmoothedFrame> FixedLagSmoother::Finish() {
  std::vector<SmoothedFrame> out;
  for (const auto& x : window_) out.push_back({x->frame, x->q});
  for (auto& x : window_) spare_.push_back(std::move(x->obs));
  window_.clear();
  final_.clear();
  return out;
}

// ---- a whole take ----

nlohmann::json SmoothSummary::ToJson(const SmootherOptions& o, double fps) const {
  nlohmann::json j;
  j["mode"] = mode;
  j["lag_frames"] = mode == "off" || mode == "offline" ? nlohmann::json() : nlohmann::json(lag);
  j["delay_s"] = fps > 0.0 ? lag / fps : 0.0;
  j["linear_solver"] = SmootherLinearSolverName();
  j["gate_px"] = o.gate_px;
  j["kernel_px"] = o.kernel_px;
  j["min_views"] = o.min_views;
  j["velocity_weights_25fps"] = {{"translation_px_per_m", o.velocity_weight_translation},
                                 {"root_rotation_px_per_rad", o.velocity_weight_root_rotation},
                                 {"joint_px_per_rad", o.velocity_weight_joint}};
  j["fps_scale"] = fps > 0.0 ? std::pow(fps / 25.0, 1.5) : 0.0;
  j["anchor_weight"] = o.anchor_weight;
  if (mode == "offline") {
    j["offline_window_frames"] = o.offline_window;
    j["offline_margin_frames"] = o.offline_margin;
  }
  j["outer_iterations"] = o.outer_iterations;
  j["max_iterations"] = o.max_iterations;
  j["frames"] = frames;
  j["solves"] = solves;
  j["solver_iterations"] = solver_iterations;
  j["cost_before"] = cost_before;
  j["cost_after"] = cost_after;
  j["ms"] = ms;
  j["ms_per_frame"] = ms_per_frame;
  return j;
}

// ---- a take fed frame by frame ----

struct StreamingSmoother::Entry {
  int frame = 0;
  FrameObservations obs;
  Eigen::VectorXd tracked;
  Eigen::VectorXd q;  // the smoothed pose (the latest solve's, or final)
};

StreamingSmoother::StreamingSmoother(const BodyModel& model, const Rig& rig, double fps,
                                     const SmootherOptions& options, int num_frames)
    : model_(model), rig_(rig), fps_(fps), options_(options), num_frames_(num_frames) {
  std::string error;
  if (!options.IsValid(&error)) throw UsageError(error);
  SWARMCAP_CHECK(fps > 0.0);
  SWARMCAP_CHECK(num_frames >= 0);
  whole_ = num_frames <= options.offline_window;
  summary_.mode = SmoothModeString(options);
  summary_.lag = options.mode == SmoothMode::kFixedLag ? options.lag : 0;
  summary_.frames = num_frames;
  if (options.mode == SmoothMode::kFixedLag) lag_ = std::make_unique<FixedLagSmoother>(model, rig, fps, options);
}

StreamingSmoother::~StreamingSmoother() = default;

void StreamingSmoother::RaiseResidualScales(double gate_px, double kernel_px) {
  if (options_.mode != SmoothMode::kOffline) return;
  options_.gate_px = std::max(options_.gate_px, gate_px);
  options_.kernel_px = std::max(options_.kernel_px, kernel_px);
  for (const std::unique_ptr<Entry>& e : buffer_) e->obs.set_gate_px(options_.gate_px);
}

std::vector<SmoothedFrame> StreamingSmoother::Push(const Detections& detections, int frame,
                                                   const Eigen::VectorXd& tracked) {
  SWARMCAP_CHECK(frame == next_frame_ && frame < num_frames_);
  ++next_frame_;
  std::vector<SmoothedFrame> out;
  if (options_.mode == SmoothMode::kOff) {
    out.push_back({frame, tracked});
    return out;
  }
  if (detections.num_views() != rig_.num_cameras()) {
    throw InputError("detections.csv", 0, "view",
                     "the detections have " + std::to_string(detections.num_views()) + " views but the rig has " +
                         std::to_string(rig_.num_cameras()));
  }
  const auto t0 = Clock::now();
  auto e = std::make_unique<Entry>();
  e->frame = frame;
  e->obs.SetRig(rig_);
  e->obs.set_nearest_grid(false);  // (NearestWithin only)
  e->obs.set_gate_px(options_.gate_px);
  e->obs.SetFrame(detections, frame);
  e->tracked = tracked;
  e->q = tracked;
  buffer_.push_back(std::move(e));
  if (options_.mode == SmoothMode::kOffline) {
    if (!whole_ && static_cast<int>(buffer_.size()) == options_.offline_window) {
      SolveWindow(options_.offline_window - options_.offline_margin, &out);
    }
  } else {
    for (SmoothedFrame& f : lag_->Push(detections, frame, tracked)) {
      const int i = f.frame - buffer_.front()->frame;
      SWARMCAP_CHECK(i == finals_in_buffer_);
      buffer_[i]->q = f.q;
      ++finals_in_buffer_;
      out.push_back(std::move(f));
    }
    // The objective E, a chunk of offline_window final frames at a time.
    if (!whole_ && finals_in_buffer_ == options_.offline_window) Account(finals_in_buffer_);
  }
  ms_ += MsSince(t0);
  return out;
}

SmootherWindow StreamingSmoother::BufferedWindow(int count, std::vector<Eigen::VectorXd>* poses) const {
  SmootherWindow w;
  poses->clear();
  for (int i = 0; i < count; ++i) {
    w.obs.push_back(&buffer_[i]->obs);
    w.tracked.push_back(buffer_[i]->tracked);
    poses->push_back(buffer_[i]->q);
  }
  return w;
}

void StreamingSmoother::SolveWindow(int count, std::vector<SmoothedFrame>* out) {
  std::vector<Eigen::VectorXd> poses;
  SmootherWindow w = BufferedWindow(static_cast<int>(buffer_.size()), &poses);
  w.before = before_smoothed_;
  const SmootherSolveSummary r = SolveSmoothingWindow(model_, fps_, options_, w, &poses);
  ++summary_.solves;
  summary_.solver_iterations += r.solver_iterations;
  for (size_t i = 0; i < buffer_.size(); ++i) buffer_[i]->q = poses[i];
  if (whole_) {
    // The whole take as one problem: E is the solve's own.
    summary_.cost_before = r.initial_cost;
    summary_.cost_after = r.final_cost;
  }
  for (int i = 0; i < count; ++i) out->push_back({buffer_[i]->frame, buffer_[i]->q});
  finals_in_buffer_ = count;
  if (!whole_) Account(count);
}

void StreamingSmoother::Account(int count) {
  SWARMCAP_CHECK(count <= finals_in_buffer_ && count <= static_cast<int>(buffer_.size()));
  if (count == 0) return;
  std::vector<Eigen::VectorXd> smoothed;
  SmootherWindow w = BufferedWindow(count, &smoothed);
  // E of the whole take, a chunk at a time: each chunk's velocity prior
  // starts at the triple centred on the last frame before it.
  w.before = before_tracked_;
  summary_.cost_before += SmoothingCost(model_, fps_, options_, w, w.tracked);
  w.before = before_smoothed_;
  summary_.cost_after += SmoothingCost(model_, fps_, options_, w, smoothed);
  for (int i = std::max(0, count - 2); i < count; ++i) {
    before_tracked_.push_back(buffer_[i]->tracked);
    before_smoothed_.push_back(buffer_[i]->q);
  }
  while (before_tracked_.size() > 2) before_tracked_.erase(before_tracked_.begin());
  while (before_smoothed_.size() > 2) before_smoothed_.erase(before_smoothed_.begin());
  buffer_.erase(buffer_.begin(), buffer_.begin() + count);
  finals_in_buffer_ -= count;
}

std::vector<SmoothedFrame> StreamingSmoother::Finish() {
  SWARMCAP_CHECK(next_frame_ == num_frames_);
  std::vector<SmoothedFrame> out;
  if (options_.mode != SmoothMode::kOff && num_frames_ > 0) {
    const auto t0 = Clock::now();
    if (options_.mode == SmoothMode::kOffline) {
      SolveWindow(static_cast<int>(buffer_.size()), &out);
      ms_ += MsSince(t0);
    } else {
      for (SmoothedFrame& f : lag_->Finish()) {
        const int i = f.frame - buffer_.front()->frame;
        SWARMCAP_CHECK(i == finals_in_buffer_);
        buffer_[i]->q = f.q;
        ++finals_in_buffer_;
        out.push_back(std::move(f));
      }
      ms_ += MsSince(t0);
      summary_.solves = lag_->solves();
      summary_.solver_iterations = lag_->solver_iterations();
      if (whole_) {
        // As SmoothTrackedPoses always did: E of the whole take at once.
        std::vector<Eigen::VectorXd> smoothed;
        SmootherWindow w = BufferedWindow(static_cast<int>(buffer_.size()), &smoothed);
        summary_.cost_before = SmoothingCost(model_, fps_, options_, w, w.tracked);
        summary_.cost_after = SmoothingCost(model_, fps_, options_, w, smoothed);
      }
    }
    if (!whole_) Account(finals_in_buffer_);
    buffer_.clear();
  }
  summary_.ms = ms_;
  summary_.ms_per_frame = num_frames_ > 0 ? ms_ / num_frames_ : 0.0;
  return out;
}

PoseTrack SmoothTrackedPoses(const BodyModel& model, const Rig& rig, const Detections& detections, double fps,
                             const PoseTrack& tracked, const SmootherOptions& options, SmoothSummary* summary) {
  std::string error;
  if (!options.IsValid(&error)) throw UsageError(error);
  SWARMCAP_CHECK(fps > 0.0);
  if (detections.num_views() != rig.num_cameras()) {
    throw InputError("detections.csv", 0, "view",
                     "the detections have " + std::to_string(detections.num_views()) + " views but the rig has " +
                         std::to_string(rig.num_cameras()));
  }
  const int n = tracked.size();
  for (int i = 0; i < n; ++i) {
    SWARMCAP_CHECK(tracked.frames[i] >= 0 && tracked.frames[i] < detections.num_frames());
    SWARMCAP_CHECK(i == 0 || tracked.frames[i] == tracked.frames[i - 1] + 1);  // consecutive: the prior's dt
  }
  PoseTrack out = tracked;
  if (options.mode == SmoothMode::kOff || n == 0) {
    if (summary) {
      SmoothSummary s;
      s.mode = SmoothModeString(options);
      s.lag = options.mode == SmoothMode::kFixedLag ? options.lag : 0;
      s.frames = n;
      *summary = s;
    }
    return out;
  }
  // The frames as the streaming smoother sees them (frame ids relative to the first).
  const int first = tracked.frames[0];
  StreamingSmoother smoother(model, rig, fps, options, n);
  int next = 0;
  auto take = [&](const std::vector<SmoothedFrame>& frames) {
    for (const SmoothedFrame& f : frames) {
      SWARMCAP_CHECK(f.frame + first == out.frames[next]);
      out.q[next++] = f.q;
    }
  };
  for (int i = 0; i < n; ++i) {
    const int f = tracked.frames[i];
    Detections one(n, detections.num_views(), i, 1);
    for (int v = 0; v < detections.num_views(); ++v) one.Mutable(i, v) = detections.At(f, v);
    take(smoother.Push(one, i, tracked.q[i]));
  }
  take(smoother.Finish());
  SWARMCAP_CHECK(next == n);
  if (summary) *summary = smoother.summary();
  return out;
}

}  // namespace swarmcap
