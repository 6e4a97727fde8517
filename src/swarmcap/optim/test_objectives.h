// Test support shared by the optimizer tests (not part of the library):
// an Objective wrapping a function that counts evaluations and checks the
// thread ids, two test functions and helpers that build a search space
// and options.
#pragma once

#include <atomic>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <utility>

#include <gtest/gtest.h>

#include "swarmcap/optim/optimizer.h"
#include "swarmcap/util/error.h"

namespace swarmcap::optim_testing {

inline constexpr int kMaxThreads = 8;

// Wraps a function; counts evaluations and records the highest thread id seen.
class FunctionObjective : public Objective {
 public:
  explicit FunctionObjective(std::function<double(const Eigen::VectorXd&)> f) : f_(std::move(f)) {}
  double Evaluate(const Eigen::VectorXd& x, int thread) override {
    EXPECT_GE(thread, 0);
    EXPECT_LT(thread, kMaxThreads);
    count_.fetch_add(1, std::memory_order_relaxed);
    int seen = max_thread_.load();
    while (thread > seen && !max_thread_.compare_exchange_weak(seen, thread)) {
    }
    return f_(x);
  }
  long count() const { return count_.load(); }
  int max_thread() const { return max_thread_.load(); }

 private:
  std::function<double(const Eigen::VectorXd&)> f_;
  std::atomic<long> count_{0};
  std::atomic<int> max_thread_{-1};
};

inline double Sphere(const Eigen::VectorXd& x, const Eigen::VectorXd& opt) { return (x - opt).squaredNorm(); }

inline double Rosenbrock(const Eigen::VectorXd& x) {
  double f = 0.0;
  for (Eigen::Index i = 0; i + 1 < x.size(); ++i) {
    f += 100.0 * std::pow(x[i + 1] - x[i] * x[i], 2) + std::pow(1.0 - x[i], 2);
  }
  return f;
}

// Every parameter searched, each with sd `sigma`, unbounded.
inline SearchSpace FullSpace(const Eigen::VectorXd& center, double sigma) {
  SearchSpace s;
  s.center = center;
  for (int i = 0; i < center.size(); ++i) s.params.push_back(i);
  s.sigma = Eigen::VectorXd::Constant(center.size(), sigma);
  return s;
}

inline OptimizerOptions Options(int particles, int iterations, uint64_t seed = 7, int threads = 1) {
  OptimizerOptions o;
  o.particles = particles;
  o.iterations = iterations;
  o.seed = seed;
  o.threads = threads;
  return o;
}

// NaN for x[0] > 0, else |x|^2 + 1.
inline double NanRightOfZero(const Eigen::VectorXd& x) {
  return x[0] > 0.0 ? std::numeric_limits<double>::quiet_NaN() : x.squaredNorm() + 1.0;
}

// Throws InputError for x[0] > 0.2, else |x|^2.
inline double ThrowsBeyondPointTwo(const Eigen::VectorXd& x) {
  if (x[0] > 0.2) throw InputError("f", 1, "x", "too far");
  return x.squaredNorm();
}

// NaN costs never win (20 x 5 from 0 with sd 0.3 on NanRightOfZero), and
// an objective that throws makes Minimize() throw (20 x 3, `threads`).
inline void ExpectNanCostsLoseAndExceptionsPropagate(Optimizer& optimizer, int threads) {
  FunctionObjective nan_right(NanRightOfZero);
  const OptimizerSummary s =
      optimizer.Minimize(nan_right, FullSpace(Eigen::VectorXd::Zero(2), 0.3), Options(20, 5, 1));
  EXPECT_LE(s.best[0], 0.0);
  EXPECT_TRUE(std::isfinite(s.best_cost));
  FunctionObjective thrower(ThrowsBeyondPointTwo);
  EXPECT_THROW(optimizer.Minimize(thrower, FullSpace(Eigen::VectorXd::Zero(2), 0.3), Options(20, 3, 1, threads)),
               InputError);
}

}  // namespace swarmcap::optim_testing
