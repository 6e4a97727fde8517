#include "swarmcap/subject/label_points.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <tuple>

#include "swarmcap/util/error.h"

namespace swarmcap {
namespace {

// Each marker takes its nearest free point within `gate`, closest pairs
// first. Returns point_of_marker (-1: none).
std::vector<int> Assign(const Eigen::Matrix3Xd& model, const std::vector<Eigen::Vector3d>& pts, double gate) {
  std::vector<std::tuple<double, int, int>> pairs;
  for (int m = 0; m < model.cols(); ++m) {
    for (int p = 0; p < static_cast<int>(pts.size()); ++p) {
      const double d = (model.col(m) - pts[p]).norm();
      if (d <= gate) pairs.emplace_back(d, m, p);
    }
  }
  std::sort(pairs.begin(), pairs.end());
  std::vector<int> point_of_marker(model.cols(), -1);
  std::vector<char> taken(pts.size(), 0);
  for (const auto& [d, m, p] : pairs) {
    if (point_of_marker[m] >= 0 || taken[p]) continue;
    point_of_marker[m] = p;
    taken[p] = 1;
  }
  return point_of_marker;
}

struct IcpResult {
  std::vector<int> point_of_marker;
  double cost = 0.0;  // sum over markers of min(distance, gate)^2
  double rms_mm = std::numeric_limits<double>::quiet_NaN();
};

IcpResult Icp(const Subject& subject, const BodyModel& model, const std::vector<Eigen::Vector3d>& pts,
              const std::vector<double>& gates, double prior_rad, Eigen::VectorXd* q) {
  const Eigen::VectorXd predicted = *q;
  const int num_markers = static_cast<int>(subject.markers.size());
  IcpResult r;
  for (double gate : gates) {
    const std::vector<int> pom = Assign(SubjectMarkerPositions(subject, model, *q), pts, gate);
    Eigen::Matrix3Xd measured(3, num_markers);
    int n = 0;
    for (int m = 0; m < num_markers; ++m) {
      if (pom[m] < 0) {
        measured.col(m).setConstant(std::numeric_limits<double>::quiet_NaN());
      } else {
        measured.col(m) = pts[pom[m]];
        ++n;
      }
    }
    if (n < 3) break;
    // Each round from the prediction, pulled towards it (a segment whose
    // markers are missing holds its predicted pose).
    if (prior_rad > 0) *q = predicted;
    r.rms_mm = FitSubjectPose(subject, measured, q, prior_rad);
  }
  const double gate = gates.back();
  const Eigen::Matrix3Xd x = SubjectMarkerPositions(subject, model, *q);
  r.point_of_marker = Assign(x, pts, gate);
  for (int m = 0; m < num_markers; ++m) {
    const double d = r.point_of_marker[m] < 0 ? gate : (x.col(m) - pts[r.point_of_marker[m]]).norm();
    r.cost += d * d;
  }
  return r;
}

}  // namespace

bool PointLabelOptions::IsValid(std::string* error) const {
  auto fail = [&](const char* m) {
    if (error) *error = m;
    return false;
  };
  if (!(gate_m > 0 && gate_m <= 1.0)) return fail("the labelling gate must be in (0, 1] m");
  if (icp_rounds < 1 || icp_rounds > 100) return fail("ICP rounds must be in 1..100");
  if (yaw_hypotheses < 1 || yaw_hypotheses > 360) return fail("yaw hypotheses must be in 1..360");
  if (!(prior_rad >= 0 && prior_rad <= 10)) return fail("the pose prior must be in [0, 10] rad");
  return true;
}

PointLabelling LabelPoints(const Subject& subject, const std::vector<std::vector<Eigen::Vector3d>>& points,
                           const PointLabelOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw UsageError(error);
  SWARMCAP_CHECK(!subject.markers.empty());
  const BodyModel model = SubjectBodyModel(subject);
  const int num_frames = static_cast<int>(points.size());
  PointLabelling out;
  out.labels.resize(num_frames);
  out.poses.resize(num_frames);
  out.rms_mm.assign(num_frames, std::numeric_limits<double>::quiet_NaN());

  // Each frame: a wide first round (a marker lost last frame can come
  // back), then narrowing to the gate.
  std::vector<double> track_gates(options.icp_rounds, options.gate_m);
  for (int r = 0; r + 1 < options.icp_rounds; ++r) {
    track_gates[r] = options.gate_m * std::pow(2.0, options.icp_rounds - 1 - r);
  }
  const std::vector<double> first_gates = {0.30, 0.20, 0.12, 0.08, std::max(0.05, options.gate_m), options.gate_m};

  Eigen::VectorXd q = model.RestPose();
  Eigen::VectorXd prev = q, prev2 = q;
  bool started = false;
  int tracked = 0;  // frames since the start (for the velocity)
  int last_start = 0;
  constexpr int kRestartEvery = 25;
  for (int f = 0; f < num_frames; ++f) {
    const std::vector<Eigen::Vector3d>& pts = points[f];
    out.labels[f].assign(pts.size(), -1);
    IcpResult result;
    if (!started) {
      if (pts.size() < 3) {
        out.poses[f] = q;
        continue;
      }
      // The body's centre: the per-axis median (ghost points far from the
      // body do not move it), then the mean of the points within 1 m of it.
      Eigen::Vector3d median;
      for (int axis = 0; axis < 3; ++axis) {
        std::vector<double> v;
        for (const Eigen::Vector3d& p : pts) v.push_back(p[axis]);
        std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
        median[axis] = v[v.size() / 2];
      }
      Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
      int near = 0;
      for (const Eigen::Vector3d& p : pts) {
        if ((p - median).norm() < 1.0) centroid += p, ++near;
      }
      centroid = near > 0 ? Eigen::Vector3d(centroid / near) : median;
      double best = std::numeric_limits<double>::infinity();
      for (int h = 0; h < options.yaw_hypotheses; ++h) {
        for (double lift : {-0.3, -0.15, 0.0, 0.15, 0.3}) {
          // The subject standing, turned by the hypothesis, its markers'
          // centroid on the points' centre (and above or below it: ghost
          // points near the feet or the head move the centre).
          Eigen::VectorXd qh = model.RestPose();
          qh.head<3>().setZero();
          qh[3] = 2.0 * std::numbers::pi * h / options.yaw_hypotheses;  // yaw about the up axis
          qh.head<3>() = centroid - SubjectMarkerPositions(subject, model, qh).rowwise().mean();
          qh[1] += lift;
          IcpResult r = Icp(subject, model, pts, first_gates, 0.0, &qh);
          if (r.cost < best) {
            best = r.cost;
            result = r;
            q = qh;
          }
        }
      }
      started = true;
      tracked = 0;
      last_start = f;
    } else {
      q = prev;
      if (tracked >= 2) q += prev - prev2;  // constant velocity (once two frames are tracked)
      result = Icp(subject, model, pts, track_gates, options.prior_rad, &q);
    }
    int taken = 0;
    for (size_t m = 0; m < result.point_of_marker.size(); ++m) {
      if (result.point_of_marker[m] >= 0) out.labels[f][result.point_of_marker[m]] = static_cast<int>(m), ++taken;
    }
    if (started && tracked > 0 && 2 * taken < static_cast<int>(subject.markers.size()) &&
        f - last_start >= kRestartEvery) {
      // Lost (fewer than half the markers found): start again from the next
      // frame (at most every kRestartEvery frames: a start tries every hypothesis).
      started = false;
    }
    out.poses[f] = q;
    out.rms_mm[f] = result.rms_mm;
    prev2 = prev;
    prev = q;
    ++tracked;
  }
  return out;
}

double LabelScore::precision() const {
  const long d = true_positives + false_positives;
  return d == 0 ? 1.0 : static_cast<double>(true_positives) / d;
}
double LabelScore::recall() const {
  const long d = true_positives + false_negatives;
  return d == 0 ? 1.0 : static_cast<double>(true_positives) / d;
}
double LabelScore::f1() const {
  const double p = precision(), r = recall();
  return p + r == 0 ? 0.0 : 2 * p * r / (p + r);
}

LabelScore ScoreLabels(const std::vector<std::vector<int>>& estimated, const std::vector<std::vector<int>>& truth) {
  SWARMCAP_CHECK(estimated.size() == truth.size());
  LabelScore s;
  for (size_t f = 0; f < truth.size(); ++f) {
    SWARMCAP_CHECK(estimated[f].size() == truth[f].size());
    for (size_t p = 0; p < truth[f].size(); ++p) {
      const int e = estimated[f][p], t = truth[f][p];
      if (e >= 0 && e == t) {
        ++s.true_positives;
      } else {
        if (e >= 0) ++s.false_positives;
        if (t >= 0) ++s.false_negatives;
      }
    }
  }
  return s;
}

}  // namespace swarmcap
