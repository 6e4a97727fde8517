// The first exception an objective throws inside an OpenMP region: the
// region cannot propagate it, so each evaluation goes through
// FirstFailure::Evaluate, the other particles are skipped once one failed,
// and the optimizer rethrows after the region (optimizer.h: "an exception
// thrown by the objective stops the search and is rethrown").
#pragma once

#include <atomic>
#include <exception>
#include <mutex>

#include <Eigen/Core>

#include "swarmcap/optim/optimizer.h"

namespace swarmcap::internal {

class FirstFailure {
 public:
  // objective.Evaluate(x, thread) into *cost; false (and the exception
  // recorded, the first one winning) when it throws.
  bool Evaluate(Objective& objective, const Eigen::VectorXd& x, int thread, double* cost) {
    try {
      *cost = objective.Evaluate(x, thread);
      return true;
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!failure_) failure_ = std::current_exception();
      failed_.store(true, std::memory_order_relaxed);
      return false;
    }
  }
  // Some evaluation threw (cheap: call it per particle to skip the rest).
  bool failed() const { return failed_.load(std::memory_order_relaxed); }
  // Rethrows the recorded exception, if any (after the parallel region).
  void RethrowIfFailed() const {
    if (failure_) std::rethrow_exception(failure_);
  }

 private:
  std::atomic<bool> failed_{false};
  std::exception_ptr failure_;
  std::mutex mutex_;
};

}  // namespace swarmcap::internal
