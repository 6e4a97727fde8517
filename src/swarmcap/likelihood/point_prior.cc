#include "swarmcap/likelihood/point_prior.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "swarmcap/likelihood/fast_log.h"
#include "swarmcap/util/error.h"

namespace swarmcap {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The squared distance of (mx, my, mz) to (px, py, pz): every path below
// computes it with exactly this arithmetic, so equal inputs give equal
// values.
inline double Dist2(double mx, double my, double mz, double px, double py, double pz) {
  const double dx = mx - px, dy = my - py, dz = mz - pz;
  return dx * dx + dy * dy + dz * dz;
}

// best[i] = min(best[i], squared distance of marker m to point i) for the
// n points of soa (by axis), vectorised over points.
inline void MinOverPoints(const Eigen::Matrix3Xd& markers, int m, const double* soa, int n, double* best) {
  const double mx = markers(0, m), my = markers(1, m), mz = markers(2, m);
  const double* px = soa;
  const double* py = px + n;
  const double* pz = py + n;
  for (int i = 0; i < n; ++i) {
    const double d2 = Dist2(mx, my, mz, px[i], py[i], pz[i]);
    best[i] = d2 < best[i] ? d2 : best[i];
  }
}

}  // namespace

void PointPrior::Set(const Eigen::Matrix3Xd& points, double scale_m, double weight, double full_points) {
  SWARMCAP_CHECK(scale_m > 0.0);
  SWARMCAP_CHECK(full_points >= 1.0);
  points_ = points;
  const Eigen::Index n = points.cols();
  soa_.resize(3 * static_cast<size_t>(n));
  for (Eigen::Index p = 0; p < n; ++p) {
    for (int a = 0; a < 3; ++a) soa_[a * n + p] = points(a, p);
  }
  inv_scale2_ = 1.0 / (scale_m * scale_m);
  weight_ = n > 0 ? weight : 0.0;
  full_points_ = full_points;
  ++version_;
}

double PointPrior::Sum(const double* best_d2) const {
  const int n = num_points();
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    const double x = best_d2[i] * inv_scale2_;
    sum += x < kInf ? internal::Log1pNonNegative(x) : std::log1p(x);
  }
  return weight_ * sum / std::max(static_cast<double>(n), full_points_);
}

double PointPrior::Cost(const Eigen::Matrix3Xd& markers) const {
  // Per point: the squared distance to its nearest marker (markers outer,
  // points inner, vectorised, in chunks of kChunk points on the stack).
  constexpr int kChunk = 64;
  const int n = num_points();
  const int num_markers = static_cast<int>(markers.cols());
  double sum_best[kChunk];
  double sum = 0.0;
  for (int first = 0; first < n; first += kChunk) {
    const int count = std::min(kChunk, n - first);
    for (int i = 0; i < count; ++i) sum_best[i] = kInf;
    for (int m = 0; m < num_markers; ++m) {
      const double mx = markers(0, m), my = markers(1, m), mz = markers(2, m);
      for (int i = 0; i < count; ++i) {
        const int p = first + i;
        const double d2 = Dist2(mx, my, mz, soa_[p], soa_[n + p], soa_[2 * n + p]);
        sum_best[i] = d2 < sum_best[i] ? d2 : sum_best[i];
      }
    }
    for (int i = 0; i < count; ++i) {
      const double x = sum_best[i] * inv_scale2_;
      sum += x < kInf ? internal::Log1pNonNegative(x) : std::log1p(x);
    }
  }
  return weight_ * sum / std::max(static_cast<double>(n), full_points_);
}

void PointPriorStage::SetBase(const PointPrior& prior, const Eigen::Matrix3Xd& base_markers,
                              std::span<const int> free_markers) {
  const int m_count = static_cast<int>(base_markers.cols());
  const int n = prior.num_points();
  version_ = prior.version();
  num_markers_ = m_count;
  num_points_ = n;
  ready_ = true;
  std::vector<char>& is_free_scratch = is_free_;
  is_free_scratch.assign(m_count, 0);
  free_.clear();
  for (const int m : free_markers) {
    SWARMCAP_CHECK(m >= 0 && m < m_count);
    if (!is_free_scratch[m]) free_.push_back(m);
    is_free_scratch[m] = 1;
  }
  rest_.clear();
  for (int m = 0; m < m_count; ++m) {
    if (!is_free_scratch[m]) rest_.push_back(m);
  }
  const int r = static_cast<int>(rest_.size());
  rest_base_.resize(3 * static_cast<size_t>(r));
  double scale = 0.0;
  for (int k = 0; k < r; ++k) {
    for (int a = 0; a < 3; ++a) {
      rest_base_[3 * k + a] = base_markers(a, rest_[k]);
      scale = std::max(scale, std::abs(rest_base_[3 * k + a]));
    }
  }
  for (const double c : prior.soa_) scale = std::max(scale, std::abs(c));
  // The bound's margin: rounding of positions of this size is ~1e-16 of
  // them; a nanometre per metre is seven orders above it and far below any
  // distance that matters.
  slack_m_ = 1e-9 * (1.0 + (std::isfinite(scale) ? scale : 0.0));
  order_.resize(static_cast<size_t>(n) * r);
  dist_.resize(static_cast<size_t>(n) * r);
  rest_best_.resize(n);
  best_.resize(n);
  sort_scratch_.resize(r);
  const double* px = prior.soa_.data();
  const double* py = px + n;
  const double* pz = py + n;
  for (int p = 0; p < n; ++p) {
    double b = kInf;
    for (int k = 0; k < r; ++k) {
      const double d2 = Dist2(rest_base_[3 * k], rest_base_[3 * k + 1], rest_base_[3 * k + 2], px[p], py[p], pz[p]);
      b = d2 < b ? d2 : b;
      sort_scratch_[k] = {std::sqrt(d2), k};
    }
    rest_best_[p] = b;
    std::sort(sort_scratch_.begin(), sort_scratch_.end());
    for (int k = 0; k < r; ++k) {
      order_[static_cast<size_t>(p) * r + k] = sort_scratch_[k].second;
      dist_[static_cast<size_t>(p) * r + k] = sort_scratch_[k].first;
    }
  }
}

double PointPriorStage::Cost(const PointPrior& prior, const Eigen::Matrix3Xd& markers) {
  SWARMCAP_CHECK_MSG(ready_ && version_ == prior.version() && num_points_ == prior.num_points() &&
                         num_markers_ == markers.cols(),
                     "PointPriorStage::Cost: SetBase with this prior and model first");
  const int n = num_points_;
  const int r = static_cast<int>(rest_.size());
  // delta: how far any non-free marker is from its base position.
  double delta2 = 0.0;
  double total = 0.0;  // NaN or inf when any displacement is
  for (int k = 0; k < r; ++k) {
    const int m = rest_[k];
    const double d2 = Dist2(markers(0, m), markers(1, m), markers(2, m), rest_base_[3 * k], rest_base_[3 * k + 1],
                            rest_base_[3 * k + 2]);
    delta2 = d2 > delta2 ? d2 : delta2;
    total += d2;
  }
  if (!std::isfinite(total)) return prior.Cost(markers);  // the plain scan decides
  double* best = best_.data();
  for (int i = 0; i < n; ++i) best[i] = kInf;
  for (const int m : free_) MinOverPoints(markers, m, prior.soa_.data(), n, best);
  if (delta2 == 0.0) {
    // Every non-free marker is exactly at its base position: their
    // squared distances are the base's, bit for bit.
    for (int i = 0; i < n; ++i) best[i] = rest_best_[i] < best[i] ? rest_best_[i] : best[i];
  } else if (r > 0) {
    const double reach = std::sqrt(delta2) + slack_m_;
    const double* px = prior.soa_.data();
    const double* py = px + n;
    const double* pz = py + n;
    for (int p = 0; p < n; ++p) {
      const int* order = order_.data() + static_cast<size_t>(p) * r;
      const double* dist = dist_.data() + static_cast<size_t>(p) * r;
      double b = best[p];
      for (int k = 0; k < r; ++k) {
        // |x_m - p| >= |base_m - p| - delta: no marker from here on can
        // come closer than b once base distance - reach exceeds sqrt(b).
        const double lower = dist[k] - reach;
        if (lower > 0.0 && lower * lower > b) break;
        const int m = rest_[order[k]];
        const double d2 = Dist2(markers(0, m), markers(1, m), markers(2, m), px[p], py[p], pz[p]);
        b = d2 < b ? d2 : b;
      }
      best[p] = b;
    }
  }
  return prior.Sum(best);
}

}  // namespace swarmcap
