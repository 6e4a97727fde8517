#include "swarmcap/body/joint_limits.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <string>

#include "swarmcap/body/body_model.h"
#include "swarmcap/body/json_file.h"
#include "swarmcap/body/kinematics.h"
#include "swarmcap/geometry/rotation.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap {
namespace {

struct Range {
  double lo_deg, hi_deg;
};
struct LimitRow {
  Range flex, side, twist;
  // +1: flexion moves the child forward, -1: backward, 0: symmetric row.
  int flex_direction;
};

LimitRow RowFor(int joint) {
  switch (joint) {
    case kLShoulderJoint: case kRShoulderJoint: return {{-180, 180}, {-180, 180}, {-85, 85}, 0};
    case kLElbowJoint: case kRElbowJoint: return {{-10, 160}, {-45, 45}, {-85, 85}, +1};
    case kLWristJoint: case kRWristJoint: return {{-90, 90}, {-90, 90}, {-85, 85}, 0};
    case kLHipJoint: case kRHipJoint: return {{-130, 130}, {-130, 130}, {-85, 85}, 0};
    case kLKneeJoint: case kRKneeJoint: return {{-10, 160}, {-30, 30}, {-60, 60}, -1};
    case kLAnkleJoint: case kRAnkleJoint: return {{-70, 70}, {-70, 70}, {-60, 60}, 0};
    case kNeckJoint: return {{-90, 90}, {-90, 90}, {-85, 85}, 0};
    default: SWARMCAP_CHECK_MSG(false, "no limit row for the root");
  }
  return {};
}

}  // namespace

bool JointLimits::IsUnbounded() const {
  return !lower.array().isFinite().any() && !upper.array().isFinite().any();
}

bool JointLimits::Contains(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  SWARMCAP_CHECK(q.size() == kNumBodyParams);
  for (int i = 0; i < kNumBodyParams; ++i) {
    if (!(q[i] >= lower[i] && q[i] <= upper[i])) return false;
  }
  return true;
}

void JointLimits::Clamp(Eigen::Ref<Eigen::VectorXd> q) const {
  SWARMCAP_CHECK(q.size() == kNumBodyParams);
  for (int i = 0; i < kNumBodyParams; ++i) q[i] = std::min(std::max(q[i], lower[i]), upper[i]);
}

JointLimits AnatomicalLimits(const BodyModel& model) {
  BodyData data(model);
  ForwardKinematics(model, model.RestPose(), &data);
  // Forward: along the feet (ankle to toe). A model with a subject's
  // markers has no toe marker: its ankle bones (to the toe) say the same.
  Eigen::Vector3d forward =
      model.builtin_markers()
          ? Eigen::Vector3d((data.markers.col(kLToe) - data.markers.col(kLAnkle)) +
                            (data.markers.col(kRToe) - data.markers.col(kRAnkle)))
          : Eigen::Vector3d(SourceJointRotation(model, data, kLAnkleJoint) * model.bone(kLAnkleJoint) +
                            SourceJointRotation(model, data, kRAnkleJoint) * model.bone(kRAnkleJoint));
  forward.y() = 0.0;  // horizontal: Y is up
  if (forward.norm() < 1e-6) forward = Eigen::Vector3d::UnitZ();
  forward.normalize();

  JointLimits limits;
  for (int k = 1; k < kNumModelJoints; ++k) {
    const LimitRow row = RowFor(k);
    const Eigen::Vector3d child = SourceJointRotation(model, data, k) * model.bone(k);  // world
    // The non-twist factor (0 or 2) that moves the child most along forward.
    double along[2];
    for (int i = 0; i < 2; ++i) along[i] = data.joint_axes[k].col(2 * i).cross(child).dot(forward);
    const int flex = std::abs(along[0]) >= std::abs(along[1]) ? 0 : 2;
    const int side = 2 - flex;
    Range flex_range = row.flex;
    if (row.flex_direction != 0) {
      const double moves = along[flex / 2] >= 0 ? 1.0 : -1.0;  // +q moves the child forward?
      if (moves != row.flex_direction) flex_range = {-row.flex.hi_deg, -row.flex.lo_deg};
    }
    const int p = FirstParam(k);
    limits.lower[p + flex] = DegToRad(flex_range.lo_deg);
    limits.upper[p + flex] = DegToRad(flex_range.hi_deg);
    limits.lower[p + side] = DegToRad(row.side.lo_deg);
    limits.upper[p + side] = DegToRad(row.side.hi_deg);
    limits.lower[p + 1] = DegToRad(row.twist.lo_deg);
    limits.upper[p + 1] = DegToRad(row.twist.hi_deg);
  }
  return limits;
}

JointLimits ReadJointLimits(const std::string& path, const BodyModel& model,
                            const JointLimits& base) {
  std::string text;
  const nlohmann::json doc = internal::ReadJsonFile(path, &text);
  if (!doc.is_object()) {
    throw InputError(path, 1, "", "expected a JSON object {\"limits\": {...}}");
  }
  JointLimits out = base;
  double scale = 1.0;
  for (const auto& [key, value] : doc.items()) {
    const int line = internal::LineOfKey(text, key);
    if (key == "preset") {
      const std::string preset = value.is_string() ? value.get<std::string>() : "";
      if (preset == "none") {
        out = JointLimits{};
      } else if (preset == "anatomical") {
        out = AnatomicalLimits(model);
      } else {
        throw InputError(path, line, key, "expected \"none\" or \"anatomical\", got " + value.dump());
      }
    } else if (key == "units") {
      const std::string units = value.is_string() ? value.get<std::string>() : "";
      if (units == "deg") {
        scale = kPi / 180.0;
      } else if (units != "rad") {
        throw InputError(path, line, key, "expected \"deg\" or \"rad\", got " + value.dump());
      }
    } else if (key != "limits" && !StartsWith(key, "_")) {
      throw InputError(path, line, key, "unknown key; expected preset, units or limits");
    }
  }
  if (!doc.contains("limits")) return out;
  const nlohmann::json& table = doc.at("limits");
  if (!table.is_object()) {
    throw InputError(path, internal::LineOfKey(text, "limits"), "limits",
                     "expected an object {\"PARAM\": [lo, hi], ...}");
  }
  for (const auto& [key, value] : table.items()) {
    const int line = internal::LineOfKey(text, key);
    int index = model.ParamIndex(key);
    if (index < 0) {
      // JOINT_qK
      const size_t at = key.rfind("_q");
      if (at != std::string::npos && at + 3 == key.size() && std::isdigit(static_cast<unsigned char>(key[at + 2]))) {
        const std::string joint = key.substr(0, at);
        const int factor = key[at + 2] - '0';
        if (joint == "root" && factor < 6) index = factor;
        for (int k = 1; k < kNumModelJoints && index < 0; ++k) {
          if (ModelJointName(k) == joint && factor < 3) index = FirstParam(k) + factor;
        }
      }
    }
    if (index < 0) {
      std::string names;
      for (const auto& n : model.param_names()) names += (names.empty() ? "" : ", ") + n;
      throw InputError(path, line, key,
                       "unknown parameter; expected one of " + names + " or JOINT_qK (K = 0..2)");
    }
    if (!value.is_array() || value.size() != 2) {
      throw InputError(path, line, key, "expected [lo, hi] (numbers or null), got " + value.dump());
    }
    double bound[2] = {-std::numeric_limits<double>::infinity(),
                       std::numeric_limits<double>::infinity()};
    for (int i = 0; i < 2; ++i) {
      if (value[i].is_null()) continue;
      if (!value[i].is_number()) {
        throw InputError(path, line, key, "expected a number or null, got " + value[i].dump());
      }
      const double scaled = value[i].get<double>() * (index < 3 ? 1.0 : scale);
      bound[i] = scaled;
    }
    if (!(bound[0] <= bound[1])) {
      throw InputError(path, line, key, "lower bound above upper bound: " + value.dump());
    }
    out.lower[index] = bound[0];
    out.upper[index] = bound[1];
  }
  return out;
}

}  // namespace swarmcap
