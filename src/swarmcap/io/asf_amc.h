// Acclaim ASF (skeleton) / AMC (motion) reader, as used by the CMU Graphics
// Lab Motion Capture Database.
//
// ASF sections: :version, :name, :units (mass M, length L, angle deg|rad),
// :documentation (free text, skipped), :root (order, axis, position,
// orientation), :bonedata (begin / id, name, direction, length,
// axis ax ay az ORDER, dof, limits, bodymass, cofmass / end) and
// :hierarchy (begin / parent child child ... / end). '#' starts a comment line;
// LF or CRLF; keywords are case-insensitive, bone names case-sensitive. Unknown
// sections are skipped.
//
// Units. One file length unit is 0.0254 / L metres (CMU's L = 0.45 gives
// 0.05644 m), unless options.units is set (see MetresPerUnit). `angle` applies
// to axis, orientation and limits (default degrees).
//
// Mapping to a Skeleton. The root joint is named "root"; its channels follow
// `order`, its offset is `position`, its axis comes from `orientation` in the
// `axis` order. Every bone b becomes a joint located at b's START (= the end
// of its parent bone; the root's children start at the root):
//   offset       = parent bone's direction * length (zero for root children)
//   axis         = C, where `axis a0 a1 a2 O0O1O2` gives
//                  C = R_O2(a2) R_O1(a1) R_O0(a0) (the first listed rotation
//                  applied first; "axis ax ay az XYZ" -> Rz Ry Rx)
//   channels     = the `dof` list in file order (rx -> kXrotation,
//                  tx -> kXposition, ...); no dof -> no channels
//   rotation_order = the rotation channels REVERSED (ASF applies the first
//                  listed rotation first: "dof rx ry rz" gives M = Rz Ry Rx)
//   end_site     = direction * length (always)
//   limits       = the `limits` pairs in radians (position channels get
//                  (-inf, inf)); empty when the bone has none.
// With these, JointLocalTransform gives T(offset) C M C^-1, the Acclaim local
// transform. Joints are ordered depth-first from the root through
// :hierarchy, children in the listed order, so parents precede children.
// Skeleton::name is the ASF file stem. The dof "l" (bone stretch) is not
// supported and rejected.
//
// AMC: '#' comment lines, optional :FULLY-SPECIFIED, :DEGREES or :RADIANS
// (default: the ASF's angle unit), then for every frame a line with the frame
// number (consecutive) followed by one line "bone v1 v2 ..." per bone with
// dofs, values in the bone's dof order (the root's in `order`). Every bone
// with dofs must appear exactly once per frame. Frame time = 1 / amc_fps.
//
// Errors: malformed input throws InputError naming the file, the 1-based line
// and the field (an ASF keyword such as "direction" or "hierarchy", or the
// bone name of an AMC line); a bad options.units throws UsageError.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "swarmcap/body/skeleton.h"
#include "swarmcap/io/motion_io.h"

namespace swarmcap {

// One :bonedata entry as read (before the hierarchy is applied).
struct AsfBone {
  int id = 0;                                           // `id`, 0 when absent
  std::string name;
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();  // unit vector, world
  double length_m = 0.0;                                // `length` in metres
  int line = 0;                                         // line of `begin`
};

// What an ASF file says beyond the Skeleton.
struct AsfInfo {
  std::string version;              // `:version`, "" when absent
  std::string name;                 // `:name`, "" when absent
  double mass = 1.0;                // `:units mass`
  double length = 1.0;              // `:units length` (the file's L)
  bool angles_in_degrees = true;    // `:units angle`
  double metres_per_unit = 0.0254;  // as applied (file's or options.units)
  std::string units_source;         // "file" or "flag"
  std::vector<AsfBone> bones;       // in :bonedata order
};

// Reads an ASF skeleton. `info`, when given, receives the file's metadata.
Skeleton ReadAsf(const std::string& asf_path, const MotionReadOptions& options = {},
                 AsfInfo* info = nullptr);

// Parses ASF text; `file_name_for_errors` names the file in errors and its
// stem names the skeleton.
Skeleton ParseAsf(const std::string& text, const std::string& file_name_for_errors,
                  const MotionReadOptions& options = {}, AsfInfo* info = nullptr);

// Parses AMC text for a skeleton read by ReadAsf/ParseAsf (with its `info`:
// the unit and default angle unit come from there).
Motion ParseAmc(const std::string& text, const std::string& file_name_for_errors,
                const Skeleton& skeleton, const AsfInfo& info,
                const MotionReadOptions& options = {});

// Reads an AMC motion with the ASF skeleton of its subject. info.path is the
// AMC path, format "asf/amc", family "cmu-asf".
MotionClip ReadAmc(const std::string& amc_path, const std::string& asf_path,
                   const MotionReadOptions& options);

// The ASF skeleton as a clip with one rest frame (all channels 0).
MotionClip ReadAsfAsClip(const std::string& asf_path, const MotionReadOptions& options);

}  // namespace swarmcap
