#include "swarmcap/geometry/rotation.h"

#include <cmath>

#include "swarmcap/util/error.h"

namespace swarmcap {

void MatrixToEuler(const Eigen::Matrix3d& r, const int order[3], double a[3]) {
  const int i = order[0], j = order[1], k = order[2];
  SWARMCAP_CHECK(i != j && j != k && i != k);
  // Sign of the permutation (i, j, k): +1 for cyclic (XYZ, YZX, ZXY).
  const double s = ((j - i + 3) % 3 == 1) ? 1.0 : -1.0;
  // For R = R_i(a) R_j(b) R_k(c): R(i,k) = s * sin(b).
  double sb = s * r(i, k);
  sb = std::max(-1.0, std::min(1.0, sb));
  a[1] = std::asin(sb);
  if (std::abs(sb) < 1.0 - 1e-12) {
    a[0] = std::atan2(-s * r(j, k), r(k, k));
    a[2] = std::atan2(-s * r(i, j), r(i, i));
  } else {
    // Gimbal lock: put all of the free rotation into a[0].
    a[2] = 0.0;
    a[0] = std::atan2(s * r(k, j), r(j, j));
  }
}

}  // namespace swarmcap
