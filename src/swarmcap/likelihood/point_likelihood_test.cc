// The 3-D nearest-point likelihood (LikelihoodOptions type "points") and
// the point index behind it (point_grid.h).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "swarmcap/body/kinematics.h"
#include "swarmcap/likelihood/likelihood.h"
#include "swarmcap/likelihood/likelihood_test_util.h"
#include "swarmcap/likelihood/point_grid.h"
#include "swarmcap/util/error.h"

namespace swarmcap {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

int BruteNearest(const Eigen::Matrix3Xd& pts, const Eigen::Vector3d& x, double radius, double* d2_out) {
  int best = -1;
  double best_d2 = kInf;
  for (int k = 0; k < pts.cols(); ++k) {
    const double d2 = (pts.col(k) - x).squaredNorm();
    if (d2 <= radius * radius && d2 < best_d2) {
      best_d2 = d2;
      best = k;
    }
  }
  *d2_out = best_d2;
  return best;
}

TEST(PointGrid, SameAnswersAsABruteForceScan) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 6; ++trial) {
    const int n = trial == 0 ? 1 : 20 * trial;
    Eigen::Matrix3Xd pts(3, n);
    for (int k = 0; k < n; ++k) pts.col(k) = Eigen::Vector3d(u(rng), u(rng) + 1.0, 0.3 * u(rng));
    // Duplicates: ties go to the lowest index.
    if (n > 4) pts.col(n - 1) = pts.col(2);
    PointGrid grid;
    grid.Build(pts, 0.1);
    for (int q = 0; q < 400; ++q) {
      // Queries inside, around and well outside the points' box.
      const Eigen::Vector3d x(1.5 * u(rng), 1.5 * u(rng) + 1.0, 0.6 * u(rng));
      for (double radius : {0.0, 0.03, 0.1, 0.25}) {
        double d2 = 0.0, d2_ref = 0.0;
        const int k = grid.NearestWithin(x, radius, &d2);
        const int k_ref = BruteNearest(pts, x, radius, &d2_ref);
        ASSERT_EQ(k, k_ref) << "n " << n << " radius " << radius;
        EXPECT_EQ(d2, k >= 0 ? d2_ref : kInf);
      }
    }
    double d2 = 0.0;
    if (n > 4) {
      EXPECT_EQ(grid.NearestWithin(pts.col(2), 0.1, &d2), 2);  // the duplicate's lower index
    }
    EXPECT_EQ(grid.NearestWithin(Eigen::Vector3d(std::nan(""), 0, 0), 0.1, &d2), -1);
  }
  PointGrid empty;
  empty.Build(Eigen::Matrix3Xd(3, 0), 0.1);
  double d2 = 0.0;
  EXPECT_EQ(empty.NearestWithin(Eigen::Vector3d::Zero(), 1.0, &d2), -1);
  EXPECT_EQ(d2, kInf);
}

// A few frames of the built-in walk: the truth markers are the frame's points.
class PointLikelihoodTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { fx_ = testing::MakeLikelihoodFixture("builtin:walk", 1.0, 0.0, 0.2).release(); }
  static void TearDownTestSuite() {
    delete fx_;
    fx_ = nullptr;
  }
  void SetUp() override {
    LikelihoodOptions o;
    o.type = "points";
    lik_ = MakeLikelihood(o);
    obs_.SetRig(fx_->take.rig);
    lik_->ConfigureObservations(&obs_);
  }
  double CostAt(const Eigen::VectorXd& q) {
    BodyData data(*fx_->model);
    ForwardKinematics(*fx_->model, q, &data);
    return lik_->Cost(obs_, data);
  }
  // The markers of pose q as points.
  Eigen::Matrix3Xd MarkersOf(const Eigen::VectorXd& q) {
    BodyData data(*fx_->model);
    ForwardKinematics(*fx_->model, q, &data);
    return data.markers;
  }
  static testing::LikelihoodFixture* fx_;
  std::unique_ptr<Likelihood> lik_;
  FrameObservations obs_;
};
testing::LikelihoodFixture* PointLikelihoodTest::fx_ = nullptr;

TEST_F(PointLikelihoodTest, TheTruthScoresBetterThanAPerturbedPose) {
  EXPECT_EQ(lik_->name(), "points");
  for (int f = 0; f < 4; ++f) {
    const Eigen::VectorXd& q = fx_->TruthPose(f);
    obs_.SetPoints(fx_->take.truth->positions[f]);
    ASSERT_TRUE(obs_.has_points());
    const double truth = CostAt(q);
    EXPECT_LT(truth, 1e-3);  // the model fits its own markers to rounding
    for (int p : {0, 1, 2}) {  // the root moved 2 cm along each axis
      Eigen::VectorXd moved = q;
      moved[p] += 0.02;
      EXPECT_GT(CostAt(moved), truth + 0.5) << "frame " << f << " param " << p;
    }
    Eigen::VectorXd bent = q;
    bent[10] += 0.3;  // a joint rotated by 0.3 rad
    EXPECT_GT(CostAt(bent), truth) << "frame " << f;
    // Farther is worse, up to the gate.
    Eigen::VectorXd far = q;
    far[0] += 0.05;
    Eigen::VectorXd near = q;
    near[0] += 0.01;
    EXPECT_GT(CostAt(far), CostAt(near));
  }
}

TEST_F(PointLikelihoodTest, GhostsAwayFromTheMarkersCostNothing) {
  const Eigen::VectorXd& q = fx_->TruthPose(1);
  const Eigen::Matrix3Xd markers = fx_->take.truth->positions[1];
  obs_.SetPoints(markers);
  const double clean = CostAt(q);
  Eigen::VectorXd off = q;
  off[0] += 0.03;
  const double clean_off = CostAt(off);
  // Ghosts 0.5 m and more from the body (outside every marker's gate),
  // put before and after the markers.
  Eigen::Matrix3Xd with_ghosts(3, markers.cols() + 6);
  for (int g = 0; g < 3; ++g) with_ghosts.col(g) = markers.col(g) + Eigen::Vector3d(0.0, 0.0, 2.0 + g);
  with_ghosts.middleCols(3, markers.cols()) = markers;
  for (int g = 0; g < 3; ++g) {
    with_ghosts.col(3 + markers.cols() + g) = markers.col(5) + Eigen::Vector3d(1.0 + g, 0.0, 0.0);
  }
  obs_.SetPoints(with_ghosts);
  EXPECT_EQ(CostAt(q), clean);
  EXPECT_EQ(CostAt(off), clean_off);
  // A missing marker costs the gate's penalty, whatever ghosts are far away.
  // (The marker farthest from every other, e.g. the head top: no other
  // point within the gate.)
  int lonely = -1;
  double lonely_d = 0.0;
  for (int m = 0; m < markers.cols(); ++m) {
    double d = kInf;
    for (int k = 0; k < markers.cols(); ++k) {
      if (k != m) d = std::min(d, (markers.col(k) - markers.col(m)).norm());
    }
    if (d > lonely_d) {
      lonely_d = d;
      lonely = m;
    }
  }
  ASSERT_GT(lonely_d, 0.1);
  Eigen::Matrix3Xd missing = with_ghosts;
  missing.col(3 + lonely) = Eigen::Vector3d(0.0, 0.0, 10.0);
  obs_.SetPoints(missing);
  const double miss = std::log1p(0.1 * 0.1 / (0.01 * 0.01));  // rho(gate) / c^2
  EXPECT_NEAR(CostAt(q), clean + miss / fx_->model->num_markers(), 1e-9);
}

TEST_F(PointLikelihoodTest, AnEmptyFrameCostsTheMissPenaltyEverywhere) {
  obs_.SetPoints(Eigen::Matrix3Xd(3, 0));
  EXPECT_EQ(obs_.num_points(), 0);
  const double miss = std::log1p(0.1 * 0.1 / (0.01 * 0.01));
  EXPECT_NEAR(CostAt(fx_->TruthPose(0)), miss, 1e-12);
  Eigen::VectorXd moved = fx_->TruthPose(0);
  moved[0] += 1.0;
  EXPECT_NEAR(CostAt(moved), miss, 1e-12);
}

TEST_F(PointLikelihoodTest, PointsAndDetectionsFramesReplaceEachOther) {
  obs_.SetFrame(fx_->take.detections, 0);
  long detections = 0;
  for (int v = 0; v < obs_.num_views(); ++v) detections += obs_.num_detections(v);
  EXPECT_GT(detections, 0);
  EXPECT_FALSE(obs_.has_points());
  obs_.SetPoints(MarkersOf(fx_->TruthPose(0)));
  EXPECT_TRUE(obs_.has_points());
  for (int v = 0; v < obs_.num_views(); ++v) EXPECT_EQ(obs_.num_detections(v), 0);
  obs_.SetFrame(fx_->take.detections, 0);
  EXPECT_FALSE(obs_.has_points());
  EXPECT_EQ(obs_.num_points(), 0);
  long again = 0;
  for (int v = 0; v < obs_.num_views(); ++v) again += obs_.num_detections(v);
  EXPECT_EQ(again, detections);
}

TEST(PointLikelihoodOptions, BadScalesAreRejected) {
  LikelihoodOptions o;
  o.type = "points";
  std::string error;
  EXPECT_TRUE(o.IsValid(&error)) << error;
  o.point_gate_m = 0.0;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("point_gate_m"), std::string::npos);
  o.point_gate_m = 0.1;
  o.point_kernel_scale_m = -1.0;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_THROW(MakeLikelihood(o), UsageError);
}

}  // namespace
}  // namespace swarmcap
