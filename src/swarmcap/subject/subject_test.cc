#include "swarmcap/subject/subject.h"

#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <random>
#include <string>

#include "swarmcap/body/kinematics.h"
#include "swarmcap/util/error.h"
#include "tests/testing.h"

namespace swarmcap {
namespace {

// A subject unlike the built-in one: longer legs, shorter arms, every
// marker moved from the marker set's starting offset by up to 2 cm.
Subject TrueSubject(const MarkerSet& set, uint32_t seed) {
  Subject s = SubjectFromMarkerSet(set, "truth");
  s.bone_scale.fill(1.0);
  for (int k : {kLKneeJoint, kRKneeJoint, kLAnkleJoint, kRAnkleJoint}) s.bone_scale[k] = 1.12;
  for (int k : {kLElbowJoint, kRElbowJoint, kLWristJoint, kRWristJoint}) s.bone_scale[k] = 0.92;
  for (int k = 1; k < kNumModelJoints; ++k) {
    if (k == kLHipJoint || k == kRHipJoint || k == kLShoulderJoint || k == kRShoulderJoint || k == kNeckJoint) {
      continue;  // bones from the root: free offsets, below
    }
    s.bone_offset[k] *= s.bone_scale[k];
  }
  // The hip centres a little wider, lower and further back than the built-in ones.
  s.bone_offset[kLHipJoint] += Eigen::Vector3d(0.015, -0.02, -0.01);
  s.bone_offset[kRHipJoint] += Eigen::Vector3d(-0.015, -0.02, -0.01);
  for (int k : {kLHipJoint, kRHipJoint}) s.bone_scale[k] = s.bone_offset[k].norm() / SubjectFromMarkerSet(set, "").bone_offset[k].norm();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.02, 0.02);
  for (SubjectMarker& m : s.markers) m.offset_m += Eigen::Vector3d(u(rng), u(rng), u(rng));
  return s;
}

// A pose of a stepping, arm-swinging motion at time t (every joint moving);
// `style` changes the motion.
Eigen::VectorXd MotionPose(double t, int style) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(kNumBodyParams);
  q[0] = 0.3 * t;
  q[1] = 1.0 + 0.02 * std::sin(6 * t);
  q[2] = 0.5;
  q[3] = 0.4 + 0.3 * std::sin(t);  // yaw
  for (int p = 6; p < kNumBodyParams; ++p) {
    q[p] = 0.45 * std::sin((2.1 + 0.8 * style) * t + (0.7 + 0.3 * style) * p) * (p % 3 == 1 ? 0.5 : 1.0);
  }
  return q;
}

// The subject's marker model: every marker rides on its joint at its
// offset, so its forward kinematics are SubjectMarkerPositions, and the
// 19-marker model of the same skeleton moves the same joints.
TEST(SubjectMarkerModel, ForwardKinematicsGiveTheSubjectsMarkers) {
  const Subject truth = TrueSubject(BuiltinMarkerSet("squat53"), 5);
  const BodyModel base = SubjectBodyModel(truth);
  const BodyModel model = SubjectMarkerModel(truth);
  ASSERT_EQ(model.num_markers(), static_cast<int>(truth.markers.size()));
  BodyData data(model), base_data(base);
  for (int f = 0; f < 5; ++f) {
    const Eigen::VectorXd q = MotionPose(0.37 * f, 1);
    ForwardKinematics(model, q, &data);
    ForwardKinematics(base, q, &base_data);
    const Eigen::Matrix3Xd expected = SubjectMarkerPositions(truth, base, q);
    for (int m = 0; m < model.num_markers(); ++m) {
      EXPECT_EQ(model.marker_names()[m], truth.markers[m].label);
      EXPECT_EQ(model.marker_joint(m), truth.markers[m].joint);
      EXPECT_LT((data.markers.col(m) - expected.col(m)).norm(), 1e-12) << truth.markers[m].label;
    }
    for (int k = 0; k < kNumModelJoints; ++k) {
      EXPECT_LT((data.joint_origin[k] - base_data.joint_origin[k]).norm(), 1e-15);
    }
  }
  // At the rest pose (root at the origin, unturned) a marker sits at its
  // joint plus its body-frame offset.
  Eigen::VectorXd rest = model.RestPose();
  rest.head<3>().setZero();
  ForwardKinematics(model, rest, &data);
  for (int m = 0; m < model.num_markers(); ++m) {
    const int k = truth.markers[m].joint;
    EXPECT_LT((data.markers.col(m) - data.joint_origin[k] - truth.markers[m].offset_m).norm(), 1e-12);
  }
  Subject none = truth;
  none.markers.clear();
  EXPECT_THROW(SubjectMarkerModel(none), InputError);
}

// A recording of the true subject, lab axes Z up, millimetres; `gap`
// removes one marker for a stretch.
C3dData Record(const Subject& truth, int num_frames, bool gap) {
  const BodyModel model = SubjectBodyModel(truth);
  C3dData c;
  c.path = "synthetic.c3d";
  c.rate_hz = 100.0;
  c.units = "mm";
  c.first_frame = 1;
  c.num_frames = num_frames;
  c.num_points = static_cast<int>(truth.markers.size());
  for (const SubjectMarker& m : truth.markers) c.labels.push_back("Sub01:" + m.label);
  c.descriptions.assign(c.num_points, "");
  c.subjects = {"Sub01"};
  c.AllocateSamples();
  // lab = R^T world for Z up: world (x, y, z) -> lab (x, -z, y).
  Eigen::Matrix3d world_from_lab;
  world_from_lab << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  for (int f = 0; f < num_frames; ++f) {
    const Eigen::Matrix3Xd x = SubjectMarkerPositions(truth, model, MotionPose(f / 100.0, 0));
    for (int m = 0; m < c.num_points; ++m) {
      if (gap && m == 3 && f >= 10 && f < 40) continue;
      const size_t s = c.Index(f, m);
      const Eigen::Vector3d lab = 1000.0 * (world_from_lab.transpose() * x.col(m));
      for (int i = 0; i < 3; ++i) c.xyz[3 * s + i] = static_cast<float>(lab[i]);
      c.residual[s] = 0.5f;
      c.camera_mask[s] = 7;
    }
  }
  return c;
}

TEST(SubjectTest, RecoversBonesAndMarkersOfASyntheticSubject) {
  const MarkerSet set = BuiltinMarkerSet("plug-in-gait");
  const Subject truth = TrueSubject(set, 3);
  const C3dData rec = Record(truth, 150, /*gap=*/true);
  SubjectCalibrationOptions o;
  o.frame_begin = 1;
  o.frame_end = 151;
  o.max_frames = 60;
  o.scale_prior = 1.0;  // exact data: let the data place the bones
  const Subject s = CalibrateSubject(rec, set, o);
  EXPECT_EQ(s.name, "Sub01");
  EXPECT_EQ(s.lab_up_axis, "+z");
  EXPECT_EQ(s.frames_used, 60);
  ASSERT_EQ(s.markers.size(), truth.markers.size());
  EXPECT_LT(s.rms_mm, 1.0) << s.solver_report;
  // The bones the markers pin down: thigh, shank, upper arm, and where the
  // hip centres sit in the pelvis. (Not the forearm: with one marker on the
  // hand the wrist centre is not observable, only its prior places it.)
  for (int k : {kLKneeJoint, kRKneeJoint, kLAnkleJoint, kRAnkleJoint, kLElbowJoint, kRElbowJoint}) {
    EXPECT_NEAR(s.bone_scale[k], truth.bone_scale[k], 0.03) << ModelJointName(k);
  }
  for (int k : {kLHipJoint, kRHipJoint}) {
    EXPECT_LT(1000.0 * (s.bone_offset[k] - truth.bone_offset[k]).norm(), 10.0) << ModelJointName(k) << " " << s.solver_report;
  }
  // The calibrated subject explains a motion it was not calibrated on (the
  // true subject in other poses), started from the true pose; the
  // built-in subject does not.
  const BodyModel true_model = SubjectBodyModel(truth);
  const Subject builtin = SubjectFromMarkerSet(set, "builtin");
  double worst = 0, worst_builtin = 0;
  for (int f = 0; f < 5; ++f) {
    const Eigen::VectorXd q_true = MotionPose(0.37 * f, 1);
    const Eigen::Matrix3Xd x = SubjectMarkerPositions(truth, true_model, q_true);
    Eigen::VectorXd q = q_true;
    worst = std::max(worst, FitSubjectPose(s, x, &q));
    q = q_true;
    worst_builtin = std::max(worst_builtin, FitSubjectPose(builtin, x, &q));
  }
  EXPECT_LT(worst, 2.0);
  EXPECT_GT(worst_builtin, 5.0);
  // The gap: marker 3 was recorded in fewer frames.
  EXPECT_LT(s.markers[3].samples, s.markers[0].samples);
}

// Unlabelled trajectories beside the labelled ones: one riding the left
// shank (an extra point of the subject), one moving on its own, one on the
// shank but recorded in too few frames.
TEST(SubjectTest, FindsTheUnlabelledPointsThatRideASegment) {
  const MarkerSet set = BuiltinMarkerSet("plug-in-gait");
  const Subject truth = TrueSubject(set, 4);
  C3dData rec = Record(truth, 120, false);
  Subject with_extra = truth;
  SubjectMarker shank;
  shank.label = "shank";
  shank.joint = kLKneeJoint;
  shank.offset_m = Eigen::Vector3d(0.06, -0.12, 0.05);
  with_extra.markers.push_back(shank);
  const BodyModel model = SubjectBodyModel(truth);
  C3dData out = rec;
  out.num_points += 3;
  out.labels.insert(out.labels.end(), {"*101", "*102", "*103"});
  out.descriptions.resize(out.num_points);
  out.AllocateSamples();
  Eigen::Matrix3d world_from_lab;
  world_from_lab << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  for (int f = 0; f < out.num_frames; ++f) {
    for (int p = 0; p < rec.num_points; ++p) {
      for (int i = 0; i < 3; ++i) out.xyz[3 * out.Index(f, p) + i] = rec.xyz[3 * rec.Index(f, p) + i];
      out.residual[out.Index(f, p)] = rec.residual[rec.Index(f, p)];
    }
    const Eigen::Matrix3Xd x = SubjectMarkerPositions(with_extra, model, MotionPose(f / 100.0, 0));
    const Eigen::Vector3d rides = x.col(x.cols() - 1);
    const Eigen::Vector3d own = x.col(0) + Eigen::Vector3d(0.3 * std::sin(0.2 * f), 0.2, 0.3 * std::cos(0.13 * f));
    const Eigen::Vector3d at[3] = {rides, own, rides + Eigen::Vector3d(0.0, 0.03, 0.0)};
    for (int k = 0; k < 3; ++k) {
      if (k == 2 && f % 3 != 0) continue;  // a third of the frames
      const int p = rec.num_points + k;
      const Eigen::Vector3d lab = 1000.0 * (world_from_lab.transpose() * at[k]);
      for (int i = 0; i < 3; ++i) out.xyz[3 * out.Index(f, p) + i] = static_cast<float>(lab[i]);
      out.residual[out.Index(f, p)] = 0.5f;
    }
  }
  SubjectCalibrationOptions o;
  o.scale_prior = 1.0;
  const Subject s = CalibrateSubject(out, set, o);
  ASSERT_EQ(s.markers.size(), truth.markers.size());
  ASSERT_EQ(s.extra_markers.size(), 1u);
  const SubjectMarker& e = s.extra_markers[0];
  EXPECT_EQ(e.label, "*101");
  EXPECT_EQ(e.joint, kLKneeJoint);
  EXPECT_LT(e.rms_mm, 2.0);
  EXPECT_EQ(e.samples, s.frames_used);
  // Where the calibrated model puts it is where it was recorded.
  const BodyModel calibrated = SubjectBodyModel(s);
  Subject as_marker = s;
  as_marker.markers = {e};
  for (int f : {0, 50, 100}) {
    const Eigen::Matrix3Xd x = SubjectMarkerPositions(truth, model, MotionPose(f / 100.0, 0));
    Eigen::VectorXd q = MotionPose(f / 100.0, 0);
    FitSubjectPose(s, x, &q);
    const Eigen::Matrix3Xd xe = SubjectMarkerPositions(as_marker, calibrated, q);
    const Eigen::Matrix3Xd want = SubjectMarkerPositions(with_extra, model, MotionPose(f / 100.0, 0));
    EXPECT_LT(1000.0 * (xe.col(0) - want.col(want.cols() - 1)).norm(), 5.0) << f;
  }
  // The subject file keeps them; none are looked for with extra_rms_m = 0.
  const Subject r = ParseSubjectJson(SubjectToJson(s), "subject.json");
  ASSERT_EQ(r.extra_markers.size(), 1u);
  EXPECT_EQ(r.extra_markers[0].label, "*101");
  EXPECT_EQ(r.extra_markers[0].joint, kLKneeJoint);
  EXPECT_LT((r.extra_markers[0].offset_m - e.offset_m).norm(), 1e-12);
  o.extra_rms_m = 0.0;
  EXPECT_TRUE(CalibrateSubject(out, set, o).extra_markers.empty());
}

TEST(SubjectTest, PicksTheMarkerSetThatNamesTheLabels) {
  const Subject truth = TrueSubject(BuiltinMarkerSet("cmu41"), 1);
  const C3dData rec = Record(truth, 5, false);
  EXPECT_EQ(BestBuiltinMarkerSet(rec).name, "cmu41");
}

TEST(SubjectTest, TooFewMatchingLabelsIsAnInputError) {
  const Subject truth = TrueSubject(BuiltinMarkerSet("plug-in-gait"), 1);
  C3dData rec = Record(truth, 5, false);
  for (std::string& l : rec.labels) l = "Sub01:X" + StripSubjectPrefix(l);  // none in the set
  try {
    CalibrateSubject(rec, BuiltinMarkerSet("plug-in-gait"), {});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("synthetic.c3d"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--markerset"), std::string::npos) << e.what();
  }
  SubjectCalibrationOptions o;
  o.frame_begin = 3;
  o.frame_end = 99;
  EXPECT_THROW(CalibrateSubject(Record(truth, 5, false), BuiltinMarkerSet("plug-in-gait"), o), UsageError);
}

TEST(SubjectTest, JsonRoundTrip) {
  Subject s = TrueSubject(BuiltinMarkerSet("plug-in-gait"), 2);
  s.method = "calibrated";
  s.lab_up_axis = "+z";
  s.world_from_lab << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  s.frame_begin = 5;
  s.frame_end = 245;
  s.markers[0].rms_mm = 3.25;
  const Subject r = ParseSubjectJson(SubjectToJson(s), "subject.json");
  EXPECT_EQ(r.name, s.name);
  EXPECT_EQ(r.frame_begin, 5);
  EXPECT_EQ(r.lab_up_axis, "+z");
  EXPECT_TRUE(r.world_from_lab.isApprox(s.world_from_lab));
  ASSERT_EQ(r.markers.size(), s.markers.size());
  for (size_t m = 0; m < s.markers.size(); ++m) {
    EXPECT_EQ(r.markers[m].label, s.markers[m].label);
    EXPECT_EQ(r.markers[m].joint, s.markers[m].joint);
    EXPECT_LT((r.markers[m].offset_m - s.markers[m].offset_m).norm(), 1e-12);
  }
  for (int k = 1; k < kNumModelJoints; ++k) EXPECT_DOUBLE_EQ(r.bone_scale[k], s.bone_scale[k]);
  EXPECT_DOUBLE_EQ(r.markers[0].rms_mm, 3.25);
}

TEST(SubjectTest, BadJsonNamesTheField) {
  const std::string good = SubjectToJson(TrueSubject(BuiltinMarkerSet("plug-in-gait"), 2));
  auto error_of = [](const std::string& text) {
    try {
      ParseSubjectJson(text, "s.json");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  std::string bad = good;
  bad.replace(bad.find("\"segment\": \"pelvis\""), 19, "\"segment\": \"tail\"");
  EXPECT_NE(error_of(bad).find("markers[0].segment"), std::string::npos) << error_of(bad);
  bad = good;
  bad.replace(bad.find("swarmcap-subject"), 16, "swarmcap-takeXXX");
  EXPECT_NE(error_of(bad).find("format"), std::string::npos);
  EXPECT_NE(error_of("[1, 2]").find("s.json"), std::string::npos);
  EXPECT_NE(error_of("{").find("s.json"), std::string::npos);
  // An extra point is checked as a marker is.
  bad = good;
  bad.replace(bad.find("\"extra_markers\": []"), 19,
              "\"extra_markers\": [{\"label\": \"*1\", \"segment\": \"tail\", \"offset\": [0, 0, 0]}]");
  EXPECT_NE(error_of(bad).find("extra_markers[0].segment"), std::string::npos) << error_of(bad);
}

// The shared real recordings: every one calibrates from its first 2 s to a
// few centimetres at most (skin markers slide; the 45-DOF model has no
// spine, so trunk markers carry the most).
TEST(SubjectTest, SharedRealRecordings) {
  const std::string dir = testing::SharedMarkersDir();
  if (dir.empty()) GTEST_SKIP() << "../shared/data/markers not found";
  for (const char* name : {"pycgm_walk_movement_trial.c3d", "cmu_s02_punch_t05.c3d", "nimble_squat.c3d"}) {
    const C3dData data = ReadC3d(dir + "/" + name);
    const Subject s = CalibrateSubject(data, BestBuiltinMarkerSet(data), {});
    EXPECT_GE(s.markers.size(), 39u) << name;
    EXPECT_LT(s.rms_mm, 25.0) << name << ": " << s.solver_report;
    for (int k = 1; k < kNumModelJoints; ++k) {
      EXPECT_GT(s.BoneLength(k), 0.03) << name << " " << ModelJointName(k);
    }
  }
}

// The walk's joint centres against Vicon's Plug-in Gait model outputs in the
// same file (segment origins: femur = knee, tibia = ankle, humerus = elbow,
// radius = wrist, clavicle = shoulder), every 4th frame of the whole trial
// tracked by fitting the subject calibrated on its first 2 s. Prints the
// mean and 95th percentile distance per joint (mm).
TEST(SubjectTest, WalkJointCentresAgainstViconPlugInGait) {
  const std::string dir = testing::SharedMarkersDir();
  if (dir.empty()) GTEST_SKIP() << "../shared/data/markers not found";
  const C3dData data = ReadC3d(dir + "/pycgm_walk_movement_trial.c3d");
  std::vector<std::pair<int, Eigen::VectorXd>> poses;
  const Subject s = CalibrateSubject(data, BestBuiltinMarkerSet(data), {}, &poses);
  const BodyModel model = SubjectBodyModel(s);
  BodyData body(model);
  auto point = [&](const std::string& label) {
    for (int p = 0; p < data.num_points; ++p) {
      if (StripSubjectPrefix(data.labels[p]) == label) return p;
    }
    return -1;
  };
  std::vector<int> subject_points;
  for (const SubjectMarker& m : s.markers) subject_points.push_back(point(m.label));
  const std::vector<std::pair<std::string, int>> joints = {
      {"LFEO", kLKneeJoint},  {"RFEO", kRKneeJoint},  {"LTIO", kLAnkleJoint},   {"RTIO", kRAnkleJoint},
      {"LHUO", kLElbowJoint}, {"RHUO", kRElbowJoint}, {"LRAO", kLWristJoint},   {"RRAO", kRWristJoint},
      {"LCLO", kLShoulderJoint}, {"RCLO", kRShoulderJoint}};
  std::map<std::string, std::vector<double>> dist;
  Eigen::VectorXd q = poses.front().second;
  double worst_fit = 0;
  for (int f = 0; f < data.num_frames; f += 4) {
    Eigen::Matrix3Xd measured(3, s.markers.size());
    for (size_t m = 0; m < s.markers.size(); ++m) {
      const int p = subject_points[m];
      if (p < 0 || data.Missing(f, p)) {
        measured.col(m).setConstant(std::numeric_limits<double>::quiet_NaN());
        continue;
      }
      const size_t i = data.Index(f, p);
      measured.col(m) = s.world_from_lab * (0.001 * Eigen::Vector3d(data.xyz[3 * i], data.xyz[3 * i + 1], data.xyz[3 * i + 2]));
    }
    worst_fit = std::max(worst_fit, FitSubjectPose(s, measured, &q));
    ForwardKinematics(model, q, &body);
    for (const auto& [label, joint] : joints) {
      const int p = point(label);
      ASSERT_GE(p, 0) << label;
      if (data.Missing(f, p)) continue;
      const size_t i = data.Index(f, p);
      const Eigen::Vector3d vicon = s.world_from_lab * (0.001 * Eigen::Vector3d(data.xyz[3 * i], data.xyz[3 * i + 1], data.xyz[3 * i + 2]));
      dist[label].push_back(1000.0 * (body.joint_origin[joint] - vicon).norm());
    }
  }
  std::printf("walk joint centres vs Vicon Plug-in Gait (mm, every 4th frame, subject from the first 2 s; worst frame "
              "fit rms %.1f mm):\n", worst_fit);
  for (const auto& [label, d] : dist) {
    std::vector<double> v = d;
    std::sort(v.begin(), v.end());
    double mean = 0;
    for (double x : v) mean += x / v.size();
    std::printf("  %s mean %.1f p95 %.1f (%zu frames)\n", label.c_str(), mean, v[static_cast<size_t>(0.95 * (v.size() - 1))],
                v.size());
    EXPECT_LT(mean, 100.0) << label;
  }
  EXPECT_LT(worst_fit, 30.0);
}

}  // namespace
}  // namespace swarmcap
