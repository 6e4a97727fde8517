#include "swarmcap/subject/label_points.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <algorithm>
#include <random>

#include "swarmcap/util/error.h"

namespace swarmcap {
namespace {

// The built-in Plug-in Gait subject walking on the spot (every joint
// moving), its markers shuffled among ghost points (a few near the body,
// a few far), some markers missing.
TEST(LabelPointsTest, LabelsAShuffledCloudWithGhosts) {
  const Subject subject = SubjectFromMarkerSet(BuiltinMarkerSet("plug-in-gait"), "builtin");
  const BodyModel model = SubjectBodyModel(subject);
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.002);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<std::vector<Eigen::Vector3d>> points;
  std::vector<std::vector<int>> truth;
  for (int f = 0; f < 60; ++f) {
    Eigen::VectorXd q = Eigen::VectorXd::Zero(kNumBodyParams);
    q[0] = 0.5 + 0.01 * f;
    q[1] = 1.0;
    q[3] = 0.6;
    for (int p = 6; p < kNumBodyParams; ++p) q[p] = 0.35 * std::sin(0.08 * f + p);
    const Eigen::Matrix3Xd x = SubjectMarkerPositions(subject, model, q);
    std::vector<std::pair<Eigen::Vector3d, int>> cloud;
    for (int m = 0; m < x.cols(); ++m) {
      if ((f + m) % 17 == 0) continue;  // a gap
      cloud.emplace_back(x.col(m) + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)), m);
    }
    for (int g = 0; g < 6; ++g) {  // ghosts: 4 within 20 cm of a marker, 2 far
      const Eigen::Vector3d near = x.col((3 * g + f) % x.cols()) + 0.1 * Eigen::Vector3d(u(rng), u(rng), u(rng)) +
                                   Eigen::Vector3d(0.08, 0, 0);
      cloud.emplace_back(g < 4 ? near : Eigen::Vector3d(3 * u(rng), 2 + u(rng), 3 * u(rng)), -1);
    }
    std::shuffle(cloud.begin(), cloud.end(), rng);
    points.emplace_back();
    truth.emplace_back();
    for (const auto& [p, m] : cloud) {
      points.back().push_back(p);
      truth.back().push_back(m);
    }
  }
  const PointLabelling result = LabelPoints(subject, points);
  const LabelScore score = ScoreLabels(result.labels, truth);
  if (std::getenv("DBG")) {
    std::vector<int> ok(subject.markers.size(), 0), seen(subject.markers.size(), 0), wrong(subject.markers.size(), 0);
    for (size_t f = 0; f < truth.size(); ++f) {
      for (size_t p = 0; p < truth[f].size(); ++p) {
        if (truth[f][p] >= 0) { seen[truth[f][p]]++; if (result.labels[f][p] == truth[f][p]) ok[truth[f][p]]++; }
        if (result.labels[f][p] >= 0 && result.labels[f][p] != truth[f][p]) wrong[result.labels[f][p]]++;
      }
    }
    for (size_t m = 0; m < ok.size(); ++m) std::fprintf(stderr, "%s %d/%d wrong %d\n", subject.markers[m].label.c_str(), ok[m], seen[m], wrong[m]);
  }
  EXPECT_GT(score.f1(), 0.999) << score.true_positives << " " << score.false_positives << " " << score.false_negatives;
}

TEST(LabelPointsTest, ScoreCountsWrongLabelsBothWays) {
  const LabelScore s = ScoreLabels({{0, 1, -1, 2}}, {{0, 2, 3, -1}});
  EXPECT_EQ(s.true_positives, 1);
  EXPECT_EQ(s.false_positives, 2);  // point 1 (wrong marker), point 3 (a ghost labelled)
  EXPECT_EQ(s.false_negatives, 2);  // point 1, point 2 (missed)
  EXPECT_NEAR(s.f1(), 1.0 / 3.0, 1e-12);
  EXPECT_THROW(LabelPoints(SubjectFromMarkerSet(BuiltinMarkerSet("plug-in-gait"), "x"), {}, {-1.0, 4, 12}),
               UsageError);
}

}  // namespace
}  // namespace swarmcap
