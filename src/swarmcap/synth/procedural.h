// Built-in procedural motions on the built-in skeleton, so that the demo and
// the tests run with no external files. Each action is a periodic gait or
// gesture written as joint-angle curves (hip/knee/ankle flexion, arm swing,
// elbow flexion, ...), with the pelvis height set every frame so that the
// lowest foot rests on the floor (y = 0) except in flight phases, and the
// body travelling forward (+Z) at the action's speed.
//
// Units: metres, radians, seconds. World: Y up, the subject faces +Z.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "swarmcap/body/skeleton.h"

namespace swarmcap {

struct ProceduralOptions {
  double fps = 25.0;         // frames per second
  double duration_s = 4.0;   // clip length
  bool IsValid(std::string* error) const;
};

// The actions available as --motion builtin:NAME.
std::vector<std::string> ProceduralActions();

// Parameters of an action, reported in take.json and used by tests.
struct ActionSpec {
  std::string name;
  double period_s = 1.0;    // one cycle (a stride pair for gaits)
  double speed_mps = 0.0;   // forward travel speed
};
// Throws UsageError for an unknown action (the message lists the valid ones).
ActionSpec ProceduralActionSpec(std::string_view action);

// The action on `skeleton`, which must use the CMU cgspeed joint names (as
// BuiltinSkeleton does) with three rotation channels on every animated joint.
MotionClip ProceduralMotion(std::string_view action, const Skeleton& skeleton,
                            const ProceduralOptions& options);

}  // namespace swarmcap
