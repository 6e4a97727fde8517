#include "swarmcap/likelihood/noise.h"

#include <algorithm>
#include <cmath>

#include "swarmcap/util/error.h"

namespace swarmcap {
namespace {

// Median of a 2-D Gaussian's distance / its per-axis sd.
const double kMedianRadius = std::sqrt(2.0 * std::log(2.0));

double Median(std::vector<double> v) {
  SWARMCAP_CHECK(!v.empty());
  const size_t h = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(h), v.end());
  const double hi = v[h];
  if (v.size() % 2) return hi;
  return 0.5 * (*std::max_element(v.begin(), v.begin() + static_cast<long>(h)) + hi);
}

}  // namespace

bool NoiseEstimatorOptions::IsValid(std::string* error) const {
  auto fail = [&](const char* m) {
    if (error) *error = m;
    return false;
  };
  if (!(gate_px > 0.0) || !std::isfinite(gate_px)) return fail("noise: gate_px must be > 0");
  if (min_views < 1) return fail("noise: min_views must be >= 1");
  if (min_pairs < 1) return fail("noise: min_pairs must be >= 1");
  if (window < 1) return fail("noise: window must be >= 1");
  if (!(fit_factor > 0.0) || !std::isfinite(fit_factor)) return fail("noise: fit_factor must be > 0");
  return true;
}

double FrameNoisePx(const FrameObservations& obs, const Eigen::Matrix3Xd& markers,
                    const NoiseEstimatorOptions& options, double gate_px) {
  const double gate = gate_px > 0.0 ? gate_px : options.gate_px;
  std::vector<double> d;
  const int num_markers = static_cast<int>(markers.cols());
  d.reserve(static_cast<size_t>(num_markers * obs.num_views()));
  for (int m = 0; m < num_markers; ++m) {
    const size_t first = d.size();
    for (int v = 0; v < obs.num_views(); ++v) {
      Eigen::Vector2d px;
      if (!obs.Project(v, Eigen::Vector3d(markers.col(m)), &px)) continue;
      double d2 = 0.0;
      if (obs.NearestWithin(v, px, gate, &d2) >= 0) d.push_back(std::sqrt(d2));
    }
    if (static_cast<int>(d.size() - first) < options.min_views) d.resize(first);
  }
  if (static_cast<int>(d.size()) < options.min_pairs) return -1.0;
  return options.fit_factor * Median(std::move(d)) / kMedianRadius;
}

NoiseEstimator::NoiseEstimator(const NoiseEstimatorOptions& options) : options_(options) {
  std::string error;
  SWARMCAP_CHECK_MSG(options.IsValid(&error), error);
}

double NoiseEstimator::AddFrame(const FrameObservations& obs, const Eigen::Matrix3Xd& markers) {
  const double gate = std::max(options_.gate_px, 6.0 * std::max(px_, 0.0));
  const double f = FrameNoisePx(obs, markers, options_, gate);
  if (f < 0.0) return f;
  recent_.push_back(f);
  if (static_cast<int>(recent_.size()) > options_.window) recent_.pop_front();
  px_ = Median(std::vector<double>(recent_.begin(), recent_.end()));
  ++frames_;
  return f;
}

}  // namespace swarmcap
