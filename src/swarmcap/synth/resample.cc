#include "swarmcap/synth/resample.h"

#include <cmath>

#include "swarmcap/geometry/rotation.h"
#include "swarmcap/util/error.h"

namespace swarmcap {

bool ResampleOptions::IsValid(std::string* error) const {
  if (!(fps > 0.0) || !std::isfinite(fps)) {
    if (error) *error = "fps must be a positive number";
    return false;
  }
  return true;
}

namespace {

double WrapPi(double a) {
  a = std::fmod(a + kPi, 2.0 * kPi);
  if (a < 0) a += 2.0 * kPi;
  return a - kPi;
}

// Interpolates the channels of one joint between frames a and b at weight w.
void InterpolateJoint(const SkeletonJoint& j, const Eigen::VectorXd& a, const Eigen::VectorXd& b,
                      double w, Eigen::VectorXd* out) {
  const int base = j.first_channel;
  int num_rot = 0;
  for (size_t k = 0; k < j.channels.size(); ++k) {
    const int c = base + static_cast<int>(k);
    if (IsRotation(j.channels[k])) {
      ++num_rot;
      (*out)[c] = a[c] + w * WrapPi(b[c] - a[c]);
    } else {
      (*out)[c] = (1.0 - w) * a[c] + w * b[c];
    }
  }
  if (num_rot != 3 || j.rotation_order.size() != 3) return;
  int order[3];
  for (int k = 0; k < 3; ++k) order[k] = ChannelAxis(j.channels[j.rotation_order[k]]);
  if (order[0] == order[1] || order[1] == order[2] || order[0] == order[2]) return;
  double ang_a[3], ang_b[3];
  for (int k = 0; k < 3; ++k) {
    ang_a[k] = a[base + j.rotation_order[k]];
    ang_b[k] = b[base + j.rotation_order[k]];
  }
  Eigen::Quaterniond qa(EulerToMatrix(order, ang_a));
  Eigen::Quaterniond qb(EulerToMatrix(order, ang_b));
  Eigen::Matrix3d r = qa.slerp(w, qb).toRotationMatrix();
  double ang[3];
  MatrixToEuler(r, order, ang);
  // Keep the decomposition on the branch nearest the linear interpolation,
  // so that channel curves stay continuous.
  for (int k = 0; k < 3; ++k) {
    const int c = base + j.rotation_order[k];
    const double lin = (*out)[c];
    (*out)[c] = lin + WrapPi(ang[k] - lin);
  }
}

}  // namespace

Motion ResampleMotion(const Skeleton& skeleton, const Motion& motion, const ClipInfo& info,
                      const ResampleOptions& options) {
  std::string error;
  SWARMCAP_CHECK_MSG(options.IsValid(&error), error);
  const int first = (options.skip_tpose_frame && info.first_frame_is_tpose && motion.num_frames() > 1) ? 1 : 0;
  const int n_src = motion.num_frames() - first;
  Motion out;
  out.frame_time_s = 1.0 / options.fps;
  if (n_src <= 0) {
    out.values.resize(0, skeleton.num_channels);
    return out;
  }
  // The file's frame time is rounded (0.008333 s for 120 fps): use the rate it means.
  const double src_dt = 1.0 / motion.NominalFps();
  const double duration = (n_src - 1) * src_dt;
  const int n_out = static_cast<int>(std::floor(duration * options.fps + 1e-9)) + 1;
  out.values.resize(n_out, skeleton.num_channels);
  Eigen::VectorXd a, b, o(skeleton.num_channels);
  for (int k = 0; k < n_out; ++k) {
    const double s = (k / options.fps) / src_dt;  // source frame position
    int i0 = static_cast<int>(std::floor(s + 1e-9));
    if (i0 >= n_src - 1) i0 = std::max(0, n_src - 2);
    double w = n_src == 1 ? 0.0 : s - i0;
    w = std::min(1.0, std::max(0.0, w));
    a = motion.values.row(first + i0).transpose();
    b = motion.values.row(first + std::min(i0 + 1, n_src - 1)).transpose();
    for (const SkeletonJoint& j : skeleton.joints) InterpolateJoint(j, a, b, w, &o);
    out.values.row(k) = o.transpose();
  }
  return out;
}

}  // namespace swarmcap
