// swarmcap subject: calibrate a subject (bone lengths, marker offsets) from
// labelled frames of a C3D recording, or import a Vicon subject template.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include <fmt/core.h>

#include "swarmcap/body/builtin_skeleton.h"
#include "swarmcap/exe/commands.h"
#include "swarmcap/exe/pipeline.h"
#include "swarmcap/io/bvh.h"
#include "swarmcap/io/c3d.h"
#include "swarmcap/io/output_folder.h"
#include "swarmcap/io/vsk.h"
#include "swarmcap/subject/subject.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap::exe {
namespace {

struct SubjectArgs {
  std::string c3d, vsk, markerset, frames, out;
  int max_frames = 60;
  double offset_prior_mm = 50.0;
  double extra_rms_mm = 15.0;
  bool force = false, quiet = false;
};

// --frames A:B in the file's own frame numbers (end exclusive): "A:" runs to
// the end of the file, ":B" starts at its first frame; no --frames: the
// first 2 s.
void ParseFileFrames(const std::string& text, const C3dData& data, int* begin, int* end) {
  *begin = -1;
  *end = -1;
  if (text.empty()) return;
  const FrameRangeArg r = SplitFrameRangeArg(text);
  *begin = r.begin ? static_cast<int>(std::clamp<long>(*r.begin, -1, 1 << 30)) : data.first_frame;
  *end = r.end ? static_cast<int>(std::clamp<long>(*r.end, -1, 1 << 30)) : data.last_frame() + 1;
  if (*end <= *begin) throw UsageError("--frames A:B needs A < B, got " + QuoteInput(text));
}

// The subject's skeleton standing on the floor (y = 0) in its rest pose.
MotionClip SubjectClip(const Subject& subject) {
  MotionClip clip;
  clip.skeleton = SubjectSkeleton(subject);
  clip.skeleton.name = subject.name;
  clip.info.format = "bvh";
  clip.info.path = "subject.bvh";
  clip.motion.frame_time_s = 1.0 / 25.0;
  Eigen::VectorXd frame = clip.skeleton.RestFrame();
  std::vector<Eigen::Isometry3d> world;
  SkeletonForwardKinematics(clip.skeleton, frame, &world);
  double lowest = 0.0;
  for (size_t j = 0; j < world.size(); ++j) {
    lowest = std::min(lowest, world[j].translation().y());
    if (auto end = clip.skeleton.JointEnd(static_cast<int>(j))) lowest = std::min(lowest, (world[j] * *end).y());
  }
  const SkeletonJoint& root = clip.skeleton.joints[0];
  for (size_t k = 0; k < root.channels.size(); ++k) {
    if (root.channels[k] == Channel::kYposition) frame[root.first_channel + static_cast<int>(k)] = -lowest;
  }
  clip.motion.values = frame.transpose();
  return clip;
}

void PrintSubject(const Subject& s) {
  std::printf("subject %s (%s): %d markers from %s, frames %d:%d (%d used), lab up axis %s\n", s.name.c_str(),
              s.method.c_str(), static_cast<int>(s.markers.size()), s.marker_set.c_str(), s.frame_begin, s.frame_end,
              s.frames_used, s.lab_up_axis.c_str());
  if (s.method == "calibrated") {
    std::printf("  %-10s %-11s %8s %8s %8s\n", "marker", "segment", "rms_mm", "max_mm", "samples");
    for (const SubjectMarker& m : s.markers) {
      std::printf("  %-10s %-11s %8.1f %8.1f %8d\n", m.label.c_str(), std::string(ModelJointName(m.joint)).c_str(),
                  m.rms_mm, m.max_mm, m.samples);
    }
    if (!s.extra_markers.empty()) {
      std::printf("  extra points (unlabelled trajectories that ride a segment; modelled by the labeller, never a "
                  "label): %d\n",
                  static_cast<int>(s.extra_markers.size()));
      for (const SubjectMarker& m : s.extra_markers) {
        std::printf("  %-10s %-11s %8.1f %8.1f %8d\n", EscapeForTerminal(m.label, 10).c_str(),
                    std::string(ModelJointName(m.joint)).c_str(), m.rms_mm, m.max_mm, m.samples);
      }
    }
    std::printf("  bones (m):");
    for (int k = 1; k < kNumModelJoints; ++k) {
      std::printf(" %s %.3f", std::string(ModelJointName(k)).c_str(), s.BoneLength(k));
    }
    std::printf("\n  residual rms %.2f mm over every sample; %s\n", s.rms_mm, s.solver_report.c_str());
  }
}

void WarnUnmatched(const Subject& s) {
  if (s.unmatched_labels.empty()) return;
  std::string labels;
  for (const std::string& l : s.unmatched_labels) labels += (labels.empty() ? "" : " ") + l;
  std::fprintf(stderr, "swarmcap: warning: %d labels are not in the marker set %s and were left out: %s\n",
               static_cast<int>(s.unmatched_labels.size()), s.marker_set.c_str(),
               EscapeForTerminal(labels, 300).c_str());
}

}  // namespace

void AddSubjectCommand(CLI::App& app) {
  auto a = std::make_shared<SubjectArgs>();
  CLI::App* cmd = app.add_subcommand(
      "subject", "Calibrate a subject (bone lengths, marker offsets) from labelled frames of a C3D recording, or "
                 "import a Vicon subject template (VSK)");
  cmd->add_option("--c3d", a->c3d, "labelled recording to calibrate from");
  cmd->add_option("--frames", a->frames, "frames A:B of the recording (its own frame numbers, B exclusive; "
                                         "default: the first 2 s)");
  cmd->add_option("--markerset", a->markerset,
                  "marker set: virtual19|plug-in-gait|cmu41|squat53, a marker-set JSON or a VSK (default: the "
                  "built-in set naming most labels)");
  cmd->add_option("--vsk", a->vsk, "Vicon subject template: imported as the subject (alone) or as the marker set's "
                                   "starting offsets (with --c3d)");
  cmd->add_option("--max-frames", a->max_frames, "at most this many frames, evenly spaced, in the solve (1..10000)")
      ->capture_default_str();
  cmd->add_option("--offset-prior-mm", a->offset_prior_mm,
                  "sd of each marker's offset about the marker set's (or the VSK's) value, mm, in (0, 1000]: "
                  "smaller keeps the joint centres where the marker set puts them")
      ->capture_default_str();
  cmd->add_option("--extra-rms-mm", a->extra_rms_mm,
                  "an unlabelled trajectory recorded in half the frames or more that keeps to one segment within "
                  "this RMS (mm, 0..100; 0: none) becomes an extra point of the subject, which the labeller tells "
                  "from the markers beside it")
      ->capture_default_str();
  cmd->add_option("--out", a->out, "subject folder to write (subject.json, subject.bvh)")->required();
  cmd->add_flag("--quiet", a->quiet, "print nothing but warnings and errors");
  AddForceFlag(cmd, &a->force);
  cmd->callback([a] {
    if (a->c3d.empty() && a->vsk.empty()) throw UsageError("subject needs --c3d FILE (calibrate) or --vsk FILE (import)");
    if (!a->vsk.empty() && !a->markerset.empty()) throw UsageError("give --vsk or --markerset, not both");
    if (a->c3d.empty() && !a->frames.empty()) throw UsageError("--frames needs --c3d");
    SubjectCalibrationOptions options;
    options.max_frames = a->max_frames;
    options.offset_prior_m = a->offset_prior_mm / 1000.0;
    options.extra_rms_m = a->extra_rms_mm / 1000.0;
    std::string error;
    if (!options.IsValid(&error)) throw UsageError(error);
    std::vector<std::string> inputs;
    if (!a->c3d.empty()) inputs.push_back(a->c3d);
    if (!a->vsk.empty()) inputs.push_back(a->vsk);
    if (!a->markerset.empty() && std::filesystem::exists(a->markerset)) inputs.push_back(a->markerset);
    OutputFolder out(a->out, OutputRule{"subject", a->force, inputs});

    Subject subject;
    if (a->c3d.empty()) {
      const VskTemplate vsk = ReadVsk(a->vsk);
      subject = SubjectFromMarkerSet(vsk.markers, std::filesystem::path(a->vsk).stem().string());
    } else {
      const C3dData data = ReadC3d(a->c3d);
      ParseFileFrames(a->frames, data, &options.frame_begin, &options.frame_end);
      const MarkerSet set = !a->vsk.empty()         ? ReadVsk(a->vsk).markers
                            : !a->markerset.empty() ? LoadMarkerSetArg(a->markerset)
                                                    : BestBuiltinMarkerSet(data);
      subject = CalibrateSubject(data, set, options);
    }
    WriteFileAtomically(out.Path("subject.json"), SubjectToJson(subject));
    WriteBvh(SubjectClip(subject), out.Path("subject.bvh"));
    out.Commit();
    if (!a->quiet) {
      PrintSubject(subject);
      std::printf("wrote %s/subject.json, subject.bvh\n", a->out.c_str());
    }
    WarnUnmatched(subject);
  });
}

}  // namespace swarmcap::exe
