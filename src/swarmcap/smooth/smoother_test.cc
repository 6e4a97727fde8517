#include "swarmcap/smooth/smoother.h"
#include "swarmcap/smooth/reprojection.h"

#include <gtest/gtest.h>

#include "swarmcap/body/kinematics.h"
#include "swarmcap/likelihood/likelihood_test_util.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/random.h"

namespace swarmcap {
namespace {

using testing::LikelihoodFixture;
using testing::MakeLikelihoodFixture;

PoseTrack TruthTrack(const LikelihoodFixture& fx) {
  PoseTrack t;
  for (size_t f = 0; f < fx.truth_poses.size(); ++f) {
    t.frames.push_back(static_cast<int>(f));
    t.q.push_back(fx.truth_poses[f]);
  }
  return t;
}

// Independent per-frame jitter: what a per-frame search leaves.
PoseTrack Jittered(const PoseTrack& in, double translation_m, double angle_rad, uint64_t seed) {
  PoseTrack out = in;
  Rng rng(seed);
  for (Eigen::VectorXd& q : out.q) {
    for (int i = 0; i < 3; ++i) q[i] += translation_m * rng.Normal();
    for (int i = 3; i < kNumBodyParams; ++i) q[i] += angle_rad * rng.Normal();
  }
  return out;
}

// Mean marker error (mm) of the poses against the take's truth markers.
double MeanErrorMm(const LikelihoodFixture& fx, const PoseTrack& poses) {
  BodyData data(*fx.model);
  double sum = 0.0;
  for (int i = 0; i < poses.size(); ++i) {
    ForwardKinematics(*fx.model, poses.q[i], &data);
    sum += 1000.0 * (data.markers - fx.take.truth->positions[poses.frames[i]]).colwise().norm().mean();
  }
  return sum / poses.size();
}

SmootherOptions Mode(const std::string& mode) {
  SmootherOptions o;
  std::string error;
  EXPECT_TRUE(ParseSmoothMode(mode, &o, &error)) << error;
  return o;
}

// The residuals' Jacobian: the pinhole's 2 x 3 (checked here against
// central differences) chained with the body's analytic marker Jacobian
// (checked in body/kinematics_test.cc).
TEST(Smoother, ProjectionJacobianMatchesNumericDifferences) {
  const auto fx = MakeLikelihoodFixture();
  FrameObservations obs;
  obs.SetRig(fx->take.rig);
  const Eigen::Vector3d x(0.3, 1.1, -0.2);
  for (int v = 0; v < obs.num_views(); ++v) {
    Eigen::Vector2d px, ref;
    Eigen::Matrix<double, 2, 3> jac;
    ASSERT_TRUE(ProjectUndistortedWithJacobian(obs.projector(v), x, &px, &jac));
    ASSERT_TRUE(obs.Project(v, x, &ref));
    EXPECT_LT((px - ref).norm(), 1e-9);
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d a = x, b = x;
      a[k] += 1e-6;
      b[k] -= 1e-6;
      Eigen::Vector2d pa, pb;
      Eigen::Matrix<double, 2, 3> unused;
      ProjectUndistortedWithJacobian(obs.projector(v), a, &pa, &unused);
      ProjectUndistortedWithJacobian(obs.projector(v), b, &pb, &unused);
      const Eigen::Vector2d numeric = (pa - pb) / 2e-6;
      EXPECT_LT((numeric - jac.col(k)).norm(), 1e-4 * std::max(1.0, numeric.norm())) << "view " << v << " axis " << k;
    }
  }
}

TEST(Smoother, OptionsValidation) {
  SmootherOptions o;
  std::string e;
  EXPECT_TRUE(o.IsValid(&e));
  SmootherOptions bad = o;
  bad.gate_px = 0;
  EXPECT_FALSE(bad.IsValid(&e));
  EXPECT_NE(e.find("gate_px"), std::string::npos);
  bad = o;
  bad.velocity_weight_joint = -1;
  EXPECT_FALSE(bad.IsValid(&e));
  bad = o;
  bad.lag = 0;
  EXPECT_FALSE(bad.IsValid(&e));
  bad = o;
  bad.kernel_px = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(bad.IsValid(&e));
  bad = o;
  bad.outer_iterations = 0;
  EXPECT_FALSE(bad.IsValid(&e));
  bad = o;
  bad.min_views = 0;
  EXPECT_FALSE(bad.IsValid(&e));
  EXPECT_THROW(FixedLagSmoother(*MakeLikelihoodFixture()->model, Rig{}, 25.0, bad), UsageError);
}

TEST(Smoother, ParsesTheModes) {
  SmootherOptions o;
  std::string e;
  ASSERT_TRUE(ParseSmoothMode("lag:7", &o, &e));
  EXPECT_EQ(o.mode, SmoothMode::kFixedLag);
  EXPECT_EQ(o.lag, 7);
  EXPECT_EQ(SmoothModeString(o), "lag:7");
  ASSERT_TRUE(ParseSmoothMode("offline", &o, &e));
  EXPECT_EQ(o.mode, SmoothMode::kOffline);
  EXPECT_EQ(SmoothModeString(o), "offline");
  ASSERT_TRUE(ParseSmoothMode("off", &o, &e));
  EXPECT_EQ(o.mode, SmoothMode::kOff);
  for (const char* bad : {"", "on", "lag", "lag:", "lag:0", "lag:-2", "lag:x", "lag:3x", "lag:99999999", "Offline"}) {
    EXPECT_FALSE(ParseSmoothMode(bad, &o, &e)) << bad;
    EXPECT_NE(e.find("--smooth"), std::string::npos) << bad;
  }
}

TEST(Smoother, VelocityWeightsFollowTheFrameRate) {
  SmootherOptions o;
  const Eigen::VectorXd w25 = VelocityWeights(o, 25.0);
  EXPECT_DOUBLE_EQ(w25[0], o.velocity_weight_translation);
  EXPECT_DOUBLE_EQ(w25[4], o.velocity_weight_root_rotation);
  EXPECT_DOUBLE_EQ(w25[44], o.velocity_weight_joint);
  EXPECT_NEAR(VelocityWeights(o, 100.0)[10], 8.0 * o.velocity_weight_joint, 1e-9);
}

// 20 mm of detection noise, misses and clutter; poses jittered as a
// per-frame search leaves them. Both modes must bring them closer to the
// truth, and the solve must not raise the objective it minimises.
TEST(Smoother, LowersTheErrorOfJitteredPosesOnNoisyDetections) {
  const auto fx = MakeLikelihoodFixture("builtin:walk", 0.9, 20.0, 1.0, 20.0, 3);
  const PoseTrack truth = TruthTrack(*fx);
  const PoseTrack noisy = Jittered(truth, 0.015, 0.05, 11);
  const double before = MeanErrorMm(*fx, noisy);
  for (const char* mode : {"offline", "lag:5"}) {
    SmoothSummary s;
    const PoseTrack out =
        SmoothTrackedPoses(*fx->model, fx->take.rig, fx->take.detections, 25.0, noisy, Mode(mode), &s);
    ASSERT_EQ(out.size(), noisy.size());
    EXPECT_EQ(out.frames, noisy.frames);
    const double after = MeanErrorMm(*fx, out);
    EXPECT_LT(after, 0.6 * before) << mode << ": " << before << " mm -> " << after << " mm";
    EXPECT_LE(s.cost_after, s.cost_before) << mode;
    EXPECT_GT(s.solver_iterations, 0) << mode;
    EXPECT_EQ(s.solves, std::string(mode) == "offline" ? 1 : noisy.size()) << mode;
  }
}

TEST(Smoother, NeverRaisesTheObjective) {
  const auto fx = MakeLikelihoodFixture("builtin:wave", 0.8, 40.0, 0.6, 20.0, 5);
  const PoseTrack truth = TruthTrack(*fx);
  std::vector<FrameObservations> obs(truth.size());
  SmootherWindow w;
  SmootherOptions o;
  for (int i = 0; i < truth.size(); ++i) {
    obs[i].SetRig(fx->take.rig);
    obs[i].SetFrame(fx->take.detections, i);
    w.obs.push_back(&obs[i]);
  }
  for (uint64_t seed : {1, 2, 3}) {
    const PoseTrack start = Jittered(truth, 0.03, 0.1, seed);
    w.tracked = start.q;
    std::vector<Eigen::VectorXd> poses = start.q;
    const double e0 = SmoothingCost(*fx->model, 25.0, o, w, start.q);
    const SmootherSolveSummary s = SolveSmoothingWindow(*fx->model, 25.0, o, w, &poses);
    EXPECT_DOUBLE_EQ(s.initial_cost, e0);
    EXPECT_DOUBLE_EQ(s.final_cost, SmoothingCost(*fx->model, 25.0, o, w, poses));
    EXPECT_LT(s.final_cost, 0.75 * e0) << "seed " << seed;  // measured: 0.52-0.53
    EXPECT_GE(s.outer_iterations, 1);
  }
}

// Exact detections at the truth: smoothing must not pull a clean take off
// it (the prior against the real accelerations of a walk and of a jog,
// whose pelvis bounces).
TEST(Smoother, CleanTakeStaysPut) {
  for (const char* motion : {"builtin:walk", "builtin:jog"}) {
    const auto fx = MakeLikelihoodFixture(motion, 1.0, 0.0, 0.8);
    const PoseTrack truth = TruthTrack(*fx);
    const double unsmoothed = MeanErrorMm(*fx, truth);
    for (const char* mode : {"offline", "lag:5"}) {
      const PoseTrack out =
          SmoothTrackedPoses(*fx->model, fx->take.rig, fx->take.detections, 25.0, truth, Mode(mode));
      EXPECT_LT(MeanErrorMm(*fx, out), unsmoothed + 0.3) << motion << " " << mode;
    }
  }
}

TEST(Smoother, DeterministicAndOffIsTheIdentity) {
  const auto fx = MakeLikelihoodFixture("builtin:walk", 0.9, 20.0, 0.5, 20.0, 2);
  const PoseTrack noisy = Jittered(TruthTrack(*fx), 0.01, 0.03, 4);
  for (const char* mode : {"offline", "lag:3"}) {
    const PoseTrack a = SmoothTrackedPoses(*fx->model, fx->take.rig, fx->take.detections, 25.0, noisy, Mode(mode));
    const PoseTrack b = SmoothTrackedPoses(*fx->model, fx->take.rig, fx->take.detections, 25.0, noisy, Mode(mode));
    for (int i = 0; i < a.size(); ++i) EXPECT_EQ(a.q[i], b.q[i]) << mode << " frame " << i;
  }
  SmoothSummary s;
  const PoseTrack off = SmoothTrackedPoses(*fx->model, fx->take.rig, fx->take.detections, 25.0, noisy, Mode("off"), &s);
  for (int i = 0; i < off.size(); ++i) EXPECT_EQ(off.q[i], noisy.q[i]);
  EXPECT_EQ(s.mode, "off");
  EXPECT_EQ(s.solves, 0);
}

TEST(Smoother, FixedLagEmitsEachFrameOnceWithTheDelay) {
  const auto fx = MakeLikelihoodFixture("builtin:walk", 1.0, 0.0, 0.4);
  const PoseTrack truth = TruthTrack(*fx);
  SmootherOptions o = Mode("lag:4");
  FixedLagSmoother lag(*fx->model, fx->take.rig, 25.0, o);
  std::vector<int> emitted;
  for (int i = 0; i < truth.size(); ++i) {
    const std::vector<SmoothedFrame> out = lag.Push(fx->take.detections, i, truth.q[i]);
    if (i < 4) {
      EXPECT_TRUE(out.empty()) << i;
    } else {
      ASSERT_EQ(out.size(), 1u) << i;
      EXPECT_EQ(out[0].frame, i - 4);
    }
    for (const SmoothedFrame& f : out) emitted.push_back(f.frame);
  }
  for (const SmoothedFrame& f : lag.Finish()) emitted.push_back(f.frame);
  ASSERT_EQ(static_cast<int>(emitted.size()), truth.size());
  for (int i = 0; i < truth.size(); ++i) EXPECT_EQ(emitted[i], i);
}

TEST(Smoother, RespectsJointLimits) {
  const auto fx = MakeLikelihoodFixture("builtin:walk", 0.9, 20.0, 0.4, 20.0, 6);
  const BodyModel limited = fx->model->WithLimits(AnatomicalLimits(*fx->model));
  PoseTrack noisy = Jittered(TruthTrack(*fx), 0.01, 0.3, 8);  // large enough to leave the limits
  const PoseTrack out = SmoothTrackedPoses(limited, fx->take.rig, fx->take.detections, 25.0, noisy, Mode("offline"));
  for (const Eigen::VectorXd& q : out.q) EXPECT_TRUE(limited.WithinLimits(q));
}

}  // namespace
}  // namespace swarmcap
