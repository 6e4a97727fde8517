// BVH (Biovision Hierarchy) reader and writer.
//
// Reading. The HIERARCHY section (ROOT / JOINT / End Site blocks with OFFSET
// and CHANNELS) becomes a Skeleton, the MOTION section (Frames:, Frame Time:,
// one line of values per frame) a Motion. Accepted: LF or CRLF line ends,
// tabs or spaces, keywords in any case, any channel order per joint
// (`CHANNELS 3 a b c` gives R = R_a R_b R_c, so rotation_order is the file
// order of the rotation channels), position channels on any joint (each
// replaces that component of the joint's OFFSET: this one rule also handles
// files whose root OFFSET repeats the first frame's position, like ACCAD's),
// several ROOTs, blank lines. The position-channel rule holds for the
// skeleton too: the OFFSET of a non-root joint with position channels is
// replaced by the channels' mean over the clip, so bones, end points, the
// rest height and the body model are those of the posed skeleton (game-engine
// exports carry 6 channels on every joint, with OFFSETs that need not match).
// Rotations are converted from degrees to radians, positions and offsets are
// multiplied by metres_per_unit.
//
// Units: options.units when set (see MetresPerUnit), else guessed from the
// detected family ("cmu" -> cmu units of 0.05644 m, "accad" and "cmumrl" ->
// cm) and checked against the rest height of the posed skeleton
// (Skeleton::RestHeight after the rule above): a family guess that gives an
// implausible height (outside 0.5..2.5 m), and every "generic" file, get the
// unit among m, cm, mm, inch, cmu whose height is nearest to 1.7 m. When even
// that height is outside 0.5..2.5 m (or the skeleton is flat), the file is
// refused (InputError, field 'units', naming --units): pass options.units.
// ClipInfo records the family, the unit and why.
//
// T-pose: for the "cmu" family, info.first_frame_is_tpose is set when frame 0
// is a calibration pose: all its rotation values are whole degrees, at most a
// quarter of them non-zero (cgspeed's T-pose holds a few +-8..21 degree
// values), while frame 1 has clearly more non-zero and some fractional
// values. The frame is kept; consumers skip it.
//
// Errors: malformed input throws InputError naming the file, the 1-based line
// and the field (a keyword, or "Joint.Channel" for a motion value).
//
// Writing. The clip is written in its own unit (metres / info.metres_per_unit)
// and degrees, with tabs for indentation, in the standard layout that common
// importers (Blender's among them) accept. Joints are written depth-first
// (children in index order) and the motion columns follow that order. A
// joint's channels are written as they are when its rotation_order is the
// file order of its rotation channels and its `axis` is the identity.
// Otherwise:
//  - identity axis, other rotation_order (e.g. ASF's reversed "dof"): the
//    rotation channels are written in rotation_order, after the position
//    channels, which gives the same product;
//  - non-identity axis (ASF's C, local rotation C M C^-1) on a joint with
//    rotation channels: BVH has no axis, so the rotation is BAKED: the joint
//    gets its position channels (if any) followed by `Zrotation Yrotation
//    Xrotation`, whose per-frame values are the decomposition (MatrixToEuler,
//    order Z Y X) of the joint's whole local rotation C M C^-1. World joint
//    positions are preserved; the original DOF structure and limits are not
//    (BVH has no limits), and a re-read joint has 3 rotation channels.
// Every BVH written is valid for strict readers (Blender, MotionBuilder):
//  - every joint has a CHANNELS line: a joint without channels (ASF's 0-DOF
//    bones) gets `Zrotation Yrotation Xrotation`, all zero (its local
//    rotation is the identity);
//  - a joint with one or two rotation channels (ASF's `dof ry rz` on an
//    identity axis) gets the missing axes after them, always zero (Blender's
//    importer needs three; a re-read joint has 3 rotation channels);
//  - an End Site only as the sole child of a leaf: a joint with child joints
//    is written without its End Site (ASF bones have one even then; it
//    repeats the child's OFFSET), a leaf without one gets `OFFSET 0 0 0`.
// World joint positions are preserved.
#pragma once

#include <memory>
#include <string>

#include "swarmcap/body/skeleton.h"
#include "swarmcap/io/motion_io.h"

namespace swarmcap {

// Reads a BVH file. Throws InputError (file, line, field) on malformed input,
// UsageError for an unknown options.units.
MotionClip ReadBvh(const std::string& path, const MotionReadOptions& options = {});

// Parses BVH text; `file_name_for_errors` is used in errors and info.path,
// and its stem names the skeleton.
MotionClip ParseBvh(const std::string& text, const std::string& file_name_for_errors,
                    const MotionReadOptions& options = {});

// The clip as BVH text, with `decimals` digits after the point for offsets
// and motion values (frame time: shortest exact representation).
std::string BvhToString(const MotionClip& clip, int decimals = 6);

// BvhToString in pieces, for a motion written frame by frame (a long
// take): the text is Header(frames, frame time) followed by AppendFrame of
// every frame, byte for byte BvhToString's.
class BvhStreamWriter {
 public:
  // The skeleton must outlive the writer.
  BvhStreamWriter(const Skeleton& skeleton, double metres_per_unit, int decimals = 6);
  // HIERARCHY ... up to the 'Frame Time:' line; reserve_bytes more reserved.
  std::string Header(int num_frames, double frame_time_s, size_t reserve_bytes = 0) const;
  // One frame's line (the skeleton's channel values, metres and radians).
  void AppendFrame(const Eigen::VectorXd& frame, std::string* out) const;

 private:
  struct Plan;
  const Skeleton& skeleton_;
  int decimals_;
  double units_per_metre_ = 1.0;
  std::shared_ptr<const Plan> plan_;
};

// Writes BvhToString(clip, decimals) atomically (WriteFileAtomically).
void WriteBvh(const MotionClip& clip, const std::string& path, int decimals = 6);

}  // namespace swarmcap
