#include "swarmcap/track/quality.h"

#include <array>
#include <cmath>
#include <limits>

#include "swarmcap/util/error.h"

namespace swarmcap {

bool QualityOptions::IsValid(std::string* error) const {
  auto fail = [&](const char* m) {
    if (error) *error = m;
    return false;
  };
  if (!(match_px > 0.0) || !std::isfinite(match_px)) return fail("quality: match_px must be > 0");
  if (!(match_m > 0.0) || !std::isfinite(match_m)) return fail("quality: match_m must be > 0");
  if (!(lost_support >= 0.0 && lost_support <= 1.0)) return fail("quality: lost_support must be in [0, 1]");
  if (!(limb_support >= 0.0 && limb_support <= 1.0)) return fail("quality: limb_support must be in [0, 1]");
  return true;
}

FrameQuality AssessFrame(const BodyModel& model, const FrameObservations& obs, const Eigen::Matrix3Xd& markers,
                         const QualityOptions& options) {
  const int num_markers = model.num_markers();
  SWARMCAP_CHECK(markers.cols() == num_markers && num_markers <= kMaxMarkers);
  FrameQuality q;
  for (int v = 0; v < obs.num_views(); ++v) q.detections += obs.num_detections(v);
  std::array<bool, kMaxMarkers> supported{};
  // matched[m][v]: the detection marker m matched in view v (-1: none); on
  // a frame of 3-D points, matched[m][0] is the point (one "view", and a
  // shared point counts as two views shared).
  std::array<std::array<int, kMaxLikelihoodViews>, kMaxMarkers> matched;
  for (int m = 0; m < num_markers; ++m) matched[m].fill(-1);
  double sum2 = 0.0;
  int pairs = 0, num_supported = 0;
  const bool points = obs.has_points();
  if (points) q.detections = obs.num_points();
  for (int m = 0; m < num_markers && points; ++m) {
    double d2 = 0.0;
    const int k = obs.NearestPointWithin(Eigen::Vector3d(markers.col(m)), options.match_m, &d2);
    if (k < 0) continue;
    matched[m][0] = k;
    ++pairs;
    sum2 += 1e6 * d2;  // mm^2
    supported[m] = true;
    ++num_supported;
  }
  for (int m = 0; m < num_markers && !points; ++m) {
    int views = 0;
    for (int v = 0; v < obs.num_views(); ++v) {
      Eigen::Vector2d px;
      if (!obs.Project(v, Eigen::Vector3d(markers.col(m)), &px)) continue;
      double d2 = 0.0;
      const int k = obs.NearestWithin(v, px, options.match_px, &d2);
      if (k < 0) continue;
      matched[m][v] = k;
      ++views;
      ++pairs;
      sum2 += d2;
    }
    supported[m] = views >= 2;
    num_supported += supported[m] ? 1 : 0;
  }
  q.support = static_cast<double>(num_supported) / num_markers;
  q.reproj_px = pairs > 0 ? std::sqrt(sum2 / pairs) : std::numeric_limits<double>::quiet_NaN();
  // The limbs, and which limb carries each marker (-1: the torso).
  std::vector<const BodyPartition*> limbs;
  std::array<int, kMaxMarkers> limb_of;
  limb_of.fill(-1);
  for (const BodyPartition& p : model.partitions()) {
    if (p.name == "torso" || p.markers.empty()) continue;
    for (int m : p.markers) limb_of[m] = static_cast<int>(limbs.size());
    limbs.push_back(&p);
  }
  // Two limbs on the same detections (a leg on the other leg's markers, the
  // swap or merge that support alone cannot see): a marker of each matched
  // to the same detection in >= 2 views makes both unsupported.
  std::vector<bool> shared(limbs.size(), false);
  for (int a = 0; a < num_markers; ++a) {
    for (int b = a + 1; b < num_markers; ++b) {
      if (limb_of[a] < 0 || limb_of[b] < 0 || limb_of[a] == limb_of[b]) continue;
      int same = 0;
      for (int v = 0; v < obs.num_views(); ++v) same += matched[a][v] >= 0 && matched[a][v] == matched[b][v];
      if (points) same = matched[a][0] >= 0 && matched[a][0] == matched[b][0] ? 2 : 0;
      if (same >= 2) shared[limb_of[a]] = shared[limb_of[b]] = true;
    }
  }
  for (size_t l = 0; l < limbs.size(); ++l) {
    int n = 0;
    for (int m : limbs[l]->markers) n += supported[m] ? 1 : 0;
    if (shared[l] || static_cast<double>(n) < options.limb_support * static_cast<double>(limbs[l]->markers.size())) {
      q.unsupported.push_back(limbs[l]->name);
    }
  }
  q.lost = q.detections == 0 || q.support < options.lost_support;
  return q;
}

const char* FrameStatus(const FrameQuality& q, bool after_lost) {
  if (q.lost) return "lost";
  if (after_lost) return "recovered";
  return q.unsupported.empty() ? "tracked" : "uncertain";
}

}  // namespace swarmcap
