#include "swarmcap/synth/procedural.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "swarmcap/geometry/rotation.h"
#include "swarmcap/util/error.h"

namespace swarmcap {

bool ProceduralOptions::IsValid(std::string* error) const {
  if (!(fps > 0.0 && std::isfinite(fps))) {
    if (error) *error = "fps must be positive";
    return false;
  }
  if (!(duration_s > 0.0 && std::isfinite(duration_s))) {
    if (error) *error = "duration_s must be positive";
    return false;
  }
  return true;
}

std::vector<std::string> ProceduralActions() {
  return {"walk", "jog", "jump", "skip", "wave", "stretch"};
}

ActionSpec ProceduralActionSpec(std::string_view action) {
  if (action == "walk") return {"walk", 1.1, 1.3};
  if (action == "jog") return {"jog", 0.72, 2.7};
  if (action == "jump") return {"jump", 1.4, 0.0};
  if (action == "skip") return {"skip", 0.9, 1.8};
  if (action == "wave") return {"wave", 1.0 / 1.2, 0.0};
  if (action == "stretch") return {"stretch", 6.0, 0.0};
  std::string list;
  for (const auto& a : ProceduralActions()) list += (list.empty() ? "" : ", ") + a;
  throw UsageError("unknown built-in motion '" + std::string(action) + "' (choose one of: " + list + ")");
}

namespace {

// Joint angles of one frame in the canonical body frame (radians): the
// subject stands upright facing +Z, left is +X, arms hang down. Index 0 is
// the left side, 1 the right side. Positive flexion moves a limb forward
// (knee: the shin backward); positive abduction moves it away from the body.
struct CanonicalPose {
  double hip_flex[2] = {0, 0}, hip_abd[2] = {0, 0}, knee[2] = {0, 0}, ankle[2] = {0, 0};
  double shoulder_flex[2] = {0, 0}, shoulder_abd[2] = {0, 0}, elbow[2] = {0, 0};
  double elbow_side[2] = {0, 0}, wrist[2] = {0, 0};
  double spine_flex = 0, spine_twist = 0, neck_flex = 0, head_yaw = 0;
  double root_pitch = 0, root_yaw = 0;
  double travel_z = 0;   // forward travel (m)
  double flight_y = 0;   // height of the lowest foot above the floor (m)
};

constexpr double kTwoPi = 2.0 * kPi;

// A smooth bump: 1 at `center`, falling to 0 at +-`half_width` (phase, wrapped).
double Bump(double phase, double center, double half_width) {
  double d = std::remainder(phase - center, kTwoPi);
  if (std::abs(d) >= half_width) return 0.0;
  double c = std::cos(0.5 * kPi * d / half_width);
  return c * c;
}

double Smooth01(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3.0 - 2.0 * x);
}

// A gait: hip flexion swings sinusoidally; the knee flexes in swing, when
// the hip moves forward.
void Gait(double phase, double hip_amp, double hip_offset, double knee_rest, double knee_amp,
          double arm_amp, double elbow_base, CanonicalPose* p) {
  for (int side = 0; side < 2; ++side) {
    const double ph = phase + (side == 0 ? 0.0 : kPi);
    p->hip_flex[side] = hip_offset + hip_amp * std::sin(ph);
    p->knee[side] = knee_rest + knee_amp * Bump(ph, 0.25, 1.5);
    p->ankle[side] = 0.15 * std::sin(ph + 1.2);
    p->hip_abd[side] = 0.03;
    p->shoulder_flex[side] = -arm_amp * std::sin(ph);
    p->shoulder_abd[side] = 0.12;
    p->elbow[side] = elbow_base + 0.5 * elbow_base * std::max(0.0, -std::sin(ph));
  }
  p->spine_twist = 0.08 * std::sin(phase);
}

CanonicalPose ActionPose(std::string_view action, double t, const ActionSpec& spec) {
  CanonicalPose p;
  const double phase = kTwoPi * t / spec.period_s;
  p.travel_z = spec.speed_mps * t;
  if (action == "walk") {
    Gait(phase, 0.36, 0.05, 0.08, 0.95, 0.3, 0.25, &p);
  } else if (action == "jog") {
    Gait(phase, 0.5, 0.2, 0.2, 1.5, 0.55, 1.3, &p);
    p.root_pitch = 0.12;
    p.flight_y = 0.06 * std::max(0.0, std::sin(2.0 * phase - 0.5));
  } else if (action == "skip") {
    // Step-hop on each leg: the swing thigh rises high with the knee bent.
    for (int side = 0; side < 2; ++side) {
      const double ph = phase + (side == 0 ? 0.0 : kPi);
      const double lift = Bump(ph, 0.6, 1.6);
      p.hip_flex[side] = -0.25 * std::cos(ph) * (1.0 - lift) + 1.15 * lift;
      p.knee[side] = 0.15 + 1.45 * lift;
      p.ankle[side] = -0.2 * lift;
      p.hip_abd[side] = 0.03;
      p.shoulder_flex[side] = -0.7 * std::sin(ph);
      p.shoulder_abd[side] = 0.15;
      p.elbow[side] = 0.9;
    }
    p.flight_y = 0.14 * std::max(0.0, std::sin(2.0 * phase));
  } else if (action == "jump") {
    // Crouch, push, flight, land: u is the position in one jump cycle.
    const double u = t / spec.period_s - std::floor(t / spec.period_s);
    double crouch;
    double flight = 0.0;
    if (u < 0.3) {
      crouch = Smooth01(u / 0.3);
    } else if (u < 0.45) {
      crouch = 1.0 - Smooth01((u - 0.3) / 0.15);
    } else if (u < 0.8) {
      const double s = (u - 0.45) / 0.35;
      flight = 0.32 * 4.0 * s * (1.0 - s);
      crouch = 0.0;
    } else {
      crouch = 0.6 * std::sin(kPi * (u - 0.8) / 0.2);
    }
    const double arms_up = (u >= 0.4 && u < 0.8) ? Smooth01((u - 0.4) / 0.1) * (1.0 - Smooth01((u - 0.7) / 0.1)) : 0.0;
    for (int side = 0; side < 2; ++side) {
      p.hip_flex[side] = 0.9 * crouch;
      p.knee[side] = 1.5 * crouch;
      p.ankle[side] = 0.55 * crouch - 0.3 * (flight > 0 ? 1.0 : 0.0);
      p.hip_abd[side] = 0.06;
      p.shoulder_flex[side] = -0.7 * crouch + 2.6 * arms_up;
      p.shoulder_abd[side] = 0.15;
      p.elbow[side] = 0.3;
    }
    p.spine_flex = 0.45 * crouch;
    p.flight_y = flight;
  } else if (action == "wave") {
    // The right arm rises above the head and the forearm waves side to side.
    const double raise = Smooth01(t / 0.8);
    p.shoulder_abd[1] = 2.55 * raise;
    p.shoulder_flex[1] = 0.2 * raise;
    p.elbow[1] = 0.35 * raise;
    p.elbow_side[1] = 0.45 * raise * std::sin(kTwoPi * 1.2 * t);
    p.shoulder_abd[0] = 0.1;
    p.elbow[0] = 0.15;
    p.head_yaw = -0.25 * raise;
    for (int side = 0; side < 2; ++side) p.hip_abd[side] = 0.05;
  } else if (action == "stretch") {
    // Arms overhead, bend forward, squat, back up: one slow cycle.
    const double u = t / spec.period_s - std::floor(t / spec.period_s);
    const double arms = std::sin(kPi * std::min(1.0, u / 0.4));
    const double bend = std::max(0.0, std::sin(kPi * (u - 0.3) / 0.35)) * (u > 0.3 && u < 0.65 ? 1.0 : 0.0);
    const double squat = (u > 0.6 && u < 1.0) ? std::sin(kPi * (u - 0.6) / 0.4) : 0.0;
    for (int side = 0; side < 2; ++side) {
      p.shoulder_flex[side] = 2.9 * arms + 1.2 * squat;
      p.shoulder_abd[side] = 0.2;
      p.elbow[side] = 0.1 + 0.2 * squat;
      p.hip_flex[side] = 0.9 * bend + 1.25 * squat;
      p.knee[side] = 0.05 + 2.0 * squat;
      p.ankle[side] = 0.55 * squat;
      p.hip_abd[side] = 0.12;
    }
    p.spine_flex = 0.6 * bend + 0.2 * squat;
    p.neck_flex = 0.3 * bend;
  } else {
    ProceduralActionSpec(action);  // throws
  }
  return p;
}

// Writes a local rotation into a joint's rotation channels.
void SetJointRotation(const Skeleton& s, int j, const Eigen::Matrix3d& local, Eigen::VectorXd* frame) {
  const SkeletonJoint& joint = s.joints[j];
  SWARMCAP_CHECK_MSG(joint.rotation_order.size() == 3, "joint " + joint.name + " needs 3 rotation channels");
  int order[3];
  for (int k = 0; k < 3; ++k) order[k] = ChannelAxis(joint.channels[joint.rotation_order[k]]);
  double a[3];
  MatrixToEuler(joint.axis.transpose() * local * joint.axis, order, a);
  for (int k = 0; k < 3; ++k) (*frame)[joint.first_channel + joint.rotation_order[k]] = a[k];
}

int Require(const Skeleton& s, const char* name) {
  int j = s.FindJoint(name);
  if (j < 0) {
    throw InputError(s.name, 0, name, "procedural motions need the CMU cgspeed joint names; missing joint");
  }
  return j;
}

// The rest direction of a bone from joint j to its child `child`, in world.
Eigen::Vector3d RestDirection(const Skeleton& s, int child) {
  Eigen::Vector3d d = s.joints[child].offset;
  return d.norm() > 0 ? Eigen::Vector3d(d.normalized()) : Eigen::Vector3d(0, -1, 0);
}

struct LimbJoints {
  int upper, lower, end;  // shoulder/hip, elbow/knee, wrist/ankle
  Eigen::Matrix3d to_canonical;  // rotates the rest bone direction to straight down
};

Eigen::Matrix3d ToDown(const Eigen::Vector3d& dir) {
  return Eigen::Quaterniond::FromTwoVectors(dir, Eigen::Vector3d(0, -1, 0)).toRotationMatrix();
}

}  // namespace

MotionClip ProceduralMotion(std::string_view action, const Skeleton& skeleton,
                            const ProceduralOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw UsageError("procedural motion: " + error);
  const ActionSpec spec = ProceduralActionSpec(action);
  const Skeleton& s = skeleton;
  const int hips = Require(s, "Hips");
  const char* side_names[2][3] = {{"LeftArm", "LeftForeArm", "LeftHand"},
                                  {"RightArm", "RightForeArm", "RightHand"}};
  const char* leg_names[2][3] = {{"LeftUpLeg", "LeftLeg", "LeftFoot"},
                                 {"RightUpLeg", "RightLeg", "RightFoot"}};
  LimbJoints arms[2], legs[2];
  for (int side = 0; side < 2; ++side) {
    arms[side] = {Require(s, side_names[side][0]), Require(s, side_names[side][1]),
                  Require(s, side_names[side][2]), Eigen::Matrix3d::Identity()};
    arms[side].to_canonical = ToDown(RestDirection(s, arms[side].lower));
    legs[side] = {Require(s, leg_names[side][0]), Require(s, leg_names[side][1]),
                  Require(s, leg_names[side][2]), Eigen::Matrix3d::Identity()};
    legs[side].to_canonical = ToDown(RestDirection(s, legs[side].lower));
  }
  const int lower_back = Require(s, "LowerBack"), spine = Require(s, "Spine"),
            spine1 = Require(s, "Spine1"), neck = Require(s, "Neck"), head = Require(s, "Head");
  // Foot points that may touch the floor.
  std::vector<std::pair<int, Eigen::Vector3d>> foot_points;
  for (const char* name : {"LeftFoot", "RightFoot", "LeftToeBase", "RightToeBase"}) {
    int j = Require(s, name);
    foot_points.push_back({j, Eigen::Vector3d::Zero()});
    if (auto end = s.JointEnd(j)) foot_points.push_back({j, *end});
  }

  MotionClip clip;
  clip.skeleton = skeleton;
  clip.info.format = "builtin";
  clip.info.family = "builtin";
  clip.info.path = "builtin:" + spec.name;
  clip.info.units_source = "built in (metres)";
  clip.motion.frame_time_s = 1.0 / options.fps;
  const int n = std::max(1, static_cast<int>(std::floor(options.duration_s * options.fps + 1e-9)));
  clip.motion.values.setZero(n, s.num_channels);

  const Eigen::Matrix3d id = Eigen::Matrix3d::Identity();
  std::vector<Eigen::Isometry3d> world;
  for (int f = 0; f < n; ++f) {
    const double t = f / options.fps;
    const CanonicalPose p = ActionPose(action, t, spec);
    Eigen::VectorXd frame = Eigen::VectorXd::Zero(s.num_channels);
    for (int side = 0; side < 2; ++side) {
      const double sgn = side == 0 ? 1.0 : -1.0;  // abduction of the left limb is about +Z
      // Legs.
      const Eigen::Matrix3d& cl = legs[side].to_canonical;
      Eigen::Matrix3d hip = AxisRotation(2, sgn * p.hip_abd[side]) * AxisRotation(0, -p.hip_flex[side]);
      SetJointRotation(s, legs[side].upper, hip * cl, &frame);
      SetJointRotation(s, legs[side].lower, cl.transpose() * AxisRotation(0, p.knee[side]) * cl, &frame);
      SetJointRotation(s, legs[side].end, AxisRotation(0, -p.ankle[side]), &frame);
      // Arms.
      const Eigen::Matrix3d& ca = arms[side].to_canonical;
      Eigen::Matrix3d shoulder =
          AxisRotation(2, sgn * p.shoulder_abd[side]) * AxisRotation(0, -p.shoulder_flex[side]);
      SetJointRotation(s, arms[side].upper, shoulder * ca, &frame);
      Eigen::Matrix3d elbow = AxisRotation(2, sgn * p.elbow_side[side]) * AxisRotation(0, -p.elbow[side]);
      SetJointRotation(s, arms[side].lower, ca.transpose() * elbow * ca, &frame);
      SetJointRotation(s, arms[side].end, ca.transpose() * AxisRotation(0, -p.wrist[side]) * ca, &frame);
    }
    SetJointRotation(s, lower_back, AxisRotation(0, 0.4 * p.spine_flex), &frame);
    SetJointRotation(s, spine, AxisRotation(0, 0.35 * p.spine_flex) * AxisRotation(1, 0.5 * p.spine_twist), &frame);
    SetJointRotation(s, spine1, AxisRotation(0, 0.25 * p.spine_flex) * AxisRotation(1, 0.5 * p.spine_twist), &frame);
    SetJointRotation(s, neck, AxisRotation(0, p.neck_flex), &frame);
    SetJointRotation(s, head, AxisRotation(1, p.head_yaw), &frame);
    SetJointRotation(s, hips, AxisRotation(1, p.root_yaw) * AxisRotation(0, p.root_pitch) *
                                  AxisRotation(1, -0.5 * p.spine_twist), &frame);
    (void)id;
    // Root position: travel along +Z; height from the foot contact rule.
    const SkeletonJoint& root = s.joints[hips];
    auto set_pos = [&](int axis, double v) {
      for (size_t k = 0; k < root.channels.size(); ++k) {
        if (!IsRotation(root.channels[k]) && ChannelAxis(root.channels[k]) == axis) {
          frame[root.first_channel + static_cast<int>(k)] = v;
        }
      }
    };
    set_pos(0, root.offset.x());
    set_pos(2, root.offset.z() + p.travel_z);
    set_pos(1, 0.0);
    SkeletonForwardKinematics(s, frame, &world);
    double lowest = 1e9;
    for (const auto& [j, local] : foot_points) lowest = std::min(lowest, (world[j] * local).y());
    set_pos(1, -lowest + p.flight_y);
    clip.motion.values.row(f) = frame.transpose();
  }
  return clip;
}

}  // namespace swarmcap
