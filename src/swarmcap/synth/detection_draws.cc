#include "swarmcap/synth/detection_draws.h"

#include <algorithm>
#include <utility>

namespace swarmcap {

MarkerDraws DrawMarker(double detection_rate, Rng* rng) {
  Rng& rng_ = *rng;
  MarkerDraws d;
  d.detected = rng_.Uniform() < detection_rate;
  d.d3 = Eigen::Vector3d(rng_.Normal(), rng_.Normal(), rng_.Normal());
  d.d2 = Eigen::Vector2d(rng_.Normal(), rng_.Normal());
  return d;
}

DrawnDetection DrawDetection(const CameraProjector& proj, const Camera& cam, const Eigen::Vector3d& x,
                             const MarkerDraws& draws, double noise_m, double noise_px, Eigen::Vector2d* clean,
                             bool* clean_visible, Eigen::Vector2d* px) {
  *clean_visible = proj.Project(x, clean) && cam.InImage(*clean);
  if (!proj.Project(x + noise_m * draws.d3, px)) return DrawnDetection::kOutsideImage;
  *px += noise_px * draws.d2;
  if (!cam.InImage(*px)) return DrawnDetection::kOutsideImage;
  return draws.detected ? DrawnDetection::kDetected : DrawnDetection::kMissed;
}

void AddClutterAndShuffle(const Camera& cam, const std::string& clutter, double clutter_sigma_px,
                          const std::vector<Eigen::Vector2d>& near, int count, Rng* rng,
                          std::vector<Eigen::Vector2d>* pts, std::vector<int>* who) {
  Rng& r = *rng;
  for (int k = 0; k < count; ++k) {
    Eigen::Vector2d px;
    if (clutter == "body" && !near.empty()) {
      const Eigen::Vector2d& c = near[r.UniformInt(near.size())];
      px = c + clutter_sigma_px * Eigen::Vector2d(r.Normal(), r.Normal());
      px.x() = std::clamp(px.x(), 0.0, static_cast<double>(cam.width));
      px.y() = std::clamp(px.y(), 0.0, static_cast<double>(cam.height));
    } else {
      px = Eigen::Vector2d(r.Uniform(0.0, cam.width), r.Uniform(0.0, cam.height));
    }
    pts->push_back(px);
    who->push_back(-1);
  }
  for (size_t i = pts->size(); i > 1; --i) {
    const size_t j = r.UniformInt(i);
    std::swap((*pts)[i - 1], (*pts)[j]);
    std::swap((*who)[i - 1], (*who)[j]);
  }
}

}  // namespace swarmcap
