#include "swarmcap/track/limb_motion.h"

#include <cmath>

#include "swarmcap/util/error.h"

namespace swarmcap {

std::vector<int> LimbMotionMarkers(const BodyModel& model, const std::string& partition) {
  std::vector<int> out;
  if (partition != "left_leg" && partition != "right_leg") return out;
  const int p = model.PartitionIndex(partition);
  if (p < 0) return out;
  const BodyPartition& part = model.partitions()[p];
  for (int m : part.markers) {
    const bool rides_on_parent = model.marker_joint(m) == part.joints.front() && model.marker_point(m).norm() < 1e-9;
    if (!rides_on_parent) out.push_back(m);
  }
  return out;
}

Eigen::Matrix3Xd PredictMarkers(const Eigen::Matrix3Xd& previous, const Eigen::Matrix3Xd& before, double factor) {
  SWARMCAP_CHECK(previous.cols() == before.cols());
  return previous + factor * (previous - before);
}

void LimbMotionPrior::Set(const Eigen::Matrix3Xd& predicted, double scale_m, double weight) {
  SWARMCAP_CHECK(scale_m > 0.0);
  predicted_ = predicted;
  inv_scale2_ = 1.0 / (scale_m * scale_m);
  weight_ = predicted.cols() > 0 ? weight : 0.0;
}

double LimbMotionPrior::Cost(const Eigen::Ref<const Eigen::Matrix3Xd>& markers, const std::vector<int>& limb) const {
  if (weight_ <= 0.0 || limb.empty()) return 0.0;
  SWARMCAP_CHECK(markers.cols() == predicted_.cols());
  double sum = 0.0;
  for (int m : limb) sum += std::log1p((markers.col(m) - predicted_.col(m)).squaredNorm() * inv_scale2_);
  return weight_ * sum / static_cast<double>(markers.cols());
}

double LimbMotionPrior::MeanDistance(const Eigen::Ref<const Eigen::Matrix3Xd>& markers,
                                     const std::vector<int>& limb) const {
  if (weight_ <= 0.0 || limb.empty()) return 0.0;
  SWARMCAP_CHECK(markers.cols() == predicted_.cols());
  double sum = 0.0;
  for (int m : limb) sum += (markers.col(m) - predicted_.col(m)).norm();
  return sum / static_cast<double>(limb.size());
}

}  // namespace swarmcap
