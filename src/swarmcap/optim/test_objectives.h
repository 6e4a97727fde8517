// Test support shared by the optimizer tests (not part of the library):
// an Objective wrapping a function that counts evaluations and checks the
// thread ids, two test functions and helpers that build a search space
// and options.
#pragma once

#include <atomic>
#include <cmath>
#include <cstdint>
#include <functional>
#include <utility>

#include <gtest/gtest.h>

#include "swarmcap/optim/optimizer.h"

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

}  // namespace swarmcap::optim_testing
