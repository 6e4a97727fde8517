// A small recording for the command-line tests of the real-marker verbs
// (subject, label, fit/track --subject): the built-in subject with Plug-in
// Gait markers, labelled "Kim:<marker>", in millimetres at 100 Hz, Y up,
// every joint from `first_swaying_param` on swaying as
// amplitude * sin(rate * frame * (1 + p % period) + p), written as a C3D.
#pragma once

#include <cmath>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "swarmcap/body/body_model.h"
#include "swarmcap/body/marker_set.h"
#include "swarmcap/io/c3d.h"
#include "swarmcap/subject/subject.h"

namespace swarmcap::testing {

struct TestRecording {
  int first_frame = 101;
  int num_frames = 120;
  int first_swaying_param = 6;
  double amplitude = 0.3;  // radians
  double rate = 0.05;      // radians per frame
  int period = 4;
  double lean = 0.0;       // q[3], radians
  // Points after the subject's markers: their labels, and their position
  // (mm) in frame f (0-based) for extra point e.
  std::vector<std::string> extra_labels;
  std::function<Eigen::Vector3d(int f, int e)> extra_mm;
  // Whether marker m (0-based, the subject's order) is missing in frame f.
  std::function<bool(int f, int m)> missing;
};

// Writes dir/trial.c3d and returns its path.
inline std::string WriteTestRecording(const std::string& dir, const TestRecording& r) {
  const Subject subject = SubjectFromMarkerSet(BuiltinMarkerSet("plug-in-gait"), "builtin");
  const BodyModel model = SubjectBodyModel(subject);
  const int n = static_cast<int>(subject.markers.size());
  C3dData c;
  c.rate_hz = 100.0;
  c.units = "mm";
  c.first_frame = r.first_frame;
  c.num_frames = r.num_frames;
  c.num_points = n + static_cast<int>(r.extra_labels.size());
  for (const SubjectMarker& m : subject.markers) c.labels.push_back("Kim:" + m.label);
  for (const std::string& l : r.extra_labels) c.labels.push_back(l);
  c.descriptions.assign(c.num_points, "");
  c.AllocateSamples();  // every sample missing until written
  for (int f = 0; f < c.num_frames; ++f) {
    Eigen::VectorXd q = Eigen::VectorXd::Zero(kNumBodyParams);
    q[1] = 1.0;
    q[3] = r.lean;
    for (int p = r.first_swaying_param; p < kNumBodyParams; ++p) {
      q[p] = r.amplitude * std::sin(r.rate * f * (1 + p % r.period) + p);
    }
    const Eigen::Matrix3Xd x = SubjectMarkerPositions(subject, model, q);
    for (int m = 0; m < c.num_points; ++m) {
      if (m < n && r.missing && r.missing(f, m)) continue;
      const Eigen::Vector3d v = m < n ? Eigen::Vector3d(1000.0 * x.col(m)) : r.extra_mm(f, m - n);
      const size_t s = c.Index(f, m);
      for (int i = 0; i < 3; ++i) c.xyz[3 * s + i] = static_cast<float>(v[i]);
      c.residual[s] = 1.0f;
      c.camera_mask[s] = 3;
    }
  }
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/trial.c3d";
  WriteC3d(c, path);
  return path;
}

}  // namespace swarmcap::testing
