#include "swarmcap/subject/label_points.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include "swarmcap/body/kinematics.h"
#include "swarmcap/geometry/rigid.h"
#include "swarmcap/geometry/rotation.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/random.h"

namespace swarmcap {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The subject's markers on its body model: forward kinematics, and a pose
// fit with the analytic Jacobian (each Euler factor's world axis crossed
// with the lever arm, as MarkerJacobian does for the 19 virtual markers).
class SubjectKinematics {
 public:
  explicit SubjectKinematics(const Subject& subject) : model_(SubjectBodyModel(subject)), data_(model_) {
    const int n = static_cast<int>(subject.markers.size());
    const Eigen::VectorXd rest = model_.RestPose();
    const Eigen::Matrix3Xd x = SubjectMarkerPositions(subject, model_, rest);
    ForwardKinematics(model_, rest, &data_);
    joint_.resize(n);
    local_.resize(n);
    for (int m = 0; m < n; ++m) {
      joint_[m] = subject.markers[m].joint;
      local_[m] = data_.joint_rotation[joint_[m]].transpose() * (x.col(m) - data_.joint_origin[joint_[m]]);
    }
    for (int k = 0; k < kNumModelJoints; ++k) {
      for (int j = k; j >= 0; j = model_.parent(j)) path_[k].push_back(j);
    }
    // The parameters that move a marker (its Jacobian's nonzero columns):
    // the root's translation, then each joint of its path's rotations.
    for (int k = 0; k < kNumModelJoints; ++k) {
      ColumnList& c = columns_[k];
      for (int a = 0; a < 3; ++a) c.param[c.size++] = a;
      for (int j : path_[k]) {
        const int first = j == 0 ? 3 : FirstParam(j);
        for (int f = 0; f < 3; ++f) c.param[c.size++] = first + f;
      }
    }
    // The knees as hinges: of each knee's three Euler factors, the one
    // whose axis at rest is closest to the body's left-right axis (flexion)
    // is free; the other two (ab/adduction, twist) are held to rest with
    // sd kKneeSd (the ankles too lost 8 % F1 on the squat's deep flexion). Without it the 3-DOF knee leaves the thigh's twist free,
    // and a thigh marker can swap for a ghost riding the thigh (the walk's
    // extra points sit 6 cm from the markers, rigid with their segments).
    constexpr double kKneeSd = 0.3;  // rad
    rest_ = rest;
    hinge_w_.setZero();
    const Eigen::Matrix3d root = data_.joint_rotation[0];
    for (int k : {kLKneeJoint, kRKneeJoint}) {
      int flexion = 0;
      double best = -1;
      for (int f = 0; f < 3; ++f) {
        const double c = std::abs((root.transpose() * data_.joint_axes[k].col(f)).x());
        if (c > best) best = c, flexion = f;
      }
      for (int f = 0; f < 3; ++f) {
        if (f != flexion) hinge_w_[FirstParam(k) + f] = 0.01 / kKneeSd;
      }
    }
  }
  SubjectKinematics(const SubjectKinematics&) = delete;
  SubjectKinematics& operator=(const SubjectKinematics&) = delete;

  int num_markers() const { return static_cast<int>(joint_.size()); }
  const BodyModel& model() const { return model_; }
  // The frames of the last Positions() or Fit().
  const BodyData& data() const { return data_; }
  // Marker m's offset in its joint's frame.
  const Eigen::Vector3d& local(int m) const { return local_[m]; }

  // Marker positions of pose q (world, metres), one column per marker.
  void Positions(const Eigen::VectorXd& q, Eigen::Matrix3Xd* x) {
    ForwardKinematics(model_, q, &data_);
    x->resize(3, num_markers());
    for (int m = 0; m < num_markers(); ++m) x->col(m) = Marker(m);
  }

  // Fits q to `target` (NaN columns: not recorded): Levenberg-Marquardt on
  // Huber(huber_m) marker residuals plus prior_w^2 |q - q0|^2 / 2 (the
  // Ceres fit's weighting: one prior sd of 0.01 / prior_w weighs as a 1 cm
  // residual). Returns the RMS residual in mm (NaN: no target).
  double Fit(const Eigen::Matrix3Xd& target, const Eigen::VectorXd& q0, double prior_w, double huber_m,
             int max_iterations, Eigen::VectorXd* q) {
    std::vector<int> used;
    for (int m = 0; m < num_markers(); ++m) {
      if (target.col(m).allFinite()) used.push_back(m);
    }
    if (used.empty()) return kNaN;
    using Mat = Eigen::Matrix<double, kNumBodyParams, kNumBodyParams>;
    using Vec = Eigen::Matrix<double, kNumBodyParams, 1>;
    double mu = 1e-3;
    double cost = Cost(target, used, q0, prior_w, huber_m, *q);
    Eigen::Matrix<double, 3, kNumBodyParams> jac;  // the marker's nonzero columns, compacted
    for (int it = 0; it < max_iterations; ++it) {
      ForwardKinematics(model_, *q, &data_);
      Mat h = Mat::Identity() * (prior_w * prior_w + 1e-8);
      Vec g = prior_w * prior_w * (*q - q0);
      h.diagonal() += hinge_w_.cwiseAbs2();
      g += hinge_w_.cwiseAbs2().cwiseProduct(*q - rest_);
      for (int m : used) {
        const Eigen::Vector3d x = Marker(m);
        const Eigen::Vector3d r = x - target.col(m);
        const double n = r.norm();
        const double w = n <= huber_m ? 1.0 : huber_m / n;
        // Only the columns of the parameters that move the marker: the
        // normal equations over them (the dense 45 x 45 product of mostly
        // zero columns cost half the labeller's time).
        const ColumnList& cl = columns_[joint_[m]];
        jac.leftCols<3>().setIdentity();
        int c = 3;
        for (int j : path_[joint_[m]]) {
          const Eigen::Vector3d lever = x - data_.joint_origin[j];
          for (int f = 0; f < 3; ++f) jac.col(c++) = data_.joint_axes[j].col(f).cross(lever);
        }
        for (int a = 0; a < cl.size; ++a) {
          const int pa = cl.param[a];
          g[pa] += w * jac.col(a).dot(r);
          for (int b = 0; b <= a; ++b) {
            const double v = w * jac.col(a).dot(jac.col(b));
            h(pa, cl.param[b]) += v;
            if (b != a) h(cl.param[b], pa) += v;
          }
        }
      }
      bool improved = false;
      for (int attempt = 0; attempt < 6 && !improved; ++attempt) {
        Mat damped = h;
        damped.diagonal() *= 1.0 + mu;
        const Vec step = -damped.ldlt().solve(g);
        const Eigen::VectorXd trial = *q + step;
        const double c = Cost(target, used, q0, prior_w, huber_m, trial);
        if (c <= cost) {
          improved = true;
          const double gain = cost - c;
          *q = trial;
          cost = c;
          mu = std::max(1e-6, mu * 0.3);
          if (step.norm() < 1e-6 || gain < 1e-12) it = max_iterations;
        } else {
          mu *= 10.0;
        }
      }
      if (!improved) break;
    }
    ForwardKinematics(model_, *q, &data_);
    double sum2 = 0;
    for (int m : used) sum2 += (Marker(m) - target.col(m)).squaredNorm();
    return 1000.0 * std::sqrt(sum2 / static_cast<double>(used.size()));
  }

 private:
  Eigen::Vector3d Marker(int m) const {
    return data_.joint_rotation[joint_[m]] * local_[m] + data_.joint_origin[joint_[m]];
  }
  double Cost(const Eigen::Matrix3Xd& target, const std::vector<int>& used, const Eigen::VectorXd& q0, double prior_w,
              double huber_m, const Eigen::VectorXd& q) {
    ForwardKinematics(model_, q, &data_);
    double c = 0.5 * prior_w * prior_w * (q - q0).squaredNorm() +
               0.5 * hinge_w_.cwiseProduct(q - rest_).squaredNorm();
    for (int m : used) {
      const double n = (Marker(m) - target.col(m)).norm();
      c += n <= huber_m ? 0.5 * n * n : huber_m * (n - 0.5 * huber_m);
    }
    return c;
  }

  BodyModel model_;
  BodyData data_;
  std::vector<int> joint_;
  std::vector<Eigen::Vector3d> local_;  // offset in the joint's frame
  std::array<std::vector<int>, kNumModelJoints> path_;  // joint ... root
  struct ColumnList {
    int size = 0;
    std::array<int, kNumBodyParams> param{};
  };
  std::array<ColumnList, kNumModelJoints> columns_;  // per joint: the parameters moving its markers
  Eigen::Matrix<double, kNumBodyParams, 1> rest_, hinge_w_;  // the knees' hinge prior
};

// Gated one-to-one assignment of `markers` (their predictions and gates)
// to the points not yet taken: Hungarian over each squared distance over
// its marker's squared gate, 'none' at 1. Writes point_of_marker and taken.
void AssignGated(const std::vector<int>& markers, const Eigen::Matrix3Xd& predicted, const std::vector<double>& gate,
                 const std::vector<Eigen::Vector3d>& pts, std::vector<int>* point_of_marker,
                 std::vector<char>* taken) {
  if (markers.empty()) return;
  // The candidate points: free, within some marker's gate.
  std::vector<int> cand;
  for (int p = 0; p < static_cast<int>(pts.size()); ++p) {
    if ((*taken)[p]) continue;
    for (int m : markers) {
      if ((predicted.col(m) - pts[p]).squaredNorm() <= gate[m] * gate[m]) {
        cand.push_back(p);
        break;
      }
    }
  }
  if (cand.empty()) return;
  const int rows = static_cast<int>(markers.size());
  const int cols = static_cast<int>(cand.size()) + rows;  // the points, then one 'none' per marker
  std::vector<double> cost(static_cast<size_t>(rows) * cols);
  for (int r = 0; r < rows; ++r) {
    const int m = markers[r];
    const double none = gate[m] * gate[m];
    double* row = cost.data() + static_cast<size_t>(r) * cols;
    for (size_t c = 0; c < cand.size(); ++c) {
      const double d2 = (predicted.col(m) - pts[cand[c]]).squaredNorm();
      row[c] = d2 <= none ? d2 / none : 3.0;
    }
    for (int c = static_cast<int>(cand.size()); c < cols; ++c) row[c] = 1.0;
  }
  const std::vector<int> col = AssignMinCost(cost, rows, cols);
  for (int r = 0; r < rows; ++r) {
    if (col[r] >= static_cast<int>(cand.size())) continue;
    const int m = markers[r], p = cand[col[r]];
    if ((predicted.col(m) - pts[p]).squaredNorm() > gate[m] * gate[m]) continue;
    (*point_of_marker)[m] = p;
    (*taken)[p] = 1;
  }
}

Eigen::Matrix3Xd Targets(const std::vector<int>& point_of_marker, const std::vector<Eigen::Vector3d>& pts,
                         const std::vector<Eigen::Vector3d>* bias) {
  Eigen::Matrix3Xd t(3, static_cast<Eigen::Index>(point_of_marker.size()));
  for (size_t m = 0; m < point_of_marker.size(); ++m) {
    if (point_of_marker[m] < 0) {
      t.col(m).setConstant(kNaN);
    } else {
      t.col(m) = pts[point_of_marker[m]] - (bias ? (*bias)[m] : Eigen::Vector3d::Zero());
    }
  }
  return t;
}

struct StartResult {
  std::vector<int> point_of_marker;
  double cost = std::numeric_limits<double>::infinity();
  Eigen::VectorXd q;
};

// ICP from one start pose: shrinking gates, assignment, fit (no prior).
StartResult Icp(SubjectKinematics& kin, const std::vector<Eigen::Vector3d>& pts, const std::vector<double>& gates,
                double final_gate, Eigen::VectorXd q) {
  const int n = kin.num_markers();
  Eigen::Matrix3Xd x;
  std::vector<int> all(n);
  for (int m = 0; m < n; ++m) all[m] = m;
  StartResult r;
  for (double g : gates) {
    kin.Positions(q, &x);
    std::vector<int> pom(n, -1);
    std::vector<char> taken(pts.size(), 0);
    AssignGated(all, x, std::vector<double>(n, g), pts, &pom, &taken);
    int found = 0;
    for (int p : pom) found += p >= 0;
    if (found < 3) break;
    kin.Fit(Targets(pom, pts, nullptr), q, 0.0, 0.01, 10, &q);
  }
  kin.Positions(q, &x);
  r.point_of_marker.assign(n, -1);
  std::vector<char> taken(pts.size(), 0);
  AssignGated(all, x, std::vector<double>(n, final_gate), pts, &r.point_of_marker, &taken);
  r.cost = 0;
  for (int m = 0; m < n; ++m) {
    const double d = r.point_of_marker[m] < 0 ? final_gate : (x.col(m) - pts[r.point_of_marker[m]]).norm();
    r.cost += d * d;
  }
  r.q = q;
  return r;
}

// Sum over `markers` of min(distance to the nearest point, gate)^2 (a
// chamfer cost: no assignment, cheap enough to score thousands of poses).
double Chamfer(const Eigen::Matrix3Xd& x, const std::vector<int>& markers, const std::vector<Eigen::Vector3d>& pts,
               double gate) {
  double c = 0;
  for (int m : markers) {
    double best = gate * gate;
    for (const Eigen::Vector3d& p : pts) best = std::min(best, (x.col(m) - p).squaredNorm());
    c += best;
  }
  return c;
}

// A limb that ICP left on a wrong minimum (a leg in swing, knee bent, fitted
// to ghosts beside it) is searched again, joint by joint from the trunk out
// (shoulder, elbow, wrist; hip, knee, ankle; neck): from each of a few best
// poses so far, random angles of the joint scored by the chamfer cost of the
// limb's markers, the best few refined by ICP of the whole body; a beam of
// the cheapest whole-body ICP costs goes on to the next joint.
void SearchLimbs(SubjectKinematics& kin, const std::vector<int>& joint_of_marker,
                 const std::vector<Eigen::Vector3d>& pts, StartResult* start) {
  constexpr double kCoarseGate = 0.15;
  constexpr int kSamples = 1000, kRefined = 3, kBeam = 3;
  const std::vector<double> refine_gates = {0.15, 0.08, 0.05};
  Rng rng(0x5eed);
  Eigen::Matrix3Xd x;
  for (int root : {kLShoulderJoint, kRShoulderJoint, kLHipJoint, kRHipJoint, kNeckJoint}) {
    std::vector<int> chain, markers;
    for (int j = 1; j < kNumModelJoints; ++j) {
      int a = j;
      while (a > 0 && a != root) a = kin.model().parent(a);
      if (a != root) continue;
      chain.push_back(j);
      for (size_t m = 0; m < joint_of_marker.size(); ++m) {
        if (joint_of_marker[m] == j) markers.push_back(static_cast<int>(m));
      }
    }
    if (markers.size() < 2) continue;
    std::vector<StartResult> beam = {*start};
    for (int j : chain) {
      std::vector<StartResult> next = beam;
      for (const StartResult& b : beam) {
        std::vector<std::pair<double, Eigen::VectorXd>> scored;
        for (int s = 0; s < kSamples; ++s) {
          Eigen::VectorXd trial = b.q;
          for (int i = 0; i < 3; ++i) trial[FirstParam(j) + i] += rng.Uniform(-std::numbers::pi, std::numbers::pi);
          kin.Positions(trial, &x);
          scored.emplace_back(Chamfer(x, markers, pts, kCoarseGate), std::move(trial));
        }
        std::partial_sort(scored.begin(), scored.begin() + kRefined, scored.end(),
                          [](const auto& l, const auto& r) { return l.first < r.first; });
        for (int k = 0; k < kRefined; ++k) next.push_back(Icp(kin, pts, refine_gates, 0.05, scored[k].second));
      }
      std::sort(next.begin(), next.end(), [](const StartResult& l, const StartResult& r) { return l.cost < r.cost; });
      if (static_cast<int>(next.size()) > kBeam) next.resize(kBeam);
      beam = std::move(next);
    }
    *start = beam.front();
  }
}

// The limbs again, by their rigid segments (the clusters a mocap system
// labels by): joint by joint from the trunk out, each segment's rotation is
// found from the points themselves. Its joint's origin is known from the
// segment above; a point is a candidate for a marker when its distance from
// that origin matches the marker's (within kReach); a pair of candidates for
// the segment's two farthest-apart markers whose distance matches theirs
// gives the rotation (Kabsch on origin and the two); one marker: the
// smallest rotation taking it onto the candidate. A beam of the candidates
// whose limb markers so far lie best on the points goes on to the next
// joint; the survivors are refined by ICP and the cheapest full cost wins.
void SearchLimbsRigid(SubjectKinematics& kin, const std::vector<int>& joint_of_marker,
                      const std::vector<Eigen::Vector3d>& pts, StartResult* start) {
  // Tolerances of a candidate's distance from the joint (kReach) and of a
  // pair's separation (kPairTol): under 10 mm of noise per axis two
  // points' distance varies by about 24 mm (sd), so tighter ones (35 and
  // 25 mm) missed the legs of the noisy walk (29.3 -> 18.9 mm); clean
  // takes label the same.
  constexpr double kReach = 0.05, kPairTol = 0.04, kScoreGate = 0.05;
  constexpr int kBeam = 12;
  const std::vector<double> refine_gates = {0.08, 0.05, 0.03};
  const BodyModel& model = kin.model();
  Eigen::Matrix3Xd x;
  for (int root : {kLShoulderJoint, kRShoulderJoint, kLHipJoint, kRHipJoint, kNeckJoint}) {
    std::vector<int> chain, limb_markers;
    for (int j = 1; j < kNumModelJoints; ++j) {
      int a = j;
      while (a > 0 && a != root) a = model.parent(a);
      if (a == root) chain.push_back(j);
    }
    std::vector<Eigen::VectorXd> beam = {start->q};
    for (int j : chain) {
      std::vector<int> markers;
      for (size_t m = 0; m < joint_of_marker.size(); ++m) {
        if (joint_of_marker[m] == j) markers.push_back(static_cast<int>(m));
      }
      limb_markers.insert(limb_markers.end(), markers.begin(), markers.end());
      if (markers.empty()) continue;
      // The two markers farthest apart (or the one).
      int a = markers[0], b = -1;
      double far = -1;
      for (int m1 : markers) {
        for (int m2 : markers) {
          const double d = (kin.local(m1) - kin.local(m2)).norm();
          if (m1 < m2 && d > far) far = d, a = m1, b = m2;
        }
      }
      std::vector<std::pair<double, Eigen::VectorXd>> scored;
      for (const Eigen::VectorXd& qb : beam) {
        kin.Positions(qb, &x);
        const BodyData& d = kin.data();
        const Eigen::Vector3d origin = d.joint_origin[j];
        const Eigen::Matrix3d frame = d.joint_rotation[model.parent(j)] * model.euler_pre(j);
        const Eigen::Matrix3d current = d.joint_rotation[j];
        auto near = [&](int m) {
          std::vector<int> c;
          const double r = kin.local(m).norm();
          for (int p = 0; p < static_cast<int>(pts.size()); ++p) {
            if (std::abs((pts[p] - origin).norm() - r) < kReach) c.push_back(p);
          }
          return c;
        };
        std::vector<Eigen::Matrix3d> rotations;
        const std::vector<int> ca = near(a);
        if (b < 0) {
          for (int p : ca) {
            const Eigen::Vector3d from = current * kin.local(a), to = pts[p] - origin;
            rotations.push_back(Eigen::Quaterniond::FromTwoVectors(from, to).toRotationMatrix() * current);
          }
        } else {
          const std::vector<int> cb = near(b);
          const double sep = (kin.local(a) - kin.local(b)).norm();
          for (int p1 : ca) {
            for (int p2 : cb) {
              if (p1 == p2 || std::abs((pts[p1] - pts[p2]).norm() - sep) > kPairTol) continue;
              Eigen::Matrix3Xd src(3, 3), dst(3, 3);
              src << Eigen::Vector3d::Zero(), kin.local(a), kin.local(b);
              dst << Eigen::Vector3d::Zero(), pts[p1] - origin, pts[p2] - origin;
              Eigen::Matrix3d r;
              Eigen::Vector3d t;
              RigidAlign(src, dst, &r, &t);
              rotations.push_back(r);
            }
          }
        }
        for (const Eigen::Matrix3d& r : rotations) {
          Eigen::VectorXd qc = qb;
          const Eigen::Matrix3d euler = frame.transpose() * r;
          MatrixToEuler(euler, model.axis_order(j).data(), qc.data() + FirstParam(j));
          kin.Positions(qc, &x);
          scored.emplace_back(Chamfer(x, limb_markers, pts, kScoreGate), std::move(qc));
        }
        kin.Positions(qb, &x);
        scored.emplace_back(Chamfer(x, limb_markers, pts, kScoreGate), qb);  // as it was
      }
      std::sort(scored.begin(), scored.end(), [](const auto& l, const auto& r) { return l.first < r.first; });
      beam.clear();
      for (size_t k = 0; k < scored.size() && static_cast<int>(beam.size()) < kBeam; ++k) {
        beam.push_back(std::move(scored[k].second));
      }
    }
    StartResult best = *start;
    for (const Eigen::VectorXd& qb : beam) {
      StartResult r = Icp(kin, pts, refine_gates, 0.05, qb);
      if (r.cost < best.cost) best = std::move(r);
    }
    *start = std::move(best);
  }
}

// The start: the subject standing at the points' centre, every heading and
// a few heights, each refined by ICP; the cheapest, its limbs searched
// again (SearchLimbs) and refined.
StartResult Start(SubjectKinematics& kin, const std::vector<int>& joint_of_marker,
                  const std::vector<Eigen::Vector3d>& pts, const PointLabelOptions& options, double* seconds) {
  const auto t0 = std::chrono::steady_clock::now();
  // The body's centre: the per-axis median (ghost points far from the body
  // do not move it), then the mean of the points within 1 m of it.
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
  std::vector<double> gates = {0.30, 0.20, 0.12, 0.08, 0.05, 0.03};
  if (options.icp_rounds < static_cast<int>(gates.size())) gates.erase(gates.begin(), gates.end() - options.icp_rounds);
  StartResult best;
  Eigen::Matrix3Xd x;
  for (int h = 0; h < options.yaw_hypotheses; ++h) {
    for (double lift : {-0.3, -0.15, 0.0, 0.15, 0.3}) {
      Eigen::VectorXd q = kin.model().RestPose();
      q.head<3>().setZero();
      q[3] = 2.0 * std::numbers::pi * h / options.yaw_hypotheses;  // yaw about the up axis
      kin.Positions(q, &x);
      q.head<3>() = centroid - x.rowwise().mean();
      q[1] += lift;
      StartResult r = Icp(kin, pts, gates, 0.05, q);
      if (r.cost < best.cost) best = std::move(r);
    }
  }
  SearchLimbsRigid(kin, joint_of_marker, pts, &best);
  SearchLimbs(kin, joint_of_marker, pts, &best);
  *seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return best;
}

// Per-marker tracking state.
struct MarkerState {
  Eigen::Vector3d last = Eigen::Vector3d::Zero(), last2 = Eigen::Vector3d::Zero();
  int last_frame = -1000000, last2_frame = -1000000;
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();  // recorded - model, smoothed
  double var_traj = 0, var_model = 0, var_fused = 0;  // running squared innovations (m^2)
};

}  // namespace

std::vector<int> AssignMinCost(const std::vector<double>& cost, int rows, int cols) {
  SWARMCAP_CHECK(rows <= cols && cost.size() == static_cast<size_t>(rows) * cols);
  // Potentials u (rows), v (cols); way: the column before on the shortest
  // augmenting path. 1-based with column 0 as the virtual start.
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> u(rows + 1, 0.0), v(cols + 1, 0.0), minv(cols + 1);
  std::vector<int> p(cols + 1, 0), way(cols + 1, 0);
  std::vector<char> used(cols + 1);
  for (int i = 1; i <= rows; ++i) {
    p[0] = i;
    int j0 = 0;
    std::fill(minv.begin(), minv.end(), inf);
    std::fill(used.begin(), used.end(), 0);
    do {
      used[j0] = 1;
      const int i0 = p[j0];
      double delta = inf;
      int j1 = 0;
      const double* row = cost.data() + static_cast<size_t>(i0 - 1) * cols;
      for (int j = 1; j <= cols; ++j) {
        if (used[j]) continue;
        const double cur = row[j - 1] - u[i0] - v[j];
        if (cur < minv[j]) minv[j] = cur, way[j] = j0;
        if (minv[j] < delta) delta = minv[j], j1 = j;
      }
      for (int j = 0; j <= cols; ++j) {
        if (used[j]) {
          u[p[j]] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {
      const int j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  std::vector<int> col_of_row(rows, -1);
  for (int j = 1; j <= cols; ++j) {
    if (p[j] > 0) col_of_row[p[j] - 1] = j - 1;
  }
  return col_of_row;
}

void KeepOlderTracks(const std::vector<std::vector<Eigen::Vector3d>>& points, double link_m, double duplicate_m,
                     std::vector<std::vector<int>>* labels) {
  const int num_frames = static_cast<int>(points.size());
  std::vector<std::vector<int>> prev_of(num_frames), next_of(num_frames), born(num_frames);
  for (int f = 0; f < num_frames; ++f) {
    prev_of[f].assign(points[f].size(), -1);
    next_of[f].assign(points[f].size(), -1);
    born[f].assign(points[f].size(), f);
  }
  for (int f = 0; f + 1 < num_frames; ++f) {
    const std::vector<Eigen::Vector3d>& a = points[f];
    const std::vector<Eigen::Vector3d>& b = points[f + 1];
    if (a.empty() || b.empty()) continue;
    std::vector<Eigen::Vector3d> pred(a.size());
    for (size_t i = 0; i < a.size(); ++i) {
      pred[i] = prev_of[f][i] >= 0 ? Eigen::Vector3d(2.0 * a[i] - points[f - 1][prev_of[f][i]]) : a[i];
    }
    auto nearest = [](const Eigen::Vector3d& x, const std::vector<Eigen::Vector3d>& set, double* d2) {
      int best = -1;
      *d2 = std::numeric_limits<double>::infinity();
      for (size_t k = 0; k < set.size(); ++k) {
        const double d = (set[k] - x).squaredNorm();
        if (d < *d2) *d2 = d, best = static_cast<int>(k);
      }
      return best;
    };
    for (size_t i = 0; i < a.size(); ++i) {
      double d2;
      const int j = nearest(pred[i], b, &d2);
      if (j < 0 || d2 > link_m * link_m) continue;
      double back;
      if (nearest(b[j], pred, &back) != static_cast<int>(i)) continue;
      next_of[f][i] = j;
      prev_of[f + 1][j] = static_cast<int>(i);
      born[f + 1][j] = born[f][i];
    }
  }
  for (int f = 1; f < num_frames; ++f) {
    std::vector<int>& now = (*labels)[f];
    const std::vector<int>& before = (*labels)[f - 1];
    for (size_t i = 0; i < before.size(); ++i) {
      const int m = before[i];
      if (m < 0) continue;
      const int a = next_of[f - 1][i];  // the track m was on, going on
      if (a < 0 || now[a] >= 0) continue;
      int b = -1;
      for (size_t k = 0; k < now.size(); ++k) {
        if (now[k] == m) b = static_cast<int>(k);
      }
      if (b < 0 || born[f][b] <= born[f][a]) continue;
      if ((points[f][a] - points[f][b]).norm() > duplicate_m) continue;
      now[a] = m;
      now[b] = -1;
    }
  }
}

namespace {

// The labels of every frame again, from the whole take (noisy points: a
// frame's own fit moves with its noise, and with it the prediction of its
// next frame): each frame's pose fitted to its labelled points, the
// fitted markers low-passed over time (6 Hz), each marker's residual from
// them low-passed harder (1 Hz: the soft tissue's slow slide; held within
// bias_limit), and every frame assigned again (one optimal one-to-one
// assignment, gate_m) to the smoothed markers plus their residuals; a
// marker left out keeps its point if that is still free. out->poses become
// the fits.
void RelabelFromSmoothedFits(SubjectKinematics& kin, const std::vector<std::vector<Eigen::Vector3d>>& points,
                             double fps, const std::vector<double>& bias_limit, double prior_w, double huber_m,
                             double gate_m, PointLabelling* out) {
  constexpr double kMarkerHz = 6.0, kResidualHz = 1.0;
  const int num_frames = static_cast<int>(points.size());
  const int num_markers = kin.num_markers();
  std::vector<Eigen::Matrix3Xd> fit(num_frames), residual(num_frames);
  for (int f = 0; f < num_frames; ++f) {
    std::vector<int> pom(num_markers, -1);
    const std::vector<int>& l = out->labels[f];
    for (size_t p = 0; p < l.size(); ++p) {
      if (l[p] >= 0) pom[l[p]] = static_cast<int>(p);
    }
    Eigen::VectorXd q = out->poses[f];
    kin.Fit(Targets(pom, points[f], nullptr), out->poses[f], prior_w, huber_m, 10, &q);
    out->poses[f] = q;
    kin.Positions(q, &fit[f]);
    residual[f].setConstant(3, num_markers, kNaN);
    for (int m = 0; m < num_markers; ++m) {
      if (pom[m] >= 0) residual[f].col(m) = points[f][pom[m]] - fit[f].col(m);
    }
  }
  const std::vector<Eigen::Matrix3Xd> smooth =
      LowPassColumns(fit, GaussianLowPassTaps(fps, kMarkerHz, num_frames), false);
  const std::vector<Eigen::Matrix3Xd> slide =
      LowPassColumns(residual, GaussianLowPassTaps(fps, kResidualHz, num_frames), true);
  std::vector<int> all(num_markers);
  for (int m = 0; m < num_markers; ++m) all[m] = m;
  const std::vector<double> gate(num_markers, gate_m);
  for (int f = 0; f < num_frames; ++f) {
    Eigen::Matrix3Xd predicted = smooth[f];
    for (int m = 0; m < num_markers; ++m) {
      if (!slide[f].col(m).allFinite()) continue;
      Eigen::Vector3d bias = slide[f].col(m);
      if (bias.norm() > bias_limit[m]) bias *= bias_limit[m] / bias.norm();
      predicted.col(m) += bias;
    }
    std::vector<int> pom(num_markers, -1);
    std::vector<char> taken(points[f].size(), 0);
    AssignGated(all, predicted, gate, points[f], &pom, &taken);
    // A marker this assignment leaves out keeps the point it had, when no
    // other marker took it (the smoothing lags a fast limb at its turns).
    std::vector<int>& l = out->labels[f];
    for (size_t p = 0; p < l.size(); ++p) {
      if (l[p] >= 0 && pom[l[p]] < 0 && !taken[p]) pom[l[p]] = static_cast<int>(p), taken[p] = 1;
    }
    l.assign(points[f].size(), -1);
    for (int m = 0; m < num_markers; ++m) {
      if (pom[m] >= 0) l[pom[m]] = m;
    }
  }
}

}  // namespace

std::vector<double> GaussianLowPassTaps(double fps, double cutoff_hz, int max_half) {
  SWARMCAP_CHECK(fps > 0.0 && cutoff_hz > 0.0 && max_half >= 0);
  const double sd = fps / (2.0 * std::numbers::pi * cutoff_hz);
  const int half = static_cast<int>(std::min(std::ceil(3.0 * sd), static_cast<double>(max_half)));
  std::vector<double> w(static_cast<size_t>(2 * half + 1));
  for (int k = -half; k <= half; ++k) w[static_cast<size_t>(k + half)] = std::exp(-0.5 * (k / sd) * (k / sd));
  return w;
}

std::vector<Eigen::Matrix3Xd> LowPassColumns(const std::vector<Eigen::Matrix3Xd>& x, const std::vector<double>& taps,
                                             bool fill_gaps) {
  const int n = static_cast<int>(x.size());
  const int half = static_cast<int>(taps.size()) / 2;
  std::vector<Eigen::Matrix3Xd> out = x;
  for (int f = 0; f < n; ++f) {
    for (Eigen::Index m = 0; m < x[f].cols(); ++m) {
      if (!fill_gaps && !x[f].col(m).allFinite()) continue;
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      double total = 0.0;
      for (int k = -half; k <= half; ++k) {
        const int g = f + k;
        if (g < 0 || g >= n || !x[g].col(m).allFinite()) continue;
        sum += taps[k + half] * x[g].col(m);
        total += taps[k + half];
      }
      out[f].col(m) = total > 0.0 ? Eigen::Vector3d(sum / total) : Eigen::Vector3d::Constant(kNaN);
    }
  }
  return out;
}

bool PointLabelOptions::IsValid(std::string* error) const {
  auto fail = [&](const char* m) {
    if (error) *error = m;
    return false;
  };
  if (!(gate_m > 0 && gate_m <= 1.0)) return fail("the labelling gate must be in (0, 1] m");
  if (!(min_gate_m > 0 && min_gate_m <= gate_m)) return fail("the smallest gate must be in (0, gate] m");
  if (icp_rounds < 1 || icp_rounds > 6) return fail("ICP rounds must be in 1..6");
  if (yaw_hypotheses < 1 || yaw_hypotheses > 360) return fail("yaw hypotheses must be in 1..360");
  if (start_candidates < 1 || start_candidates > 240) return fail("start candidates must be in 1..240");
  if (!(prior_rad >= 0 && prior_rad <= 10)) return fail("the pose prior must be in [0, 10] rad");
  if (!(fps >= 0 && std::isfinite(fps))) return fail("the points' rate must be a number >= 0 (0: unknown)");
  return true;
}

PointLabelling LabelPoints(const Subject& named, const std::vector<std::vector<Eigen::Vector3d>>& points,
                           const PointLabelOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw UsageError(error);
  SWARMCAP_CHECK(!named.markers.empty());
  // The extra points are labelled as markers and given no label at the end.
  Subject subject = named;
  const int num_named = static_cast<int>(named.markers.size());
  subject.markers.insert(subject.markers.end(), named.extra_markers.begin(), named.extra_markers.end());
  SubjectKinematics kin(subject);
  const int num_markers = kin.num_markers();
  std::vector<int> joint_of_marker(num_markers);
  for (int m = 0; m < num_markers; ++m) joint_of_marker[m] = subject.markers[m].joint;
  const int num_frames = static_cast<int>(points.size());
  PointLabelling out;
  out.labels.resize(num_frames);
  out.poses.resize(num_frames);
  out.rms_mm.assign(num_frames, kNaN);
  out.started.assign(num_frames, 0);

  // Constants (measured on the shared real trials, docs in the header):
  constexpr double kGateSigmas = 3.5;     // gate = this x the innovation's RMS (2.5 lost 9 % recall at 10 mm noise)
  constexpr double kEma = 0.1;            // running innovations
  constexpr double kDriftM = 0.002;       // residual (soft tissue, model) drift per frame, sd
  constexpr double kGapGrowthM = 0.003;   // a hidden marker's model prediction loosens by this per frame
  constexpr double kHuberM = 0.01;        // pose fit's robust scale
  constexpr double kMinBiasM = 0.015;     // a marker's residual from the model is held within this or
                                          // 2 x its calibration maximum + 5 mm
  constexpr int kLostFrames = 10;         // frames with under a third of the markers: lost
  constexpr int kRestartEvery = 25;       // at most one restart per this many frames
  constexpr double kPairRate = 0.5;       // a segment pair's distance follows the last frames (skin slides:
                                          // the walk's RTHI-RKNE goes 230-250 mm; 0.05 lagged and dropped
                                          // RTHI for 19 frames)
  constexpr double kRelabelNoiseM = 0.001;  // noisier points are labelled again from the smoothed fits
  constexpr double kRelabelSigmas = 3.0;    // their gate: this x the noise (3-D)
  constexpr int kRelabelPasses = 2;
  const double prior_w = options.prior_rad > 0 ? 0.01 / options.prior_rad : 0.0;

  std::vector<MarkerState> st(num_markers);
  std::vector<double> bias_limit(num_markers);
  for (int m = 0; m < num_markers; ++m) {
    bias_limit[m] = std::max(kMinBiasM, 2e-3 * subject.markers[m].max_mm + 0.005);
  }
  auto reset_state = [&] {
    for (MarkerState& s : st) {
      s = MarkerState{};
      s.var_traj = 0.005 * 0.005;
      s.var_model = 0.015 * 0.015;
      s.var_fused = 0.01 * 0.01;
    }
  };
  int noise_samples = 0;

  // Pairs of markers on one segment and their distance: a running mean of
  // the labelled distance from the first frame both are labelled (skin
  // slides, and a trunk that bends where the model has no spine moves its
  // markers slowly).
  struct Pair {
    int a, b;
    double mean_m;
    bool seen;
  };
  std::vector<Pair> pairs;
  std::vector<std::vector<int>> pairs_of(num_markers);
  for (int a = 0; a < num_markers; ++a) {
    for (int b = a + 1; b < num_markers; ++b) {
      // The root segment is the whole trunk here (no spine): not rigid.
      if (joint_of_marker[a] != joint_of_marker[b] || joint_of_marker[a] == kRootJoint) continue;
      const double d = (kin.local(a) - kin.local(b)).norm();
      pairs_of[a].push_back(static_cast<int>(pairs.size()));
      pairs_of[b].push_back(static_cast<int>(pairs.size()));
      pairs.push_back({a, b, d, false});
    }
  }
  constexpr double kRigidTolM = 0.01;  // + the noise: a pair's distance may change this much
  double noise_var = 0.002 * 0.002;  // per axis (m^2): the second differences' robust estimate
  // Drops, one at a time, the labelled marker that breaks the most of its
  // segment's distances (ties: the larger break), until none is broken.
  auto drop_rigid_breakers = [&](const std::vector<Eigen::Vector3d>& pts, std::vector<int>* pom,
                                 std::vector<char>* taken) {
    const double tol = kRigidTolM + kGateSigmas * std::sqrt(2.0 * noise_var);
    for (;;) {
      int worst = -1, worst_count = 0;
      double worst_break = 0;
      for (int m = 0; m < num_markers; ++m) {
        if ((*pom)[m] < 0) continue;
        int count = 0;
        double most = 0;
        for (int k : pairs_of[m]) {
          const Pair& pr = pairs[k];
          const int other = pr.a == m ? pr.b : pr.a;
          if ((*pom)[other] < 0 || !pr.seen) continue;
          const double d = (pts[(*pom)[m]] - pts[(*pom)[other]]).norm();
          const double brk = std::abs(d - pr.mean_m);
          if (brk > tol) ++count, most = std::max(most, brk);
        }
        if (count > worst_count || (count == worst_count && count > 0 && most > worst_break)) {
          worst = m, worst_count = count, worst_break = most;
        }
      }
      if (worst < 0) return;
      (*taken)[(*pom)[worst]] = 0;
      (*pom)[worst] = -1;
    }
  };
  auto update_pairs = [&](const std::vector<Eigen::Vector3d>& pts, const std::vector<int>& pom) {
    for (Pair& pr : pairs) {
      if (pom[pr.a] < 0 || pom[pr.b] < 0) continue;
      const double d = (pts[pom[pr.a]] - pts[pom[pr.b]]).norm();
      pr.mean_m = pr.seen ? pr.mean_m + kPairRate * (d - pr.mean_m) : d;
      pr.seen = true;
    }
  };

  // One run of the tracker over the frames in `order` (forward, or
  // backward from the start frame), from `first` on order[0] when given.
  auto run = [&](const std::vector<int>& order, const StartResult* first) {
  Eigen::VectorXd q = kin.model().RestPose(), prev = q, prev2 = q, vel = Eigen::VectorXd::Zero(q.size());
    bool started = false;
    int tracked = 0, last_start = -kRestartEvery, lost_run = 0;
    Eigen::Matrix3Xd x_pred, x_prev, x_fit, predicted(3, num_markers), pred_traj(3, num_markers);
    std::vector<double> gate(num_markers), second_diff;
    std::vector<char> has_traj(num_markers);
    std::vector<int> all(num_markers);
    for (int m = 0; m < num_markers; ++m) all[m] = m;
  
  for (int i = 0; i < static_cast<int>(order.size()); ++i) {
      const int f = order[i];
      const std::vector<Eigen::Vector3d>& pts = points[f];
      out.labels[f].assign(pts.size(), -1);
      std::vector<int> pom(num_markers, -1);
      std::vector<char> taken(pts.size(), 0);
      const double noise_floor = std::max(options.min_gate_m, kGateSigmas * std::sqrt(3.0 * noise_var));
      const double max_gate = std::max(options.gate_m, noise_floor);
      if (!started) {
        if (pts.size() < 3 || i - last_start < kRestartEvery) {
          out.poses[f] = q;
          continue;
        }
        StartResult s = i == 0 && first ? *first : Start(kin, joint_of_marker, pts, options, &out.start_seconds);
        q = s.q;
        pom = s.point_of_marker;
        reset_state();
        started = true;
        tracked = 0;
        last_start = i;
        lost_run = 0;
        ++out.starts;
        out.started[f] = 1;
        prev = prev2 = q;
        out.rms_mm[f] = kin.Fit(Targets(pom, pts, nullptr), q, 0.0, kHuberM, 10, &q);
        kin.Positions(q, &x_fit);
        x_pred = x_fit;
      } else {
        // 1. Predictions.
        const Eigen::VectorXd q_pred = tracked >= 2 ? Eigen::VectorXd(prev + vel) : prev;
        kin.Positions(q_pred, &x_pred);
        kin.Positions(prev, &x_prev);
        for (int m = 0; m < num_markers; ++m) {
          MarkerState& s = st[m];
          const Eigen::Vector3d model = x_pred.col(m) + s.bias;
          // An extra point's model does not loosen over its gaps: it is
          // there to claim its own point, not to be found again.
          const double gap = m >= num_named ? 0.0 : std::max(0, i - s.last_frame - 1);
          const double var_model = s.var_model + gap * kGapGrowthM * kGapGrowthM;
          has_traj[m] = s.last_frame == i - 1;
          double var = var_model;
          predicted.col(m) = model;
          if (has_traj[m]) {
            pred_traj.col(m) = s.last2_frame == i - 2 ? Eigen::Vector3d(2.0 * s.last - s.last2)
                                                       : Eigen::Vector3d(s.last + x_pred.col(m) - x_prev.col(m));
            const double wt = 1.0 / s.var_traj, wm = 1.0 / var_model;
            predicted.col(m) = (wt * pred_traj.col(m) + wm * model) / (wt + wm);
            var = s.var_fused;
          }
          gate[m] = std::clamp(kGateSigmas * std::sqrt(var), noise_floor, max_gate);
        }
        // 2. Assignment.
        AssignGated(all, predicted, gate, pts, &pom, &taken);
        // Rigid segments: a point that breaks its segment's distances is let go.
        drop_rigid_breakers(pts, &pom, &taken);
        // 3. Fit; a point far from the refitted model is let go.
        q = q_pred;
        for (int round = 0; round < 2; ++round) {
          std::vector<Eigen::Vector3d> bias(num_markers);
          for (int m = 0; m < num_markers; ++m) bias[m] = st[m].bias;
          out.rms_mm[f] = kin.Fit(Targets(pom, pts, &bias), q_pred, prior_w, kHuberM, 8, &q);
          kin.Positions(q, &x_fit);
          bool dropped = false;
          for (int m = 0; m < num_markers; ++m) {
            if (pom[m] < 0) continue;
            if ((x_fit.col(m) + st[m].bias - pts[pom[m]]).norm() > gate[m]) {
              taken[pom[m]] = 0;
              pom[m] = -1;
              dropped = true;
            }
          }
          if (!dropped) break;
        }
        // 4. Every marker again, from the refitted pose.
        const std::vector<int> before = pom;
        for (int m = 0; m < num_markers; ++m) {
          const MarkerState& s = st[m];
          const double gap = m >= num_named ? 0.0 : std::max(0, i - s.last_frame - 1);
          const double var = s.var_model + gap * kGapGrowthM * kGapGrowthM;
          predicted.col(m) = x_fit.col(m) + s.bias;
          gate[m] = std::clamp(kGateSigmas * std::sqrt(var), noise_floor, max_gate);
        }
        std::fill(pom.begin(), pom.end(), -1);
        std::fill(taken.begin(), taken.end(), 0);
        AssignGated(all, predicted, gate, pts, &pom, &taken);
        drop_rigid_breakers(pts, &pom, &taken);
        if (pom != before) {
          std::vector<Eigen::Vector3d> bias(num_markers);
          for (int m = 0; m < num_markers; ++m) bias[m] = st[m].bias;
          out.rms_mm[f] = kin.Fit(Targets(pom, pts, &bias), q_pred, prior_w, kHuberM, 4, &q);
          kin.Positions(q, &x_fit);
        }
      }
  
      // 5. Updates.
      update_pairs(pts, pom);
      const double beta = std::clamp(kDriftM * kDriftM / (kDriftM * kDriftM + noise_var), 0.05, 0.8);
      second_diff.clear();
      int found = 0;
      for (int m = 0; m < num_markers; ++m) {
        if (pom[m] < 0) continue;
        ++found;
        MarkerState& s = st[m];
        const Eigen::Vector3d& z = pts[pom[m]];
        out.labels[f][pom[m]] = m;
        if (tracked > 0) {
          const Eigen::Vector3d model = x_pred.col(m) + s.bias;
          s.var_model += kEma * ((z - model).squaredNorm() - s.var_model);
          if (has_traj[m]) {
            s.var_traj += kEma * ((z - pred_traj.col(m)).squaredNorm() - s.var_traj);
            const double wt = 1.0 / s.var_traj, wm = 1.0 / s.var_model;
            const Eigen::Vector3d fused = (wt * pred_traj.col(m) + wm * model) / (wt + wm);
            s.var_fused += kEma * ((z - fused).squaredNorm() - s.var_fused);
          }
        }
        const Eigen::Vector3d residual = z - x_fit.col(m);
        s.bias = tracked == 0 ? residual : Eigen::Vector3d(s.bias + beta * (residual - s.bias));
        // The residual the calibration saw bounds it: a marker is not let
        // drift onto a ghost beside it (soft tissue and the trunk's bending
        // are in the calibration's residuals, max_mm).
        const double n = s.bias.norm();
        if (n > bias_limit[m]) s.bias *= bias_limit[m] / n;
        if (s.last_frame == i - 1 && s.last2_frame == i - 2) {
          second_diff.push_back((z - 2.0 * s.last + s.last2).squaredNorm());
        }
        s.last2 = s.last;
        s.last2_frame = s.last_frame;
        s.last = z;
        s.last_frame = i;
      }
      if (second_diff.size() >= 5) {
        std::nth_element(second_diff.begin(), second_diff.begin() + second_diff.size() / 2, second_diff.end());
        // |a|^2 of a = z_t - 2 z_t-1 + z_t-2 is 6 sigma^2 chi^2_3; its median is 2.366 x 6 sigma^2.
        const double frame_var = second_diff[second_diff.size() / 2] / (2.366 * 6.0);
        noise_var = noise_samples == 0 ? frame_var : noise_var + 0.05 * (frame_var - noise_var);
        ++noise_samples;
      }
      out.poses[f] = q;
      // The pose's velocity, smoothed as the noise asks (clean: the last
      // step; 10 mm noise: a running mean over a few frames).
      if (tracked >= 1) {
        const double gamma = std::clamp(kDriftM * kDriftM / (kDriftM * kDriftM + noise_var), 0.3, 1.0);
        vel = tracked == 1 ? Eigen::VectorXd(q - prev) : Eigen::VectorXd(vel + gamma * (q - prev - vel));
      }
      prev2 = prev;
      prev = q;
      ++tracked;
      lost_run = 3 * found < num_markers ? lost_run + 1 : 0;
      if (lost_run >= kLostFrames) started = false;
    }
  };

  // The start frame: of a few frames spread over the first 2 s (240 frames),
  // the one whose start fits best; tracked forward to the end and backward
  // to the first frame.
  if (num_frames > 0) {
    const int span = std::min(num_frames, 240);
    const int step = std::max(1, span / options.start_candidates);
    StartResult best;
    int best_frame = -1;
    for (int f = 0; f < span; f += step) {
      if (points[f].size() < 3) continue;
      StartResult r = Start(kin, joint_of_marker, points[f], options, &out.start_seconds);
      if (r.cost < best.cost) best = std::move(r), best_frame = f;
    }
    if (best_frame < 0) best_frame = 0;
    std::vector<int> order;
    for (int f = best_frame; f < num_frames; ++f) order.push_back(f);
    run(order, best_frame >= 0 && best.q.size() > 0 ? &best : nullptr);
    if (best_frame > 0) {
      order.clear();
      for (int f = best_frame; f >= 0; --f) order.push_back(f);
      run(order, &best);
      --out.starts;  // the same start
    }
  }
  // 6. Noisy points: every frame labelled again from the smoothed fits.
  if (options.fps > 0 && std::sqrt(noise_var) > kRelabelNoiseM) {
    const double gate_m = std::max(options.min_gate_m, kRelabelSigmas * std::sqrt(3.0 * noise_var));
    for (int pass = 0; pass < kRelabelPasses; ++pass) {
      RelabelFromSmoothedFits(kin, points, options.fps, bias_limit, prior_w, kHuberM, gate_m, &out);
    }
  }
  out.noise_mm = 1000.0 * std::sqrt(noise_var);
  out.extra_markers = num_markers - num_named;
  for (std::vector<int>& l : out.labels) {
    for (int& m : l) {
      if (m >= num_named) m = -1;
    }
  }
  // Duplicates (after the extra points lost their labels: the walk's second
  // heel point is one of them, and the rule gives the heel back to the
  // older track): only where the noise lets the points be linked frame to
  // frame far more tightly than the duplicates lie apart (on the noisy
  // takes, 10 mm, the links go wrong and the rule cost up to 0.001 F1).
  constexpr double kLinkM = 0.015, kDuplicateM = 0.03;
  if (4.0 * std::sqrt(3.0 * noise_var) < 0.5 * kLinkM) KeepOlderTracks(points, kLinkM, kDuplicateM, &out.labels);
  return out;
}

bool PointPerturbation::IsValid(std::string* error) const {
  auto fail = [&](const char* m) {
    if (error) *error = m;
    return false;
  };
  if (!(detection_rate >= 0.0 && detection_rate <= 1.0)) return fail("--detection-rate must be in [0, 1]");
  if (!(false_positives_pct >= 0.0 && false_positives_pct <= 1000.0)) return fail("--false-positives must be in [0, 1000]");
  if (!(noise_mm >= 0.0 && noise_mm <= 1000.0)) return fail("--noise-mm must be in [0, 1000]");
  return true;
}

void PerturbPoints(const PointPerturbation& options, int num_markers, std::vector<std::vector<Eigen::Vector3d>>* points,
                   std::vector<std::vector<int>>* truth, std::vector<std::vector<int>>* source) {
  std::string error;
  if (!options.IsValid(&error)) throw UsageError(error);
  SWARMCAP_CHECK(points->size() == truth->size());
  const double fp_mean = options.false_positives_pct / 100.0 * num_markers;
  const double sigma = options.noise_mm / 1000.0;
  if (source) source->resize(points->size());
  for (size_t f = 0; f < points->size(); ++f) {
    std::vector<Eigen::Vector3d>& pts = (*points)[f];
    std::vector<int>& lab = (*truth)[f];
    SWARMCAP_CHECK(pts.size() == lab.size());
    Rng rng(DeriveSeed(options.seed, {static_cast<uint64_t>(f)}));
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    for (size_t p = 0; p < pts.size(); ++p) {
      if (lab[p] >= 0) lo = lo.cwiseMin(pts[p]), hi = hi.cwiseMax(pts[p]);
    }
    std::vector<std::pair<Eigen::Vector3d, std::pair<int, int>>> kept;  // point, (label, source)
    for (size_t p = 0; p < pts.size(); ++p) {
      if (lab[p] >= 0 && !rng.Bernoulli(options.detection_rate)) continue;
      kept.push_back({pts[p], {lab[p], static_cast<int>(p)}});
    }
    if (lo.allFinite()) {
      lo.array() -= 0.1;
      hi.array() += 0.1;
      const int n_fp = fp_mean > 0 ? rng.Poisson(fp_mean) : 0;
      for (int i = 0; i < n_fp; ++i) {
        const Eigen::Vector3d g(rng.Uniform(lo.x(), hi.x()), rng.Uniform(lo.y(), hi.y()), rng.Uniform(lo.z(), hi.z()));
        kept.push_back({g, {-1, -1}});
      }
    }
    if (sigma > 0) {
      for (auto& k : kept) k.first += sigma * Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal());
    }
    for (size_t i = kept.size(); i > 1; --i) {  // Fisher-Yates
      const size_t j = static_cast<size_t>(rng.Uniform() * static_cast<double>(i)) % i;
      std::swap(kept[i - 1], kept[j]);
    }
    pts.clear();
    lab.clear();
    if (source) (*source)[f].clear();
    for (const auto& k : kept) {
      pts.push_back(k.first);
      lab.push_back(k.second.first);
      if (source) (*source)[f].push_back(k.second.second);
    }
  }
}

}  // namespace swarmcap
