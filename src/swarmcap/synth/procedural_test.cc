#include "swarmcap/synth/procedural.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "swarmcap/body/builtin_skeleton.h"
#include "swarmcap/body/joint_mapping.h"
#include "swarmcap/body/markers.h"
#include "swarmcap/body/source_markers.h"
#include "swarmcap/util/error.h"

namespace swarmcap {
namespace {

struct Markers {
  std::vector<Eigen::Matrix3Xd> frames;
  const Eigen::Matrix3Xd& operator[](int f) const { return frames[f]; }
  double Y(int f, const char* name) const { return frames[f](1, MarkerIndex(name)); }
  double Z(int f, const char* name) const { return frames[f](2, MarkerIndex(name)); }
};

Markers RunAction(const char* action, double duration_s = 4.0, double fps = 25.0) {
  const Skeleton s = BuiltinSkeleton();
  ProceduralOptions o;
  o.fps = fps;
  o.duration_s = duration_s;
  const MotionClip clip = ProceduralMotion(action, s, o);
  EXPECT_EQ(clip.motion.num_frames(), static_cast<int>(std::floor(duration_s * fps + 1e-9)));
  EXPECT_TRUE(clip.motion.values.allFinite());
  const SourceMarkerSet set = SourceMarkerSet::Make(s, MapSkeleton(s));
  Markers m;
  for (int f = 0; f < clip.motion.num_frames(); ++f) {
    m.frames.push_back(set.Compute(s, clip.motion.values.row(f).transpose()));
  }
  return m;
}

double LowestFoot(const Markers& m, int f) {
  return std::min({m.Y(f, "l_ankle"), m.Y(f, "l_toe"), m.Y(f, "r_ankle"), m.Y(f, "r_toe")});
}

TEST(Procedural, EveryActionKeepsTheBodyOnOrAboveTheFloor) {
  for (const std::string& action : ProceduralActions()) {
    const Markers m = RunAction(action.c_str());
    for (size_t f = 0; f < m.frames.size(); ++f) {
      EXPECT_GT(LowestFoot(m, f), -0.03) << action << " frame " << f;
      // Body parts stay above the floor too.
      EXPECT_GT(m[f].row(1).minCoeff(), -0.03) << action << " frame " << f;
      EXPECT_LT(m.Y(f, "head_top"), 2.6) << action;
    }
  }
}

TEST(Procedural, WalkTravelsAndAlternatesFeet) {
  const ActionSpec spec = ProceduralActionSpec("walk");
  const double fps = 100.0;
  const Markers m = RunAction("walk", 4.0, fps);
  const int cycle = static_cast<int>(std::round(spec.period_s * fps));
  // Travel per cycle: speed x period, along +Z.
  const double travel = m.Z(cycle + 10, "pelvis") - m.Z(10, "pelvis");
  EXPECT_NEAR(travel, spec.speed_mps * spec.period_s, 0.02);
  EXPECT_GT(travel, 1.0);  // a walking stride pair is over a metre
  // A foot is always on the floor (within 2 cm); each ankle lifts 5..40 cm
  // during its swing; the two feet peak half a cycle apart.
  int l_peak = 0, r_peak = 0;
  double l_max = -1, r_max = -1, l_min = 1e9, r_min = 1e9;
  for (int f = cycle; f < 2 * cycle; ++f) {
    EXPECT_LT(LowestFoot(m, f), 0.02) << f;
    if (m.Y(f, "l_ankle") > l_max) l_max = m.Y(f, "l_ankle"), l_peak = f;
    if (m.Y(f, "r_ankle") > r_max) r_max = m.Y(f, "r_ankle"), r_peak = f;
    l_min = std::min(l_min, m.Y(f, "l_ankle"));
    r_min = std::min(r_min, m.Y(f, "r_ankle"));
  }
  EXPECT_GT(l_max - l_min, 0.05);
  EXPECT_LT(l_max, 0.5);
  EXPECT_GT(r_max - r_min, 0.05);
  const int gap = std::abs(l_peak - r_peak);
  EXPECT_NEAR(std::min(gap, cycle - gap), cycle / 2, cycle / 8);
  // Hands swing: each wrist moves forward and back relative to the pelvis.
  double lo = 1e9, hi = -1e9;
  for (int f = cycle; f < 2 * cycle; ++f) {
    const double rel = m.Z(f, "l_wrist") - m.Z(f, "pelvis");
    lo = std::min(lo, rel);
    hi = std::max(hi, rel);
  }
  EXPECT_GT(hi - lo, 0.2);
}

TEST(Procedural, JogHasFlightPhasesAndIsFasterThanWalk) {
  const Markers m = RunAction("jog", 4.0, 100.0);
  int flight = 0;
  for (size_t f = 0; f < m.frames.size(); ++f) flight += LowestFoot(m, f) > 0.02;
  EXPECT_GT(flight, 10);
  const ActionSpec jog = ProceduralActionSpec("jog"), walk = ProceduralActionSpec("walk");
  EXPECT_GT(jog.speed_mps, 1.5 * walk.speed_mps);
  const double travel = m.Z(300, "pelvis") - m.Z(100, "pelvis");
  EXPECT_NEAR(travel, 2.0 * jog.speed_mps, 0.05);
}

TEST(Procedural, JumpLeavesTheFloorInPlace) {
  const Markers m = RunAction("jump", 2.8, 100.0);
  double apex = 0, crouch_pelvis = 1e9;
  for (size_t f = 0; f < m.frames.size(); ++f) {
    apex = std::max(apex, LowestFoot(m, f));
    crouch_pelvis = std::min(crouch_pelvis, m.Y(f, "pelvis"));
  }
  EXPECT_GT(apex, 0.2);                           // both feet 20 cm up
  EXPECT_LT(crouch_pelvis, m.Y(0, "pelvis") - 0.15);  // crouches
  double dz = 0;
  for (size_t f = 0; f < m.frames.size(); ++f) dz = std::max(dz, std::abs(m.Z(f, "pelvis") - m.Z(0, "pelvis")));
  EXPECT_LT(dz, 0.1);  // in place
}

TEST(Procedural, SkipRaisesTheKneesAndBounces) {
  const Markers m = RunAction("skip", 3.6, 100.0);
  double knee = 0;
  int flight = 0;
  for (size_t f = 0; f < m.frames.size(); ++f) {
    knee = std::max({knee, m.Y(f, "l_knee"), m.Y(f, "r_knee")});
    flight += LowestFoot(m, f) > 0.05;
  }
  EXPECT_GT(knee, 0.75);  // thigh near horizontal (hips ~0.98 m)
  EXPECT_GT(flight, 20);
  EXPECT_GT(m.Z(static_cast<int>(m.frames.size()) - 1, "pelvis") - m.Z(0, "pelvis"), 4.0);
}

TEST(Procedural, WaveRaisesTheRightHandAboveTheHead) {
  const Markers m = RunAction("wave", 4.0, 25.0);
  int above = 0;
  double lateral_lo = 1e9, lateral_hi = -1e9;
  for (size_t f = 0; f < m.frames.size(); ++f) {
    above += m.Y(f, "r_hand") > m.Y(f, "head_top");
    EXPECT_LT(m.Y(f, "l_hand"), m.Y(f, "pelvis") + 0.1);
    if (f > 30) {
      lateral_lo = std::min(lateral_lo, m[f](0, MarkerIndex("r_hand")));
      lateral_hi = std::max(lateral_hi, m[f](0, MarkerIndex("r_hand")));
    }
  }
  EXPECT_GT(above, 60);                     // most of the clip
  EXPECT_GT(lateral_hi - lateral_lo, 0.1);  // the hand waves side to side
}

TEST(Procedural, StretchReachesOverheadAndSquats) {
  const Markers m = RunAction("stretch", 6.0, 25.0);
  double hands = 0, pelvis_lo = 1e9;
  for (size_t f = 0; f < m.frames.size(); ++f) {
    hands = std::max(hands, std::min(m.Y(f, "l_hand"), m.Y(f, "r_hand")) - m.Y(f, "head_top"));
    pelvis_lo = std::min(pelvis_lo, m.Y(f, "pelvis"));
  }
  EXPECT_GT(hands, 0.1);
  EXPECT_LT(pelvis_lo, m.Y(0, "pelvis") - 0.25);
}

TEST(Procedural, UnknownActionIsAUsageError) {
  EXPECT_THROW(ProceduralActionSpec("moonwalk"), UsageError);
}

}  // namespace
}  // namespace swarmcap
