#include "swarmcap/likelihood/likelihood.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "swarmcap/body/kinematics.h"
#include "swarmcap/camera/rig.h"
#include "swarmcap/geometry/epipolar.h"
#include "swarmcap/likelihood/likelihood_test_util.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/random.h"

namespace swarmcap {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::array<int, kNumMarkers> AllMarkers() {
  std::array<int, kNumMarkers> a{};
  for (int m = 0; m < kNumMarkers; ++m) a[m] = m;
  return a;
}

std::unique_ptr<Likelihood> Make(const std::string& type) {
  LikelihoodOptions o;
  o.type = type;
  return MakeLikelihood(o);
}

// The cost of pose q for frame `frame` of the fixture's take.
double CostAt(const Likelihood& lik, const testing::LikelihoodFixture& fx, const FrameObservations& obs,
              const Eigen::VectorXd& q) {
  BodyData data(*fx.model);
  ForwardKinematics(*fx.model, q, &data);
  return lik.Cost(obs, data);
}

// Brute-force reference of Nearest / NearestWithin: lowest index among ties.
int BruteNearest(const Eigen::Matrix2Xd& pts, const Eigen::Vector2d& q, double radius, double* d2_out) {
  int best = -1;
  double best_d2 = kInf;
  const double r2 = radius * radius;
  for (int k = 0; k < pts.cols(); ++k) {
    const double du = pts(0, k) - q.x();
    const double dv = pts(1, k) - q.y();
    const double d2 = du * du + dv * dv;
    if (d2 <= r2 && d2 < best_d2) {
      best_d2 = d2;
      best = k;
    }
  }
  *d2_out = best_d2;
  return best;
}

// ---- fixtures shared by the tests (built once: the synthesis and the fit
// take a few tens of milliseconds) ----

const testing::LikelihoodFixture& Clean() {
  static const auto fx = testing::MakeLikelihoodFixture();
  return *fx;
}
const testing::LikelihoodFixture& Cluttered() {
  static const auto fx = testing::MakeLikelihoodFixture("builtin:walk", 0.8, 40.0);
  return *fx;
}

TEST(FrameObservations, NearestEqualsBruteForceOnRandomPoints) {
  RigPreset preset;
  preset.num_cameras = 2;
  const Rig rig = Pear16Rig(preset);
  Rng rng(7);
  for (const double cell : {0.0, 6.0, 13.0, 40.0, 5000.0}) {
    for (int trial = 0; trial < 24; ++trial) {
      const int n0 = static_cast<int>(rng.UniformInt(60));
      const int n1 = trial % 5 == 0 ? 0 : 1 + static_cast<int>(rng.UniformInt(30));
      Detections det(1, 2);
      for (int view = 0; view < 2; ++view) {
        const int n = view == 0 ? n0 : n1;
        Eigen::Matrix2Xd& p = det.Mutable(0, view);
        p.resize(2, n);
        for (int k = 0; k < n; ++k) {
          if (k > 0 && rng.Uniform() < 0.15) {
            p.col(k) = p.col(rng.UniformInt(k));  // exact duplicates: ties
          } else if (rng.Uniform() < 0.3) {
            p.col(k) = Eigen::Vector2d(300 + rng.Normal() * 5, 200 + rng.Normal() * 5);  // a cluster
          } else {
            p.col(k) = Eigen::Vector2d(rng.Uniform(-50, 750), rng.Uniform(-50, 620));
          }
          if (rng.Uniform() < 0.1) p.col(k) = p.col(k).array().round();  // on cell boundaries
        }
      }
      FrameObservations obs;
      obs.SetRig(rig);
      obs.set_grid_cell_px(cell);
      // The gated fast path for one of the radii below (or none), set
      // before or after the frame.
      const double gate = std::array<double, 4>{0.0, 4.5, 25.0, 130.0}[trial % 4];
      if (trial % 2) obs.set_gate_px(gate);
      obs.SetFrame(det, 0);
      if (trial % 2 == 0) obs.set_gate_px(gate);
      for (int view = 0; view < 2; ++view) {
        const Eigen::Matrix2Xd& pts = obs.undistorted(view);
        ASSERT_EQ(pts, det.At(0, view));  // no distortion: unchanged
        for (int qi = 0; qi < 60; ++qi) {
          Eigen::Vector2d q;
          if (qi % 6 == 0 && pts.cols() > 0) {
            q = pts.col(rng.UniformInt(pts.cols()));  // exactly on a point
          } else if (qi % 6 == 1) {
            q = Eigen::Vector2d(rng.Uniform(-3000, 3000), rng.Uniform(-3000, 3000));  // far outside
          } else if (qi % 6 == 2) {
            q = Eigen::Vector2d(std::round(rng.Uniform(0, 704)), std::round(rng.Uniform(0, 576)));
          } else {
            q = Eigen::Vector2d(rng.Uniform(-100, 800), rng.Uniform(-100, 700));
          }
          double d2_ref, d2;
          const int ref = BruteNearest(pts, q, kInf, &d2_ref);
          const int got = obs.Nearest(view, q, &d2);
          ASSERT_EQ(got, ref) << "cell " << cell << " trial " << trial << " view " << view;
          ASSERT_EQ(d2, d2_ref);
          for (const double radius : {0.0, 1.0, 4.5, 25.0, 130.0, 1e5}) {
            const int ref_w = BruteNearest(pts, q, radius, &d2_ref);
            const int got_w = obs.NearestWithin(view, q, radius, &d2);
            ASSERT_EQ(got_w, ref_w) << "cell " << cell << " radius " << radius;
            ASSERT_EQ(d2, d2_ref);
          }
          // A radius exactly at a point's distance includes it.
          if (ref >= 0) {
            const double r = std::sqrt(d2_ref);
            const int got_r = obs.NearestWithin(view, q, r, &d2);
            if (r * r >= d2_ref) {
              EXPECT_EQ(got_r, ref);
            }
          }
        }
      }
    }
  }
}

TEST(FrameObservations, BuffersAreReusedAndFramesReplaced) {
  const auto& fx = Clean();
  FrameObservations obs;
  obs.SetRig(fx.take.rig);
  obs.SetFrame(fx.take.detections, 0);
  EXPECT_EQ(obs.num_views(), 4);
  for (int v = 0; v < 4; ++v) EXPECT_EQ(obs.num_detections(v), fx.take.detections.At(0, v).cols());
  obs.SetFrame(fx.take.detections, 3);
  for (int v = 0; v < 4; ++v) {
    EXPECT_EQ(obs.undistorted(v), fx.take.detections.At(3, v));
    double d2;
    const Eigen::Vector2d p = fx.take.detections.At(3, v).col(0);
    EXPECT_GE(obs.Nearest(v, p, &d2), 0);
    EXPECT_EQ(d2, 0.0);
  }
}

TEST(FrameObservations, FundamentalMatricesAndUndistortionOfADistortedRig) {
  RigPreset preset;
  preset.num_cameras = 4;
  preset.dist << -0.25, 0.08, 0.001, -0.0005, -0.01;
  const Rig rig = Pear16Rig(preset);
  // Detections: distorted projections of a few points near the centre.
  Rng rng(3);
  std::vector<Eigen::Vector3d> points;
  for (int k = 0; k < 10; ++k) points.emplace_back(rng.Uniform(-0.5, 0.5), rng.Uniform(0.2, 1.8), rng.Uniform(-0.5, 0.5));
  Detections det(1, 4);
  for (int v = 0; v < 4; ++v) {
    Eigen::Matrix2Xd& d = det.Mutable(0, v);
    d.resize(2, 10);
    for (int k = 0; k < 10; ++k) {
      Eigen::Vector2d px;
      ASSERT_TRUE(rig.cameras[v].Project(points[k], &px));
      d.col(k) = px;
    }
  }
  FrameObservations obs;
  obs.SetRig(rig);
  obs.SetFrame(det, 0);
  for (int v = 0; v < 4; ++v) {
    EXPECT_FALSE(obs.projector(v).distorted);
    EXPECT_TRUE(obs.camera(v).HasDistortion());
    EXPECT_EQ(obs.fundamental(v, v), Eigen::Matrix3d::Zero());
    for (int k = 0; k < 10; ++k) {
      Eigen::Vector2d ideal;
      ASSERT_TRUE(obs.projector(v).Project(points[k], &ideal));
      Eigen::Vector2d by_p;
      ASSERT_TRUE(obs.Project(v, points[k], &by_p));
      EXPECT_LT((by_p - ideal).norm(), 1e-9);
      EXPECT_LT((obs.undistorted(v).col(k) - ideal).norm(), 1e-6);
      // The distorted detection itself is far from the ideal pixel.
      if (k == 0) {
        EXPECT_GT((det.At(0, v).col(k) - ideal).norm(), 0.01);
      }
    }
  }
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) {
      if (i == j) continue;
      EXPECT_TRUE(obs.fundamental(i, j).isApprox(obs.fundamental(j, i).transpose(), 1e-9));
      for (int k = 0; k < 10; ++k) {
        const Eigen::Vector3d xi = obs.undistorted(i).col(k).homogeneous();
        const Eigen::Vector3d xj = obs.undistorted(j).col(k).homogeneous();
        EXPECT_LT(PointLineDistance(obs.fundamental(i, j) * xi, xj.head<2>()), 1e-5);
      }
    }
  }
}

TEST(FrameObservations, BadRigsAndDetectionsAreInputErrors) {
  FrameObservations obs;
  EXPECT_THROW(obs.SetRig(Rig{}), InputError);
  RigPreset preset;
  preset.num_cameras = 4;
  obs.SetRig(Pear16Rig(preset));
  EXPECT_THROW(obs.SetFrame(Detections(2, 3), 0), InputError);
}

TEST(RobustLikelihood, TruthPoseCostsAlmostNothingAndPerturbationsCostMore) {
  const auto& fx = Clean();
  const auto lik = Make("robust");
  EXPECT_EQ(lik->name(), "robust");
  FrameObservations obs;
  obs.SetRig(fx.take.rig);
  for (const int frame : {0, 5}) {
    obs.SetFrame(fx.take.detections, frame);
    const Eigen::VectorXd& q = fx.TruthPose(frame);
    const double truth = CostAt(*lik, fx, obs, q);
    EXPECT_LT(truth, 1e-8) << "frame " << frame;
    // One joint angle off by 0.1 rad, for joints across the body.
    for (const char* name : {"l_elbow_rx", "r_knee_rx", "l_shoulder_rz", "r_hip_ry", "neck_rx", "root_ry"}) {
      const int p = fx.model->ParamIndex(name);
      ASSERT_GE(p, 0) << name;
      for (const double delta : {0.1, -0.1}) {
        Eigen::VectorXd qp = q;
        qp[p] += delta;
        EXPECT_GT(CostAt(*lik, fx, obs, qp), truth + 1e-3) << name << " " << delta;
      }
    }
    Eigen::VectorXd qt = q;
    qt[0] += 0.05;  // 5 cm of root translation
    EXPECT_GT(CostAt(*lik, fx, obs, qt), truth + 1e-2);
  }
}

TEST(EpipolarLikelihood, TruthPoseCostsAlmostNothingOnCleanData) {
  const auto& fx = Clean();
  const auto lik = Make("epipolar");
  EXPECT_EQ(lik->name(), "epipolar");
  FrameObservations obs;
  obs.SetRig(fx.take.rig);
  for (int frame = 0; frame < fx.take.info.num_frames; ++frame) {
    obs.SetFrame(fx.take.detections, frame);
    EXPECT_LT(CostAt(*lik, fx, obs, fx.TruthPose(frame)), 1e-6) << "frame " << frame;
  }
  // A pose far off picks inconsistent detections.
  obs.SetFrame(fx.take.detections, 0);
  Eigen::VectorXd q = fx.TruthPose(0);
  q[fx.model->ParamIndex("l_shoulder_rz")] += 0.8;
  q[fx.model->ParamIndex("r_knee_rx")] += 0.8;
  EXPECT_GT(CostAt(*lik, fx, obs, q), 0.05);
}

TEST(EpipolarLikelihood, TinyPerturbationsSitOnAPlateau) {
  const auto& fx = Clean();
  const auto lik = Make("epipolar");
  FrameObservations obs;
  obs.SetRig(fx.take.rig);
  obs.SetFrame(fx.take.detections, 2);
  const Eigen::VectorXd& q = fx.TruthPose(2);
  BodyData a(*fx.model), b(*fx.model);
  ForwardKinematics(*fx.model, q, &a);
  // Nearest detection of every marker in every view.
  auto assignment = [&](const BodyData& d) {
    std::vector<int> ids;
    for (int m = 0; m < kNumMarkers; ++m) {
      for (int v = 0; v < obs.num_views(); ++v) {
        Eigen::Vector2d px;
        double d2;
        ids.push_back(obs.Project(v, Eigen::Vector3d(d.markers.col(m)), &px) ? obs.Nearest(v, px, &d2) : -2);
      }
    }
    return ids;
  };
  const std::vector<int> base_ids = assignment(a);
  const double base = lik->Cost(obs, a);
  int tested = 0;
  for (int p = 3; p < kNumBodyParams; p += 4) {
    Eigen::VectorXd qp = q;
    qp[p] += 1e-4;
    ForwardKinematics(*fx.model, qp, &b);
    ASSERT_NE(a.markers, b.markers);  // the pose did move
    if (assignment(b) != base_ids) continue;
    ++tested;
    EXPECT_EQ(lik->Cost(obs, b), base) << fx.model->param_names()[p];
  }
  EXPECT_GE(tested, 8);
  // The robust likelihood, in contrast, sees the move.
  const auto robust = Make("robust");
  Eigen::VectorXd qp = q;
  qp[fx.model->ParamIndex("l_elbow_rx")] += 1e-4;
  ForwardKinematics(*fx.model, qp, &b);
  EXPECT_GT(robust->Cost(obs, b), robust->Cost(obs, a));
}

TEST(RobustLikelihood, MissesAndFalsePositivesAreBoundedByTheMissPenalty) {
  const auto& fx = Cluttered();
  ASSERT_GT(fx.summary.missed, 0);
  ASSERT_GT(fx.summary.false_detections, 0);
  LikelihoodOptions o;
  const auto lik = MakeLikelihood(o);
  const double c2 = o.kernel_scale_px * o.kernel_scale_px;
  const double miss = std::log1p(o.gate_px * o.gate_px / c2);  // per view, unitless
  FrameObservations obs;
  obs.SetRig(fx.take.rig);
  for (int frame = 0; frame < fx.take.info.num_frames; ++frame) {
    obs.SetFrame(fx.take.detections, frame);
    const Eigen::VectorXd& q = fx.TruthPose(frame);
    BodyData data(*fx.model);
    ForwardKinematics(*fx.model, q, &data);
    // (marker, view) pairs whose own detection is missing.
    int missing = 0;
    for (int m = 0; m < kNumMarkers; ++m) {
      for (int v = 0; v < 4; ++v) {
        Eigen::Vector2d px;
        double d2;
        if (!obs.Project(v, Eigen::Vector3d(data.markers.col(m)), &px) || obs.Nearest(v, px, &d2) < 0 || d2 > 1e-8) {
          ++missing;
        }
      }
    }
    const double fraction = missing / (4.0 * kNumMarkers);
    EXPECT_GT(fraction, 0.0);
    const double truth = lik->Cost(obs, data);
    EXPECT_LE(truth, fraction * miss + 1e-6) << "frame " << frame;
    EXPECT_LT(truth, 0.4 * miss);
    // Still lower than at perturbed poses.
    for (const char* name : {"l_elbow_rx", "r_knee_rx", "root_ry"}) {
      Eigen::VectorXd qp = q;
      qp[fx.model->ParamIndex(name)] += 0.1;
      EXPECT_GT(CostAt(*lik, fx, obs, qp), truth) << name << " frame " << frame;
    }
  }
}

TEST(Likelihood, EmptyViewsAreLeftOutOrPenalised) {
  const auto& fx = Clean();
  Take take = fx.take;
  take.detections.Mutable(1, 2).resize(2, 0);  // view 2 of frame 1 sees nothing
  FrameObservations obs;
  obs.SetRig(take.rig);
  obs.SetFrame(take.detections, 1);
  double d2;
  EXPECT_EQ(obs.Nearest(2, Eigen::Vector2d(300, 300), &d2), -1);
  EXPECT_EQ(d2, kInf);
  EXPECT_EQ(obs.NearestWithin(2, Eigen::Vector2d(300, 300), 50, &d2), -1);
  BodyData data(*fx.model);
  ForwardKinematics(*fx.model, fx.TruthPose(1), &data);
  // epipolar: the three other views still agree.
  EXPECT_LT(Make("epipolar")->Cost(obs, data), 1e-6);
  // robust: one view in four is a miss for every marker.
  LikelihoodOptions o;
  const double miss = std::log1p(o.gate_px * o.gate_px / (o.kernel_scale_px * o.kernel_scale_px));
  EXPECT_NEAR(MakeLikelihood(o)->Cost(obs, data), miss / 4, 1e-6);
  o.miss_penalty_px2 = 32.0;
  EXPECT_NEAR(MakeLikelihood(o)->Cost(obs, data), 32.0 / (o.kernel_scale_px * o.kernel_scale_px) / 4, 1e-6);
}

TEST(RobustLikelihood, ScoresFollowTheirDefinition) {
  const auto& fx = Cluttered();
  FrameObservations obs;
  obs.SetRig(fx.take.rig);
  obs.SetFrame(fx.take.detections, 3);
  LikelihoodOptions o;
  o.kernel_scale_px = 2.5;
  o.gate_px = 18.0;
  const auto lik = MakeLikelihood(o);
  lik->ConfigureObservations(&obs);
  const double c2 = o.kernel_scale_px * o.kernel_scale_px;
  Rng rng(21);
  BodyData data(*fx.model);
  int matched = 0, missed = 0;
  for (int trial = 0; trial < 10; ++trial) {
    Eigen::VectorXd q = fx.TruthPose(3);
    for (int p = 0; p < kNumBodyParams; ++p) q[p] += 0.03 * rng.Normal();
    ForwardKinematics(*fx.model, q, &data);
    std::array<double, kNumMarkers> scores;
    lik->MarkerScores(obs, data, AllMarkers(), scores.data());
    for (int m = 0; m < kNumMarkers; ++m) {
      double sum = 0.0;
      for (int v = 0; v < 4; ++v) {
        Eigen::Vector2d px;
        double d2 = kInf;
        int id = -1;
        if (obs.Project(v, Eigen::Vector3d(data.markers.col(m)), &px)) id = BruteNearest(obs.undistorted(v), px, o.gate_px, &d2);
        if (id < 0) {
          sum += std::log1p(o.gate_px * o.gate_px / c2);
          ++missed;
        } else {
          sum += std::log1p(d2 / c2);
          ++matched;
        }
      }
      EXPECT_NEAR(scores[m], sum / 4, 1e-13) << MarkerName(m);
    }
  }
  EXPECT_GT(matched, 100);
  EXPECT_GT(missed, 10);
}

TEST(Likelihood, MarkerScoresDoNotDependOnTheSubsetAskedFor) {
  const auto& fx = Cluttered();
  FrameObservations obs;
  obs.SetRig(fx.take.rig);
  obs.SetFrame(fx.take.detections, 4);
  Eigen::VectorXd q = fx.TruthPose(4);
  q[fx.model->ParamIndex("r_elbow_rx")] += 0.2;
  BodyData data(*fx.model);
  ForwardKinematics(*fx.model, q, &data);
  LikelihoodOptions with_epi;
  with_epi.epipolar_weight = 0.5;
  for (const LikelihoodOptions& o : {LikelihoodOptions{}, with_epi,
                                      [] { LikelihoodOptions e; e.type = "epipolar"; return e; }()}) {
    const auto lik = MakeLikelihood(o);
    std::array<double, kNumMarkers> all, some;
    some.fill(-7.0);
    lik->MarkerScores(obs, data, AllMarkers(), all.data());
    const std::array<int, 3> subset = {kRHand, kPelvis, kRElbow};
    lik->MarkerScores(obs, data, subset, some.data());
    for (int m = 0; m < kNumMarkers; ++m) {
      if (m == kRHand || m == kPelvis || m == kRElbow) {
        EXPECT_EQ(some[m], all[m]);
      } else {
        EXPECT_EQ(some[m], -7.0);  // untouched
      }
      EXPECT_GE(all[m], 0.0);
    }
  }
}

TEST(RobustLikelihood, EpipolarTermAveragesTheKernelOverEveryViewPair) {
  const auto& fx = Cluttered();
  FrameObservations obs;
  obs.SetRig(fx.take.rig);
  obs.SetFrame(fx.take.detections, 1);
  Eigen::VectorXd q = fx.TruthPose(1);
  q[fx.model->ParamIndex("l_knee_rx")] += 0.05;
  BodyData data(*fx.model);
  ForwardKinematics(*fx.model, q, &data);
  LikelihoodOptions plain;
  LikelihoodOptions with_epi = plain;
  with_epi.epipolar_weight = 2.0;
  std::array<double, kNumMarkers> a, b;
  MakeLikelihood(plain)->MarkerScores(obs, data, AllMarkers(), a.data());
  MakeLikelihood(with_epi)->MarkerScores(obs, data, AllMarkers(), b.data());
  const double c2 = plain.kernel_scale_px * plain.kernel_scale_px;
  const double miss = std::log1p(plain.gate_px * plain.gate_px / c2);
  int pairs_missing = 0;
  // By hand: the mean over the 6 view pairs of the kernel of d_se between
  // the gated detections, or the miss penalty when a view has none.
  for (int m = 0; m < kNumMarkers; ++m) {
    std::array<int, 4> ids;
    for (int v = 0; v < 4; ++v) {
      Eigen::Vector2d px;
      double d2;
      ids[v] = obs.Project(v, Eigen::Vector3d(data.markers.col(m)), &px)
                   ? BruteNearest(obs.undistorted(v), px, plain.gate_px, &d2)
                   : -1;
    }
    double sum = 0;
    for (int i = 0; i < 4; ++i) {
      for (int j = i + 1; j < 4; ++j) {
        if (ids[i] < 0 || ids[j] < 0) {
          sum += miss;
          ++pairs_missing;
          continue;
        }
        const double d = SymmetricEpipolarDistance(obs.fundamental(i, j), obs.undistorted(i).col(ids[i]),
                                                   obs.undistorted(j).col(ids[j]));
        sum += std::log1p(d * d / c2);
      }
    }
    EXPECT_NEAR(b[m] - a[m], 2.0 * sum / 6, 1e-9) << MarkerName(m);
  }
  EXPECT_GT(pairs_missing, 0);
}

TEST(RobustLikelihood, GatedFastPathGivesTheSameScores) {
  const auto& fx = Cluttered();
  LikelihoodOptions with_epi;
  with_epi.epipolar_weight = 0.5;
  for (const LikelihoodOptions& o : {LikelihoodOptions{}, with_epi}) {
    const auto lik = MakeLikelihood(o);
    FrameObservations plain, fast;
    plain.SetRig(fx.take.rig);
    fast.SetRig(fx.take.rig);
    lik->ConfigureObservations(&fast);
    EXPECT_EQ(fast.gate_px(), o.gate_px);
    EXPECT_EQ(plain.gate_px(), 0.0);
    Rng rng(5);
    for (int frame = 0; frame < fx.take.info.num_frames; ++frame) {
      plain.SetFrame(fx.take.detections, frame);
      fast.SetFrame(fx.take.detections, frame);
      BodyData data(*fx.model);
      for (int trial = 0; trial < 20; ++trial) {
        Eigen::VectorXd q = fx.TruthPose(frame);
        for (int p = 0; p < kNumBodyParams; ++p) q[p] += (trial % 3) * 0.05 * rng.Normal();
        ForwardKinematics(*fx.model, q, &data);
        std::array<double, kNumMarkers> a, b;
        lik->MarkerScores(plain, data, AllMarkers(), a.data());
        lik->MarkerScores(fast, data, AllMarkers(), b.data());
        ASSERT_EQ(a, b) << "frame " << frame << " trial " << trial;
      }
    }
  }
}

TEST(FrameObservations, PairDistancesTabulatedOrNotAgreeWithTheGeometry) {
  RigPreset preset;
  preset.num_cameras = 4;
  const Rig rig = Pear16Rig(preset);
  Rng rng(9);
  for (const int n : {12, 150}) {  // 6 * 150^2 pairs exceed the table
    Detections det(1, 4);
    for (int v = 0; v < 4; ++v) {
      Eigen::Matrix2Xd& p = det.Mutable(0, v);
      p.resize(2, n);
      for (int k = 0; k < n; ++k) p.col(k) = Eigen::Vector2d(rng.Uniform(0, 704), rng.Uniform(0, 576));
    }
    FrameObservations obs;
    obs.SetRig(rig);
    obs.SetFrame(det, 0);
    for (int t = 0; t < 200; ++t) {
      const int i = static_cast<int>(rng.UniformInt(3));
      const int j = i + 1 + static_cast<int>(rng.UniformInt(3 - i));
      const int a = static_cast<int>(rng.UniformInt(n)), b = static_cast<int>(rng.UniformInt(n));
      const Eigen::Vector2d pa = obs.undistorted(i).col(a), pb = obs.undistorted(j).col(b);
      const double d2 = obs.PairDistance2(i, a, j, b);
      EXPECT_EQ(d2, FrameObservations::SymmetricEpipolarDistance2(obs.fundamental(i, j), pa.data(), pb.data()));
      const double ref = SymmetricEpipolarDistance(obs.fundamental(i, j), pa, pb);
      EXPECT_NEAR(std::sqrt(d2), ref, 1e-9 * (1 + ref));
    }
  }
}

TEST(LikelihoodOptions, ValidationAndFactoryErrors) {
  LikelihoodOptions o;
  std::string error;
  EXPECT_TRUE(o.IsValid(&error)) << error;
  auto bad = [&](auto change, const char* what) {
    LikelihoodOptions b;
    change(b);
    std::string e;
    EXPECT_FALSE(b.IsValid(&e)) << what;
    EXPECT_NE(e.find(what), std::string::npos) << e;
    EXPECT_THROW(MakeLikelihood(b), UsageError) << what;
  };
  const double nan = std::nan("");
  bad([](LikelihoodOptions& b) { b.type = "nearest"; }, "type");
  bad([](LikelihoodOptions& b) { b.type = ""; }, "type");
  bad([](LikelihoodOptions& b) { b.epipolar_scale = 0; }, "epipolar_scale");
  bad([&](LikelihoodOptions& b) { b.epipolar_scale = nan; }, "epipolar_scale");
  bad([](LikelihoodOptions& b) { b.gate_px = -1; }, "gate_px");
  bad([](LikelihoodOptions& b) { b.gate_px = kInf; }, "gate_px");
  bad([](LikelihoodOptions& b) { b.kernel_scale_px = 0; }, "kernel_scale_px");
  bad([&](LikelihoodOptions& b) { b.miss_penalty_px2 = nan; }, "miss_penalty_px2");
  bad([](LikelihoodOptions& b) { b.epipolar_weight = -0.5; }, "epipolar_weight");
  o.type = "epipolar";
  EXPECT_EQ(MakeLikelihood(o)->name(), "epipolar");
  o.type = "robust";
  o.miss_penalty_px2 = 0.0;  // allowed: a miss costs nothing
  EXPECT_EQ(MakeLikelihood(o)->name(), "robust");
  try {
    LikelihoodOptions b;
    b.type = "bogus";
    MakeLikelihood(b);
    FAIL();
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("bogus"), std::string::npos);
  }
}

}  // namespace
}  // namespace swarmcap
