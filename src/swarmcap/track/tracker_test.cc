#include "swarmcap/track/tracker.h"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <memory>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "swarmcap/body/joint_mapping.h"
#include "swarmcap/body/kinematics.h"
#include "swarmcap/body/source_markers.h"
#include "swarmcap/eval/metrics.h"
#include "swarmcap/io/bvh.h"
#include "swarmcap/synth/synthesize.h"
#include "swarmcap/track/oracle_fit.h"
#include "swarmcap/track/track_output.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap {
namespace {

namespace fs = std::filesystem;

std::string TempDir(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("swarmcap_tracker_test_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  return p.string();
}

// A short built-in take whose truth is exactly representable by the model.
struct Fixture {
  Take take;
  std::unique_ptr<BodyModel> model;
};

std::unique_ptr<Fixture> MakeFixture(const std::string& motion = "builtin:walk", double duration_s = 0.6,
                                     double fps = 25.0) {
  auto fx = std::make_unique<Fixture>();
  SynthOptions o;
  o.motion = motion;
  o.builtin_duration_s = duration_s;
  o.fps = fps;
  o.truth = "model";
  fx->take = Synthesize(o);
  fx->model = std::make_unique<BodyModel>(BuildTakeBodyModel(fx->take));
  return fx;
}

double MaxFrameErrorMm(const EvalResult& e) {
  double m = 0;
  for (const FrameEval& f : e.per_frame) m = std::max(m, f.mean_mm);
  return m;
}

TEST(TrackerOptions, DefaultsAreThePapersPlusOursAndValid) {
  TrackerOptions o;
  std::string error;
  EXPECT_TRUE(o.IsValid(&error)) << error;
  EXPECT_EQ(o.algorithm, "apso");
  EXPECT_EQ(o.config, "base");
  EXPECT_EQ(o.sigma_angle_rad, 0.1);
  EXPECT_EQ(o.root_refine_factor, 0.1);
  EXPECT_TRUE(o.refine_root);
  EXPECT_EQ(o.init, "truth");
  // Ours, beyond the paper.
  EXPECT_EQ(o.prediction, "constant-velocity");
  EXPECT_TRUE(o.include_center);
  EXPECT_GT(o.point_prior_weight, 0.0);
  EXPECT_TRUE(o.refine);
  EXPECT_GT(o.recovery_sweeps, 0);
  o.algorithm = "pso";
  EXPECT_TRUE(o.IsValid(&error)) << error;
  // The paper's tracker keeps everything else.
  o.seed = 9;
  const TrackerOptions p = TrackerOptions::Paper(o);
  EXPECT_TRUE(p.IsValid(&error)) << error;
  EXPECT_EQ(p.prediction, "zero-velocity");
  EXPECT_FALSE(p.include_center);
  EXPECT_EQ(p.point_prior_weight, 0.0);
  EXPECT_FALSE(p.refine);
  EXPECT_EQ(p.recovery_sweeps, 0);
  EXPECT_EQ(p.seed, 9u);
  EXPECT_EQ(p.algorithm, "pso");
  // The noise model: automatic for ours, off (the fixed thresholds) for the paper's.
  EXPECT_TRUE(o.NoiseAuto());
  EXPECT_EQ(p.noise_px, 0.0);
}

TEST(NoiseScaledOptions, RaisesEveryThresholdWithTheNoiseNeverBelowTheBase) {
  const TrackerOptions base;
  // No noise, or little: the base as it is.
  for (double px : {0.0, -1.0, 0.5}) {
    const TrackerOptions o = NoiseScaledOptions(base, px, 0.004);
    EXPECT_EQ(o.likelihood.kernel_scale_px, base.likelihood.kernel_scale_px) << px;
    EXPECT_EQ(o.likelihood.gate_px, base.likelihood.gate_px) << px;
    EXPECT_EQ(o.auto_init.triangulation.epipolar_threshold_px, base.auto_init.triangulation.epipolar_threshold_px);
    EXPECT_EQ(o.refine_options.gate_px, base.refine_options.gate_px) << px;
    EXPECT_EQ(o.point_prior_scale_m, base.point_prior_scale_m) << px;
  }
  // 8 px (40 mm at the subject of a tight rig): every one grows.
  const TrackerOptions o = NoiseScaledOptions(base, 8.0, 0.004);
  EXPECT_DOUBLE_EQ(o.likelihood.kernel_scale_px, 10.0);
  EXPECT_DOUBLE_EQ(o.likelihood.gate_px, 48.0);
  EXPECT_DOUBLE_EQ(o.auto_init.triangulation.epipolar_threshold_px, 32.0);
  EXPECT_DOUBLE_EQ(o.auto_init.triangulation.reprojection_threshold_px, 20.0);
  EXPECT_DOUBLE_EQ(o.refine_options.gate_px, 40.0);
  EXPECT_DOUBLE_EQ(o.refine_options.huber_px, 8.0);
  EXPECT_DOUBLE_EQ(o.quality.match_px, 24.0);
  EXPECT_DOUBLE_EQ(o.point_prior_scale_m, 2.0 * 8.0 * 0.004);
  // What does not depend on the noise stays.
  EXPECT_EQ(o.sigma_angle_rad, base.sigma_angle_rad);
  EXPECT_EQ(o.auto_init.triangulation.min_views, base.auto_init.triangulation.min_views);
}

TEST(PredictCenter, ExtrapolatesHalfTheVelocityWithinTheLimits) {
  const auto fx = MakeFixture("builtin:jog", 0.2);
  const BodyModel& model = *fx->model;
  TrackerOptions o;
  ASSERT_EQ(o.velocity_factor, 0.5);
  Eigen::VectorXd a = Eigen::VectorXd::Zero(kNumBodyParams), b = a;
  b[0] = 0.2;   // root x moved 0.2 m
  b[10] = 0.1;  // an angle moved 0.1 rad
  // No frame before the previous one: the previous estimate.
  EXPECT_TRUE(PredictCenter(o, model, b, Eigen::VectorXd()) == b);
  Eigen::VectorXd c = PredictCenter(o, model, b, a);
  EXPECT_DOUBLE_EQ(c[0], 0.3);
  EXPECT_DOUBLE_EQ(c[10], 0.15);
  EXPECT_NEAR((c - b).cwiseAbs().sum(), 0.1 + 0.05, 1e-15);
  // Zero velocity: the previous estimate.
  o.prediction = "zero-velocity";
  EXPECT_TRUE(PredictCenter(o, model, b, a) == b);
  // Clamped into the joint limits.
  o.prediction = "constant-velocity";
  o.velocity_factor = 1.0;
  const BodyModel limited = model.WithLimits(AnatomicalLimits(model));
  const JointLimits& lim = limited.limits();
  int k = -1;
  for (int i = 6; i < kNumBodyParams && k < 0; ++i) {
    if (std::isfinite(lim.upper[i])) k = i;
  }
  ASSERT_GE(k, 0);
  a.setZero();
  b.setZero();
  b[k] = lim.upper[k];
  a[k] = lim.upper[k] - 0.3;
  c = PredictCenter(o, limited, b, a);
  EXPECT_EQ(c[k], lim.upper[k]);
  EXPECT_EQ(PredictCenter(o, model, b, a)[k], lim.upper[k] + 0.3);  // no limits: not clamped
}

TEST(TrackerOptions, BadValuesAreRejectedWithAReason) {
  auto rejects = [](auto edit, const char* what) {
    TrackerOptions o;
    edit(o);
    std::string error;
    EXPECT_FALSE(o.IsValid(&error)) << what;
    EXPECT_FALSE(error.empty()) << what;
  };
  rejects([](TrackerOptions& o) { o.algorithm = "simplex"; }, "algorithm");
  rejects([](TrackerOptions& o) { o.config = "config4"; }, "config");
  rejects([](TrackerOptions& o) { o.recovery_sweeps = -1; }, "recovery sweeps");
  rejects([](TrackerOptions& o) { o.recovery_ratio = 0.5; }, "recovery ratio");
  rejects([](TrackerOptions& o) { o.recovery_sigma_scale = 0; }, "recovery sigma");
  rejects([](TrackerOptions& o) { o.prediction = "kalman"; }, "prediction");
  rejects([](TrackerOptions& o) { o.velocity_factor = 1.5; }, "velocity factor");
  rejects([](TrackerOptions& o) { o.likelihood.type = "chamfer"; }, "likelihood");
  rejects([](TrackerOptions& o) { o.particles[0] = -1; }, "particles");
  rejects([](TrackerOptions& o) { o.iterations[5] = -2; }, "iterations");
  rejects([](TrackerOptions& o) { o.sigma_angle_rad = 0; }, "sigma angle");
  rejects([](TrackerOptions& o) { o.sigma_translation_m = -0.1; }, "sigma translation");
  rejects([](TrackerOptions& o) { o.sigma_translation_m = NAN; }, "sigma translation nan");
  rejects([](TrackerOptions& o) { o.p0_scale = -1; }, "p0 scale");
  rejects([](TrackerOptions& o) { o.root_refine_factor = 0; }, "root factor 0");
  rejects([](TrackerOptions& o) { o.root_refine_factor = 1.5; }, "root factor 1.5");
  rejects([](TrackerOptions& o) { o.threads = 0; }, "threads");
  rejects([](TrackerOptions& o) { o.point_prior_weight = -1; }, "point prior weight");
  rejects([](TrackerOptions& o) { o.point_prior_scale_m = 0; }, "point prior scale");
  rejects([](TrackerOptions& o) { o.init = "gt"; }, "init");
  rejects([](TrackerOptions& o) { o.auto_init.yaw_hypotheses = 0; }, "yaw hypotheses");
  rejects([](TrackerOptions& o) { o.auto_init.triangulation.min_views = 1; }, "min views");
}

TEST(TrackerOptions, BudgetsArePresetsWithOverrides) {
  TrackerOptions o;
  StageBudgets b = o.Budgets();
  EXPECT_EQ(b[0].particles, 80);
  EXPECT_EQ(b[4].iterations, 10);
  EXPECT_EQ(b[5].particles, 30);
  o.config = "config3";
  o.particles[2] = 7;
  o.iterations[5] = 3;
  b = o.Budgets();
  EXPECT_EQ(b[0].particles, 400);
  EXPECT_EQ(b[0].iterations, 2);
  EXPECT_EQ(b[2].particles, 7);
  EXPECT_EQ(b[2].iterations, 2);
  EXPECT_EQ(b[5].particles, 30);
  EXPECT_EQ(b[5].iterations, 3);
}

TEST(TrackerOptions, P0IsDoubledAtTwelveFps) {
  TrackerOptions o;
  EXPECT_EQ(o.P0Scale(25.0), 1.0);
  EXPECT_EQ(o.P0Scale(13.0), 1.0);
  EXPECT_EQ(o.P0Scale(12.5), 2.0);
  EXPECT_EQ(o.P0Scale(12.0), 2.0);
  o.p0_scale = 3.0;
  EXPECT_EQ(o.P0Scale(25.0), 3.0);
  EXPECT_EQ(o.P0Scale(12.0), 3.0);
}

TEST(Tracker, InvalidOptionsAreUsageErrors) {
  const auto fx = MakeFixture("builtin:walk", 0.1);
  TrackerOptions o;
  o.config = "huge";
  EXPECT_THROW(Tracker(*fx->model, fx->take.rig, 25.0, o), UsageError);
  EXPECT_THROW(TrackTake(fx->take, *fx->model, o), UsageError);
  o = TrackerOptions();
  EXPECT_THROW(Tracker(*fx->model, fx->take.rig, 0.0, o), InputError);
}

TEST(Tracker, StagesSearchThePartitionsWithTheRootRefinedAtATenthOfSigma) {
  const auto fx = MakeFixture("builtin:walk", 0.2);
  TrackerOptions o;
  Tracker t(*fx->model, fx->take.rig, 25.0, o);
  ASSERT_EQ(t.stage_params(0).size(), 6u);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(t.stage_params(0)[i], i);
    EXPECT_DOUBLE_EQ(t.stage_sigma(0)[i], i < 3 ? 0.05 : 0.1);
  }
  for (int s = 1; s < kNumPartitions; ++s) {
    const BodyPartition& part = fx->model->partitions()[fx->model->PartitionIndex(kStageNames[s])];
    ASSERT_EQ(t.stage_params(s).size(), 6 + part.params.size()) << kStageNames[s];
    for (int i = 0; i < 6; ++i) {
      EXPECT_EQ(t.stage_params(s)[i], i);
      EXPECT_DOUBLE_EQ(t.stage_sigma(s)[i], i < 3 ? 0.005 : 0.01);
    }
    for (size_t k = 0; k < part.params.size(); ++k) {
      EXPECT_EQ(t.stage_params(s)[6 + k], part.params[k]);
      EXPECT_DOUBLE_EQ(t.stage_sigma(s)[6 + k], 0.1);
    }
  }
  EXPECT_EQ(t.stage_params(1).size(), 15u);  // left arm: 9 + the root's 6
  EXPECT_EQ(t.stage_params(5).size(), 9u);   // head: 3 + 6

  o.refine_root = false;
  Tracker plain(*fx->model, fx->take.rig, 12.0, o);
  EXPECT_EQ(plain.stage_params(1).size(), 9u);
  EXPECT_EQ(plain.stage_params(5).size(), 3u);
  EXPECT_EQ(plain.p0_scale(), 2.0);
  EXPECT_DOUBLE_EQ(plain.stage_sigma(1)[0], 0.1 * std::sqrt(2.0));
  EXPECT_DOUBLE_EQ(plain.sigma()[0], 0.05 * std::sqrt(2.0));
}

// A take whose truth the model represents exactly is tracked to < 1 mm:
// the swarm finds the basin, the gradient refinement its bottom.
TEST(Tracker, TracksAModelTruthTakeFromTheTruth) {
  const auto fx = MakeFixture("builtin:walk", 1.0);
  TrackerOptions o;
  ASSERT_TRUE(o.refine);
  const TrackResult r = TrackTake(fx->take, *fx->model, o);
  ASSERT_EQ(r.poses.size(), fx->take.detections.num_frames());
  ASSERT_EQ(r.frames.size(), static_cast<size_t>(r.poses.size()));
  const EvalResult e = Evaluate(*fx->take.truth, r.markers);
  EXPECT_LT(e.mean_mm, 1.0);
  EXPECT_LT(MaxFrameErrorMm(e), 1.0);
  EXPECT_EQ(e.mmta_pct, 100.0);
  EXPECT_EQ(r.init.mode, "truth");
  EXPECT_LT(r.init.fit_rms_mm, 0.01);
  // Frame 0 starts at the truth, which particle 0 keeps.
  EXPECT_LT(e.per_frame[0].mean_mm, 0.01);
  int refined = 0;
  for (const FrameEstimate& f : r.frames) {
    EXPECT_EQ(f.evaluations, 5 * 800 + 300 + 1) << "frame " << f.frame;  // + the refined pose's cost
    EXPECT_GE(f.fitness, 0.0);
    EXPECT_GT(f.ms, 0.0);
    EXPECT_GE(f.ms, f.refine_ms);
    EXPECT_EQ(f.q.size(), kNumBodyParams);
    refined += f.refined ? 1 : 0;
  }
  EXPECT_GT(refined, r.poses.size() / 2);
}

// The paper's tracker (no refinement) cannot get below 1 mm: the random
// step of its annealed PSO never falls below sqrt(0.2) sigma (a_n >= 0.2),
// so one frame of the base configuration started exactly at the truth
// lands about 13 mm away (10 mm with 80 x 50, 5 mm with sigma halved). The
// next test shows that the likelihood is not the limit: its optimum is the
// truth.
TEST(Tracker, WithoutRefinementThePapersTrackerStaysWithinTwoCentimetres) {
  const auto fx = MakeFixture("builtin:walk", 1.0);
  TrackerOptions o;
  o.refine = false;
  o.recovery_sweeps = 0;  // the paper's fixed budget
  const TrackResult r = TrackTake(fx->take, *fx->model, o);
  const EvalResult e = Evaluate(*fx->take.truth, r.markers);
  EXPECT_LT(e.mean_mm, 20.0);
  EXPECT_GT(e.mean_mm, 1.0);
  EXPECT_LT(MaxFrameErrorMm(e), 30.0);
  EXPECT_EQ(e.mmta_pct, 100.0);
  for (const FrameEstimate& f : r.frames) {
    EXPECT_EQ(f.evaluations, 5 * 800 + 300) << "frame " << f.frame;
    EXPECT_EQ(f.refine_ms, 0.0);
    EXPECT_FALSE(f.refined);
  }
}

// The defaults without the refinement and the recovery: every frame spends
// exactly the configuration's budget (5 x 800 + 300 evaluations).
TrackerOptions FixedBudget() {
  TrackerOptions o;
  o.refine = false;
  o.recovery_sweeps = 0;
  return o;
}

// Poses proposed from elsewhere (TrackTake's proposals): the truth's fit
// replaces the paper's search, which cannot reach it, on most frames; a
// pose far off never does and leaves the tracking bit for bit as it was.
TEST(Tracker, ProposalsReplaceTheSearchOnlyWhenTheyCostClearlyLess) {
  const auto fx = MakeFixture("builtin:walk", 0.6);
  TrackerOptions o = FixedBudget();
  const TrackResult plain = TrackTake(fx->take, *fx->model, o);
  const int n = plain.poses.size();
  const OracleFitResult fit = FitTakeToTruth(fx->take, *fx->model);
  ASSERT_EQ(fit.poses.size(), n);
  const TrackResult good = TrackTake(fx->take, *fx->model, o, {}, nullptr, &fit.poses.q);
  int won = 0;
  for (const FrameEstimate& f : good.frames) {
    won += f.proposal_won ? 1 : 0;
    EXPECT_EQ(f.evaluations, 5 * 800 + 300 + 1) << "frame " << f.frame;  // + the proposal's cost
  }
  EXPECT_GT(won, n / 2);
  const double plain_mm = Evaluate(*fx->take.truth, plain.markers).mean_mm;
  EXPECT_LT(Evaluate(*fx->take.truth, good.markers).mean_mm, 0.5 * plain_mm);
  std::vector<Eigen::VectorXd> far(static_cast<size_t>(n), fx->model->RestPose());
  for (Eigen::VectorXd& q : far) q[0] += 3.0;
  const TrackResult bad = TrackTake(fx->take, *fx->model, o, {}, nullptr, &far);
  for (int i = 0; i < n; ++i) {
    EXPECT_FALSE(bad.frames[static_cast<size_t>(i)].proposal_won) << i;
    EXPECT_TRUE(bad.poses.q[static_cast<size_t>(i)] == plain.poses.q[static_cast<size_t>(i)]) << i;
  }
  const std::vector<Eigen::VectorXd> none;  // empty: none proposed
  EXPECT_TRUE(TrackTake(fx->take, *fx->model, o, {}, nullptr, &none).poses.q.back() == plain.poses.q.back());
  far.pop_back();
  EXPECT_THROW(TrackTake(fx->take, *fx->model, o, {}, nullptr, &far), UsageError);
}

// TrackerOptions::proposals_first: a trusted proposal is kept without a
// search (the truth's fit, from the third frame on: frame 0 is the
// initialisation and frame 1 has no tracked frame to compare with); one
// that costs a jump over the last frames is never trusted, and then every
// pose is the plain tracker's, bit for bit, at one more evaluation a frame.
TEST(Tracker, ProposalsFirstSkipTheSearchOnlyWhenTheProposalIsTrusted) {
  const auto fx = MakeFixture("builtin:walk", 0.6);
  TrackerOptions o = FixedBudget();
  EXPECT_FALSE(o.proposals_first);
  const TrackResult plain = TrackTake(fx->take, *fx->model, o);
  const int n = plain.poses.size();
  const OracleFitResult fit = FitTakeToTruth(fx->take, *fx->model);
  o.proposals_first = true;
  const TrackResult first = TrackTake(fx->take, *fx->model, o, {}, nullptr, &fit.poses.q);
  for (int i = 0; i < n; ++i) {
    const FrameEstimate& f = first.frames[static_cast<size_t>(i)];
    EXPECT_EQ(f.searched, i < 2) << i;
    EXPECT_EQ(f.evaluations, f.searched ? 5 * 800 + 300 + 1 : 1) << i;
    if (!f.searched) {
      EXPECT_TRUE(f.proposal_won) << i;
      EXPECT_TRUE(f.q == fit.poses.q[static_cast<size_t>(i)]) << i;
      EXPECT_EQ(f.status, "tracked") << i;
    }
  }
  const double plain_mm = Evaluate(*fx->take.truth, plain.markers).mean_mm;
  EXPECT_LT(Evaluate(*fx->take.truth, first.markers).mean_mm, 0.5 * plain_mm);
  std::vector<Eigen::VectorXd> far(static_cast<size_t>(n), fx->model->RestPose());
  for (Eigen::VectorXd& q : far) q[0] += 3.0;
  const TrackResult bad = TrackTake(fx->take, *fx->model, o, {}, nullptr, &far);
  for (int i = 0; i < n; ++i) {
    const FrameEstimate& f = bad.frames[static_cast<size_t>(i)];
    EXPECT_TRUE(f.searched) << i;
    EXPECT_FALSE(f.proposal_won) << i;
    EXPECT_EQ(f.evaluations, plain.frames[static_cast<size_t>(i)].evaluations + 1) << i;
    EXPECT_TRUE(bad.poses.q[static_cast<size_t>(i)] == plain.poses.q[static_cast<size_t>(i)]) << i;
  }
  // The filters carry their particles between frames: no skipped search.
  o.algorithm = "pf";
  std::string error;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("proposals first"), std::string::npos) << error;
}

// TrackerOptions::point_fit_proposal: the estimate fitted to the frame's
// triangulated points (clean: the markers themselves) is offered after
// the search; off (the default and --paper's) the tracking is as before.
TEST(Tracker, ThePointFitProposalReplacesAClearlyWorseSearch) {
  const auto fx = MakeFixture("builtin:walk", 0.6);
  TrackerOptions o = FixedBudget();
  EXPECT_FALSE(o.point_fit_proposal);
  EXPECT_FALSE(TrackerOptions::Paper(TrackerOptions{}).point_fit_proposal);
  const TrackResult plain = TrackTake(fx->take, *fx->model, o);
  o.point_fit_proposal = true;
  const TrackResult fitted = TrackTake(fx->take, *fx->model, o);
  int won = 0;
  for (const FrameEstimate& f : fitted.frames) won += f.proposal_won ? 1 : 0;
  EXPECT_GT(won, fitted.poses.size() / 2);
  EXPECT_LT(Evaluate(*fx->take.truth, fitted.markers).mean_mm, 0.5 * Evaluate(*fx->take.truth, plain.markers).mean_mm);
  for (const FrameEstimate& f : plain.frames) EXPECT_FALSE(f.proposal_won);
}

TEST(Tracker, TheResidualErrorIsTheOptimizersNotTheLikelihoods) {
  const auto fx = MakeFixture("builtin:walk", 0.3);
  const OracleFitResult truth = FitTakeToTruth(fx->take, *fx->model);
  TrackerOptions o;
  o.refine = false;  // the swarm's own result
  const TrackResult r = TrackTake(fx->take, *fx->model, o);
  Tracker t(*fx->model, fx->take.rig, 25.0, o);
  for (int f = 1; f < r.poses.size(); ++f) {
    t.SetFrame(fx->take.detections, f);
    const Eigen::VectorXd& q_true = truth.poses.q[f];
    const Eigen::VectorXd& q_est = r.poses.q[f];
    const double at_truth = t.Cost(q_true);
    EXPECT_LT(at_truth, 1e-6) << "frame " << f;
    EXPECT_GT(r.frames[f].fitness, 100 * at_truth + 1e-3) << "frame " << f;
    // Walking from the estimate to the truth only lowers the cost.
    double previous = t.Cost(q_est);
    for (double a : {0.25, 0.5, 0.75, 1.0}) {
      const double c = t.Cost(q_est + a * (q_true - q_est));
      EXPECT_LT(c, previous) << "frame " << f << " step " << a;
      previous = c;
    }
  }
}

TEST(Tracker, FitnessIsTheFullCostOfTheEstimate) {
  const auto fx = MakeFixture("builtin:wave", 0.2);
  TrackerOptions o;
  const TrackResult r = TrackTake(fx->take, *fx->model, o);
  Tracker t(*fx->model, fx->take.rig, 25.0, o);
  for (const FrameEstimate& f : r.frames) {
    t.SetFrame(fx->take.detections, f.frame);
    EXPECT_NEAR(t.Cost(f.q), f.fitness, 1e-12 * (1 + f.fitness)) << f.frame;
  }
}

TEST(Tracker, ResultsDoNotDependOnTheThreadCount) {
  const auto fx = MakeFixture("builtin:jump", 0.12);
  TrackerOptions o;
  o.seed = 7;
  o.iterations.fill(4);  // fewer OpenMP regions: quick on a loaded machine
  o.threads = 1;
  const TrackResult one = TrackTake(fx->take, *fx->model, o);
  o.threads = 2;
  const TrackResult three = TrackTake(fx->take, *fx->model, o);
  ASSERT_EQ(one.poses.size(), three.poses.size());
  for (int f = 0; f < one.poses.size(); ++f) {
    EXPECT_TRUE(one.poses.q[f] == three.poses.q[f]) << "frame " << f;
    EXPECT_EQ(one.frames[f].fitness, three.frames[f].fitness) << "frame " << f;
  }
  // And the seed matters.
  o.seed = 8;
  const TrackResult other = TrackTake(fx->take, *fx->model, o);
  EXPECT_FALSE(other.poses.q.back() == one.poses.q.back());
}

TEST(Tracker, DetectionsThatDoNotMatchTheRigAreInputErrors) {
  auto fx = MakeFixture("builtin:walk", 0.2);
  TrackerOptions o;
  Take bad = fx->take;
  bad.rig.cameras.pop_back();
  EXPECT_THROW(TrackTake(bad, *fx->model, o), InputError);
  Take no_truth = fx->take;
  no_truth.truth.reset();
  EXPECT_THROW(TrackTake(no_truth, *fx->model, o), InputError);
}

TEST(Tracker, TheEpipolarLikelihoodAndClassicPsoRun) {
  const auto fx = MakeFixture("builtin:walk", 0.2);
  TrackerOptions o;
  o.likelihood.type = "epipolar";
  o.algorithm = "classic-pso";
  const TrackResult r = TrackTake(fx->take, *fx->model, o);
  ASSERT_EQ(r.poses.size(), fx->take.detections.num_frames());
  for (const FrameEstimate& f : r.frames) {
    EXPECT_TRUE(f.q.allFinite());
    EXPECT_TRUE(std::isfinite(f.fitness));
    EXPECT_EQ(f.evaluations, 4301);
  }
}

// The unstaged algorithms search all 45 parameters in one stage with the
// configuration's whole budget, and follow a short clean walk (loosely:
// without the partitioning they are much less precise, the paper's point).
TEST(Tracker, UnstagedAlgorithmsSpendTheSameBudgetInOneStage) {
  const auto fx = MakeFixture("builtin:walk", 0.12);
  for (const char* algorithm : {"pso", "pf", "apf", "pa"}) {
    SCOPED_TRACE(algorithm);
    TrackerOptions o;
    o.algorithm = algorithm;
    o.recovery_sweeps = 0;  // the same budget on every frame
    ASSERT_FALSE(o.Staged());
    const StageBudget b = o.UnstagedBudget();
    EXPECT_EQ(b.evaluations(), 4300);
    Tracker t(*fx->model, fx->take.rig, 25.0, o);
    EXPECT_EQ(t.num_stages(), 1);
    EXPECT_STREQ(t.stage_name(0), "all");
    EXPECT_EQ(t.stage_params(0).size(), static_cast<size_t>(kNumBodyParams));
    const TrackResult r = TrackTake(fx->take, *fx->model, o);
    EXPECT_EQ(r.num_stages, 1);
    EXPECT_STREQ(StageName(r.num_stages, 0), "all");
    const EvalResult e = Evaluate(*fx->take.truth, r.markers);
    EXPECT_GE(e.mmta_pct, 75.0);
    EXPECT_LT(e.mean_mm, 60.0);
    for (const FrameEstimate& f : r.frames) {
      // The filters evaluate their weighted mean once more; + the refined pose.
      const long extra = std::string(algorithm) == "pso" ? 1 : 2;
      EXPECT_EQ(f.evaluations, 4300 + extra) << "frame " << f.frame;
      EXPECT_TRUE(f.q.allFinite());
    }
  }
  // The filters never get the recovery's sweeps (their state carries).
  {
    auto jumpy = MakeFixture("builtin:walk", 0.12);
    jumpy->take.detections.Mutable(2, 0).row(0).array() += 30.0;
    TrackerOptions o;
    o.algorithm = "pf";
    const TrackResult r = TrackTake(jumpy->take, *jumpy->model, o);
    for (const FrameEstimate& f : r.frames) EXPECT_EQ(f.recovery_sweeps, 0) << f.frame;
  }
  TrackerOptions o;
  o.algorithm = "apf";
  o.particles[0] = 700;
  o.iterations[0] = 5;  // the paper's APF
  EXPECT_EQ(o.UnstagedBudget().evaluations(), 3500);
  o.algorithm = "simplex";
  EXPECT_FALSE(o.IsValid(nullptr));
}

// pagmo2's peers run through the same tracker: staged in the six stages
// with the configuration's budgets, unstaged in one stage of 4300; they
// follow a short clean walk. Without pagmo2 their names are refused with
// a reason.
TEST(Tracker, PagmoPeersRunStagedAndUnstaged) {
  for (const char* algorithm : {"pagmo-pso", "pagmo-cmaes", "pagmo-pso-unstaged", "pagmo-cmaes-unstaged"}) {
    SCOPED_TRACE(algorithm);
    const TrackerAlgorithm* a = FindTrackerAlgorithm(algorithm);
    ASSERT_NE(a, nullptr);
    TrackerOptions o;
    o.algorithm = algorithm;
    o.recovery_sweeps = 0;
    std::string error;
    if (!HavePagmo()) {
      EXPECT_FALSE(TrackerAlgorithmAvailable(*a));
      EXPECT_FALSE(o.IsValid(&error));
      EXPECT_NE(error.find("SWARMCAP_WITH_PAGMO"), std::string::npos) << error;
      continue;
    }
    ASSERT_TRUE(o.IsValid(&error)) << error;
    const bool staged = std::string(algorithm).find("unstaged") == std::string::npos;
    EXPECT_EQ(o.Staged(), staged);
    const auto fx = MakeFixture("builtin:walk", 0.12);
    const TrackResult r = TrackTake(fx->take, *fx->model, o);
    EXPECT_EQ(r.num_stages, staged ? kNumPartitions : 1);
    const EvalResult e = Evaluate(*fx->take.truth, r.markers);
    EXPECT_GE(e.mmta_pct, staged ? 95.0 : 75.0);
    EXPECT_LT(e.mean_mm, staged ? 25.0 : 60.0);
    for (const FrameEstimate& f : r.frames) {
      // The budget (4300; cmaes: lambda divides every stage's 800 and the
      // unstaged 4300) + the refined pose's evaluation.
      EXPECT_EQ(f.evaluations, 4301) << "frame " << f.frame;
      EXPECT_TRUE(f.q.allFinite());
    }
  }
}

// A frame whose cost jumps gets the recovery's extra sweeps, which run from
// the previous estimate and are counted; the result is never worse than
// without them.
TEST(Tracker, RecoveryRunsExtraSweepsWhenTheCostJumps) {
  auto fx = MakeFixture("builtin:walk", 0.2);
  // Frame 3's detections of view 0 are shifted by 30 px: its cost jumps.
  Detections& d = fx->take.detections;
  d.Mutable(3, 0).row(0).array() += 30.0;
  TrackerOptions o;
  o.recovery_sweeps = 0;
  const TrackResult plain = TrackTake(fx->take, *fx->model, o);
  o.recovery_sweeps = 2;
  const TrackResult rec = TrackTake(fx->take, *fx->model, o);
  ASSERT_EQ(plain.frames.size(), rec.frames.size());
  for (size_t f = 0; f < rec.frames.size(); ++f) {
    EXPECT_EQ(plain.frames[f].recovery_sweeps, 0);
    if (f == 3) {
      EXPECT_EQ(rec.frames[f].recovery_sweeps, 2);
      EXPECT_EQ(rec.frames[f].evaluations, 3 * 4301);
      EXPECT_LE(rec.frames[f].fitness, plain.frames[f].fitness);
    } else if (f < 3) {
      EXPECT_EQ(rec.frames[f].recovery_sweeps, 0) << f;
      EXPECT_TRUE(rec.frames[f].q == plain.frames[f].q) << f;
    }
  }
}

// Frame 0 starts at the initialisation (here the truth, a near-zero cost
// no tracked frame reaches): it is not the recovery's reference, or every
// frame after it would "recover" (issue 13).
TEST(Tracker, TheInitFrameIsNotTheRecoveryReference) {
  const auto fx = MakeFixture("builtin:walk", 0.2);
  TrackerOptions o;
  o.refine = false;
  const TrackResult r = TrackTake(fx->take, *fx->model, o);
  ASSERT_GE(r.frames.size(), 2u);
  // What the old reference would have triggered on.
  ASSERT_GT(r.frames[1].fitness, o.recovery_ratio * r.frames[0].fitness + o.recovery_margin);
  EXPECT_EQ(r.frames[1].recovery_sweeps, 0);
  EXPECT_EQ(r.frames[1].evaluations, 4300);
}

TEST(Tracker, ThePointPriorAddsToTheCostButNotAtTheTruth) {
  const auto fx = MakeFixture("builtin:walk", 0.3);
  TrackerOptions o;
  o.point_prior_weight = 1.0;
  o.refine = false;  // the estimate stays off the truth, where the prior is > 0
  const TrackResult r = TrackTake(fx->take, *fx->model, o);
  const EvalResult e = Evaluate(*fx->take.truth, r.markers);
  EXPECT_LT(e.mean_mm, 20.0);
  EXPECT_EQ(e.mmta_pct, 100.0);
  // The prior is zero at the truth (every point is a marker) and positive
  // elsewhere.
  const OracleFitResult truth = FitTakeToTruth(fx->take, *fx->model);
  TrackerOptions plain = o;
  plain.point_prior_weight = 0.0;
  Tracker t(*fx->model, fx->take.rig, 25.0, plain);
  t.SetFrame(fx->take.detections, 2);
  const double plain_truth = t.Cost(truth.poses.q[2]);
  const double plain_est = t.Cost(r.poses.q[2]);
  const std::vector<TriangulatedPoint> pts = TriangulateDetections(fx->take.rig, fx->take.detections, 2);
  Eigen::Matrix3Xd m(3, static_cast<Eigen::Index>(pts.size()));
  for (size_t i = 0; i < pts.size(); ++i) m.col(static_cast<Eigen::Index>(i)) = pts[i].position;
  t.SetPointPrior(m, 0.02, 1.0);
  EXPECT_NEAR(t.Cost(truth.poses.q[2]), plain_truth, 1e-9);
  EXPECT_GT(t.Cost(r.poses.q[2]), plain_est + 1e-3);
  EXPECT_NEAR(t.Cost(r.poses.q[2]), r.frames[2].fitness, 1e-12);
  // A tracker whose options ask for the prior sets it on every SetFrame.
  Tracker with_prior(*fx->model, fx->take.rig, 25.0, o);
  with_prior.SetFrame(fx->take.detections, 2);
  EXPECT_NEAR(with_prior.Cost(r.poses.q[2]), r.frames[2].fitness, 1e-12);
}

TEST(Tracker, EstimatesTheDetectionNoiseFromTheTake) {
  // 4 px of pixel noise per axis, misses and clutter; tracked from the truth.
  SynthOptions so;
  so.motion = "builtin:walk";
  so.builtin_duration_s = 0.4;
  so.truth = "model";
  so.noise_px = 4.0;
  so.detection_rate = 0.9;
  so.false_positives_pct = 20.0;
  so.seed = 2;
  const Take take = Synthesize(so);
  const BodyModel model = BuildTakeBodyModel(take);
  TrackerOptions o;
  o.config = "config1";
  const TrackResult r = TrackTake(take, model, o);
  EXPECT_EQ(r.noise_mode, "auto");
  // The pose absorbs part of the noise; fit_factor gives most of it back.
  EXPECT_NEAR(r.noise_px, 4.0, 1.0);
  EXPECT_GT(r.noise_options.likelihood.gate_px, o.likelihood.gate_px - 1e-9);
  EXPECT_DOUBLE_EQ(r.noise_options.auto_init.triangulation.epipolar_threshold_px, 4.0 * r.noise_px);
  // Frame 0 is searched with the estimate of the initial pose already.
  EXPECT_GT(r.frames[0].noise_px, 2.5);
  for (const FrameEstimate& f : r.frames) EXPECT_GT(f.prior_points, 5) << f.frame;
  // A given value is used as it is; 0 is the fixed thresholds.
  o.noise_px = 3.0;
  const TrackResult fixed = TrackTake(take, model, o);
  EXPECT_EQ(fixed.noise_mode, "fixed");
  for (const FrameEstimate& f : fixed.frames) EXPECT_EQ(f.noise_px, 3.0);
  o.noise_px = 0.0;
  const TrackResult off = TrackTake(take, model, o);
  EXPECT_EQ(off.noise_mode, "off");
  EXPECT_EQ(off.noise_options.likelihood.gate_px, o.likelihood.gate_px);
  const nlohmann::json j = NoiseJson(o, off);
  EXPECT_EQ(j["mode"], "off");
  EXPECT_EQ(j["derived"]["gate_px"].get<double>(), o.likelihood.gate_px);
}

TEST(Tracker, RecenterFitsTheCentreToTheTriangulatedPoints) {
  const auto fx = MakeFixture("builtin:walk", 0.2);
  const BodyModel& model = *fx->model;
  const Eigen::VectorXd truth = FitTakeToTruth(fx->take, model).poses.q[2];
  TrackerOptions o;
  o.recenter = true;
  Tracker t(model, fx->take.rig, fx->take.info.fps, o);
  t.SetFrame(fx->take.detections, 2);
  ASSERT_GE(t.prior_points(), o.recenter_min_points);
  // A centre 6 cm and 0.15 rad away is fitted back onto the points.
  Eigen::VectorXd center = truth;
  center[0] += 0.06;
  center[3] += 0.15;
  long evaluations = 0;
  EXPECT_TRUE(t.Recenter(&center, &evaluations));
  EXPECT_EQ(evaluations, 2);
  BodyData a(model), b(model);
  ForwardKinematics(model, center, &a);
  ForwardKinematics(model, truth, &b);
  EXPECT_LT((a.markers - b.markers).colwise().norm().mean(), 0.005);
  // Off (the default), or without enough points: nothing.
  o.recenter = false;
  Tracker off(model, fx->take.rig, fx->take.info.fps, o);
  off.SetFrame(fx->take.detections, 2);
  Eigen::VectorXd same = truth;
  same[0] += 0.06;
  EXPECT_FALSE(off.Recenter(&same));
  EXPECT_EQ(same[0], truth[0] + 0.06);
}

TEST(TrackOutput, SourceFramesReproduceTheModelsMarkers) {
  const auto fx = MakeFixture("builtin:jump", 0.4);
  const OracleFitResult fit = FitTakeToTruth(fx->take, *fx->model);
  const MotionClip clip = EstimateMotionClip(*fx->model, fx->take.subject, fit.poses, 25.0);
  const SourceMarkerSet markers =
      SourceMarkerSet::Make(clip.skeleton, MapSkeleton(clip.skeleton, ""));
  ASSERT_EQ(clip.motion.num_frames(), fit.poses.size());
  for (int f = 0; f < fit.poses.size(); ++f) {
    const Eigen::Matrix3Xd m = markers.Compute(clip.skeleton, clip.motion.values.row(f).transpose());
    EXPECT_LT((m - fit.markers.positions[f]).cwiseAbs().maxCoeff(), 1e-9) << "frame " << f;
  }
}

TEST(TrackOutput, TheFolderHoldsEveryFileAndTheBvhMatchesTheMarkers) {
  const auto fx = MakeFixture("builtin:walk", 0.4);
  const std::string take_dir = TempDir("take"), out = TempDir("out");
  WriteTake(fx->take, take_dir);
  TrackerOptions o;
  o.threads = 1;
  int calls = 0;
  const TrackReport rep = TrackTakeToFolder(take_dir, out, o, "", [&](int done, int total) {
    ++calls;
    EXPECT_EQ(done, calls);
    EXPECT_EQ(total, fx->take.detections.num_frames());
  });
  EXPECT_EQ(calls, fx->take.detections.num_frames());
  for (const char* f : {"poses.csv", "markers.csv", "motion.bvh", "frames.csv", "summary.json"}) {
    EXPECT_TRUE(fs::exists(fs::path(out) / f)) << f;
  }
  const nlohmann::json s = nlohmann::json::parse(ReadFileToString(out + "/summary.json"));
  for (const char* k : {"algorithm", "likelihood", "config", "seed", "threads", "init", "frames",
                        "evaluations_per_frame", "median_ms", "p95_ms", "stage_ms", "eval", "stages",
                        "motion_model"}) {
    EXPECT_TRUE(s.contains(k)) << k;
  }
  EXPECT_EQ(s["algorithm"], "apso");
  EXPECT_EQ(s["likelihood"], "robust");
  EXPECT_EQ(s["config"], "base");
  EXPECT_EQ(s["threads"], 1);
  EXPECT_EQ(s["init"]["mode"], "truth");
  EXPECT_EQ(s["frames"], fx->take.detections.num_frames());
  EXPECT_EQ(s["evaluations_per_frame"]["budget"], 4300);
  for (const char* stage : kStageNames) EXPECT_TRUE(s["stage_ms"].contains(stage)) << stage;
  EXPECT_TRUE(s["eval"]["mean_mm"].is_number());
  EXPECT_NEAR(s["eval"]["mean_mm"].get<double>(), rep.eval->mean_mm, 1e-12);

  const std::vector<std::string> lines = SplitLines(ReadFileToString(out + "/frames.csv"));
  EXPECT_EQ(lines[0], "frame,fitness,evaluations,ms,support,reproj_px,status,unsupported");
  EXPECT_GE(static_cast<int>(lines.size()), fx->take.detections.num_frames() + 1);

  // motion.bvh, read back, gives markers.csv.
  const MarkerTrack est = ReadMarkerCsv(out + "/markers.csv");
  const PoseTrack poses = ReadPoseCsv(out + "/poses.csv", kNumBodyParams);
  ASSERT_EQ(est.size(), fx->take.detections.num_frames());
  ASSERT_EQ(poses.size(), est.size());
  MotionReadOptions ro;
  ro.units = "m";
  const MotionClip bvh = ReadBvh(out + "/motion.bvh", ro);
  ASSERT_EQ(bvh.motion.num_frames(), est.size());
  EXPECT_NEAR(bvh.motion.fps(), 25.0, 1e-6);
  const SourceMarkerSet sm = SourceMarkerSet::Make(bvh.skeleton, MapSkeleton(bvh.skeleton, ""));
  double worst = 0;
  for (int f = 0; f < est.size(); ++f) {
    const Eigen::Matrix3Xd m = sm.Compute(bvh.skeleton, bvh.motion.values.row(f).transpose());
    worst = std::max(worst, (m - est.positions[f]).colwise().norm().maxCoeff());
  }
  EXPECT_LT(worst, 1e-3);

  // A second run replaces the folder (it holds summary.json).
  EXPECT_NO_THROW(TrackTakeToFolder(take_dir, out, o));
  fs::remove_all(take_dir);
  fs::remove_all(out);
}

int CountEntries(const fs::path& dir) {
  int n = 0;
  for (auto it = fs::directory_iterator(dir); it != fs::directory_iterator(); ++it) ++n;
  return n;
}

TEST(TrackOutput, ABadTakeLeavesNothingBehind) {
  const auto fx = MakeFixture("builtin:walk", 0.2);
  const std::string root = TempDir("bad");
  fs::create_directories(root);
  const std::string take_dir = root + "/take", out = root + "/out";
  WriteTake(fx->take, take_dir);
  // take.json names one view fewer than cameras.json holds.
  nlohmann::json info = nlohmann::json::parse(ReadFileToString(take_dir + "/take.json"));
  info["views"].erase(info["views"].size() - 1);
  WriteFileAtomically(take_dir + "/take.json", info.dump(2));
  TrackerOptions o;
  EXPECT_THROW(TrackTakeToFolder(take_dir, out, o), InputError);
  EXPECT_FALSE(fs::exists(out));
  EXPECT_EQ(CountEntries(root), 1);  // only the take: no staging folder left

  // A take without truth and --init truth: also nothing written.
  WriteTake(fx->take, take_dir);
  fs::remove(take_dir + "/truth.csv");
  EXPECT_THROW(TrackTakeToFolder(take_dir, out, o), InputError);
  EXPECT_FALSE(fs::exists(out));
  EXPECT_EQ(CountEntries(root), 1);

  // An existing folder that is not an output folder is never replaced.
  WriteTake(fx->take, take_dir);
  fs::create_directories(out);
  WriteFileAtomically(out + "/notes.txt", "mine");
  EXPECT_THROW(TrackTakeToFolder(take_dir, out, o), UsageError);
  EXPECT_EQ(ReadFileToString(out + "/notes.txt"), "mine");
  EXPECT_EQ(CountEntries(root), 2);
  fs::remove_all(root);
}

}  // namespace
}  // namespace swarmcap
