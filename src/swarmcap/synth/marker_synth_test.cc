#include "swarmcap/synth/marker_synth.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <map>

#include "swarmcap/camera/calibration_check.h"
#include "swarmcap/camera/calibration_io.h"
#include "swarmcap/io/output_folder.h"
#include "swarmcap/util/error.h"
#include "tests/testing.h"

namespace swarmcap {
namespace {
namespace fs = std::filesystem;

std::string TempDir(const std::string& name) {
  fs::path p =
      fs::temp_directory_path() / ("swarmcap_marker_synth_test_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  return p.string();
}

// A small recording in mm of a standing figure: head markers (LFHD, RFHD)
// above knee and ankle markers, plus a chest marker and one unlabelled
// point '*12' that drifts beside it. `up` is the lab's up axis (1: Y, 2: Z).
// LKNE is missing at frame 3 (a recorded gap); '*12' at frame 5.
C3dData SmallRecording(int up = 2, int frames = 10, double rate = 100.0) {
  C3dData c;
  c.path = "small.c3d";
  c.rate_hz = rate;
  c.units = "mm";
  c.first_frame = 1;
  c.num_frames = frames;
  c.labels = {"Kim:LFHD", "Kim:RFHD", "Kim:CLAV", "Kim:LKNE", "Kim:RKNE", "Kim:LANK", "Kim:RANK", "*12"};
  c.num_points = static_cast<int>(c.labels.size());
  c.descriptions.assign(c.num_points, "");
  c.AllocateSamples();
  // (left-right, forward, height) in mm.
  const double base[8][3] = {{80, 100, 1700}, {-80, 100, 1700}, {0, 120, 1400}, {100, 30, 500},
                             {-100, 30, 500}, {100, 0, 80},     {-100, 0, 80},  {300, 300, 1000}};
  for (int f = 0; f < frames; ++f) {
    for (int p = 0; p < c.num_points; ++p) {
      const double lr = base[p][0] + 2000.0 + 5.0 * f, fw = base[p][1] + 500.0 + 3.0 * f * (p + 1),
                   h = base[p][2];
      Eigen::Vector3d x = up == 2 ? Eigen::Vector3d(lr, fw, h) : Eigen::Vector3d(lr, h, -fw);
      const size_t s = c.Index(f, p);
      for (int k = 0; k < 3; ++k) c.xyz[3 * s + k] = static_cast<float>(x[k]);
      c.residual[s] = 0.5f;
      c.camera_mask[s] = 7;
    }
  }
  c.SetMissing(3, 3);  // LKNE
  c.SetMissing(5, 7);  // *12
  return c;
}

// A C3D written by the project's writer and read back: what the CLI sees.
C3dData ViaFile(const C3dData& c, const std::string& name) {
  const std::string dir = TempDir(name);
  fs::create_directories(dir);
  WriteC3d(c, dir + "/small.c3d");
  C3dData back = ReadC3d(dir + "/small.c3d");
  fs::remove_all(dir);
  return back;
}

int Label(const MarkerTake& t, const std::string& name) {
  for (size_t i = 0; i < t.truth.names.size(); ++i) {
    if (t.truth.names[i] == name) return static_cast<int>(i);
  }
  return -2;
}

// Every labelled detection lies on the projection of its truth marker.
void ExpectProjectionsMatch(const MarkerTake& t, double tol_px) {
  for (int f = 0; f < t.info.num_frames; ++f) {
    for (int v = 0; v < t.rig.num_cameras(); ++v) {
      const std::vector<int>& l = t.detection_labels.At(f, v);
      const Eigen::Matrix2Xd& d = t.detections.At(f, v);
      ASSERT_EQ(static_cast<Eigen::Index>(l.size()), d.cols());
      for (size_t k = 0; k < l.size(); ++k) {
        if (l[k] < 0) continue;
        const Eigen::Vector3d x = t.truth.positions[f].col(l[k]);
        ASSERT_TRUE(x.allFinite()) << "a detection of a missing sample, frame " << f;
        Eigen::Vector2d px;
        ASSERT_TRUE(t.rig.cameras[v].Project(x, &px));
        EXPECT_LT((px - d.col(static_cast<Eigen::Index>(k))).norm(), tol_px)
            << "frame " << f << " view " << v;
      }
    }
  }
}

TEST(MarkerSynthTest, GapIsAMissedDetectionInEveryViewAndAbsentFromTruth) {
  MarkerSynthOptions o;
  o.c3d_path = "small.c3d";
  MarkerSynthSummary s;
  const MarkerTake t = SynthesizeFromMarkers(ViaFile(SmallRecording(), "gap"), o, &s);
  ASSERT_EQ(t.truth.names.size(), 7u);  // the labelled markers, prefix stripped
  EXPECT_EQ(t.truth.names[0], "LFHD");
  const int lkne = Label(t, "LKNE");
  EXPECT_FALSE(t.truth.positions[3].col(lkne).allFinite());
  EXPECT_TRUE(t.truth.positions[2].col(lkne).allFinite());
  EXPECT_EQ(s.gap_misses, 4);  // one sample x 4 views
  for (int v = 0; v < 4; ++v) {
    const std::vector<int>& l3 = t.detection_labels.At(3, v);
    EXPECT_EQ(std::count(l3.begin(), l3.end(), lkne), 0);
    const std::vector<int>& l2 = t.detection_labels.At(2, v);
    EXPECT_EQ(std::count(l2.begin(), l2.end(), lkne), 1);
    EXPECT_EQ(t.detections.At(3, v).cols(), 7);  // 6 markers + *12
    EXPECT_EQ(t.detections.At(2, v).cols(), 8);
  }
  EXPECT_NEAR(s.gap_pct, 100.0 / 70.0, 1e-9);
  ExpectProjectionsMatch(t, 1e-6);
}

TEST(MarkerSynthTest, UnlabelledPointIsClutterLabelledEmpty) {
  MarkerSynthOptions o;
  o.c3d_path = "small.c3d";
  MarkerSynthSummary s;
  const MarkerTake t = SynthesizeFromMarkers(SmallRecording(), o, &s);
  EXPECT_EQ(s.unlabelled_points, 1);
  EXPECT_EQ(s.ghost_detections, 9 * 4);  // present in 9 of 10 frames, 4 views
  EXPECT_EQ(t.info.markers["unlabelled_points"], 1);
  for (int f = 0; f < 10; ++f) {
    const int ghosts = f == 5 ? 0 : 1;
    for (int v = 0; v < 4; ++v) {
      const std::vector<int>& l = t.detection_labels.At(f, v);
      EXPECT_EQ(std::count(l.begin(), l.end(), -1), ghosts);
    }
    // points.csv: every recorded point of the frame, labelled or not.
    const int present_markers = f == 3 ? 6 : 7;
    EXPECT_EQ(t.points.points[f].cols(), present_markers + ghosts);
    EXPECT_EQ(std::count(t.points.labels[f].begin(), t.points.labels[f].end(), -1), ghosts);
    for (size_t k = 0; k < t.points.labels[f].size(); ++k) {
      const int m = t.points.labels[f][k];
      if (m >= 0) EXPECT_LT((t.points.points[f].col(k) - t.truth.positions[f].col(m)).norm(), 1e-12);
    }
  }
}

TEST(MarkerSynthTest, ResamplingInterpolatesButNeverFillsAGap) {
  const C3dData c = SmallRecording(2, 10, 100.0);
  const std::vector<int> ids = {3};  // LKNE, missing at source frame 3
  const ResampledPoints up = ResampleC3dPoints(c, ids, 400.0);
  ASSERT_EQ(up.num_frames, 37);  // (10 - 1) * 4 + 1
  const Eigen::Matrix3Xd& x = up.points[0];
  // Source frame 2 (out 8) exists; 2..3 and 3..4 are gaps (out 9..15); out 12 is frame 3 itself.
  EXPECT_TRUE(x.col(8).allFinite());
  for (int k = 9; k <= 15; ++k) EXPECT_FALSE(x.col(k).allFinite()) << k;
  EXPECT_TRUE(x.col(16).allFinite());
  // Between frames 0 and 1: linear.
  const size_t s0 = c.Index(0, 3), s1 = c.Index(1, 3);
  EXPECT_NEAR(x(1, 1), 0.75 * c.xyz[3 * s0 + 1] + 0.25 * c.xyz[3 * s1 + 1], 1e-4);
  // Down-sampling picks samples (or their interpolation) and keeps the gap.
  const ResampledPoints down = ResampleC3dPoints(c, ids, 50.0);
  ASSERT_EQ(down.num_frames, 5);
  EXPECT_TRUE(down.points[0].col(1).allFinite());               // source frame 2
  const ResampledPoints odd = ResampleC3dPoints(c, ids, 30.0);  // times 0, 3.33, 6.67, 10 (frames)
  ASSERT_EQ(odd.num_frames, 3);
  EXPECT_FALSE(odd.points[0].col(1).allFinite());  // between 3 (missing) and 4
  // The whole synthesis at 400 fps: no detection of LKNE in the gap frames.
  MarkerSynthOptions o;
  o.c3d_path = "small.c3d";
  o.fps = 400.0;
  const MarkerTake t = SynthesizeFromMarkers(c, o);
  EXPECT_EQ(t.info.num_frames, 37);
  const int lkne = Label(t, "LKNE");
  for (int f = 9; f <= 15; ++f) {
    EXPECT_FALSE(t.truth.positions[f].col(lkne).allFinite());
    for (int v = 0; v < 4; ++v) {
      const auto& l = t.detection_labels.At(f, v);
      EXPECT_EQ(std::count(l.begin(), l.end(), lkne), 0);
    }
  }
  ExpectProjectionsMatch(t, 1e-6);
}

TEST(MarkerSynthTest, PlacementMatchesUpAxesAndPutsTheCentreAtTheVolumeCentre) {
  // A Y-up rig looking at (1, 1.2, -2), as a calibration file.
  RigPreset preset;
  preset.volume_center = Eigen::Vector3d(1.0, 1.2, -2.0);
  preset.camera_height_m = 2.5;
  const std::string dir = TempDir("place");
  fs::create_directories(dir);
  const std::string cams = dir + "/cameras.json";
  WriteCamerasJson(SelectViews(Pear16Rig(preset), {0, 3, 6, 9, 12}), cams);
  const RigScale scale = MeasureRigScale(ReadCalibration(cams));
  ASSERT_TRUE(scale.has_volume);
  MarkerSynthOptions o;
  o.c3d_path = "small.c3d";
  o.rig = cams;
  MarkerSynthSummary s;
  const MarkerTake t = SynthesizeFromMarkers(SmallRecording(2), o, &s);  // a Z-up lab
  EXPECT_EQ(s.lab_up.Name(), "+z");
  EXPECT_EQ(s.rig_up.Name(), "+y");
  EXPECT_EQ(t.rig.num_cameras(), 5);  // every camera of the file by default
  // The middle of the labelled markers' bounding box is the volume centre.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
  for (const Eigen::Matrix3Xd& p : t.truth.positions) {
    for (Eigen::Index m = 0; m < p.cols(); ++m) {
      if (!p.col(m).allFinite()) continue;
      lo = lo.cwiseMin(p.col(m));
      hi = hi.cwiseMax(p.col(m));
    }
  }
  EXPECT_LT((0.5 * (lo + hi) - scale.volume_center).norm(), 1e-9);
  // Head above ankles along the rig's +Y.
  const int head = Label(t, "LFHD"), ankle = Label(t, "LANK");
  EXPECT_NEAR(t.truth.positions[0](1, head) - t.truth.positions[0](1, ankle), 1.62, 1e-6);
  EXPECT_TRUE(s.views_not_seeing.empty());
  EXPECT_EQ(t.info.placement["lab_up_axis"], "+z");
  // none: the file's axes and origin, in metres.
  o.place = "none";
  const MarkerTake raw = SynthesizeFromMarkers(SmallRecording(2), o, &s);
  EXPECT_NEAR(raw.truth.positions[0](2, head), 1.7, 1e-6);
  // ... where cameras look past the subject, and say so.
  EXPECT_FALSE(s.views_not_seeing.empty());
  ASSERT_EQ(raw.info.synthesis["cameras_not_seeing_subject"].size(), s.views_not_seeing.size());
  for (int v : s.views_not_seeing) EXPECT_LT(s.visible_fraction[v], 0.5);
  fs::remove_all(dir);
}

// A recording with a Plug-in Gait femur's four segment points (LFEO = knee
// joint centre, LFEP = hip joint centre): the take gets the left hip and
// knee centres, placed like the markers, under the model's joint names.
TEST(MarkerSynthTest, PlugInGaitJointCentresArePlacedLikeTheMarkersForEvaluation) {
  C3dData c = SmallRecording(2);
  const std::vector<std::string> extra = {"Kim:LFEO", "Kim:LFEA", "Kim:LFEL", "Kim:LFEP"};
  C3dData d = c;
  d.labels.insert(d.labels.end(), extra.begin(), extra.end());
  d.num_points = static_cast<int>(d.labels.size());
  d.descriptions.assign(d.num_points, "");
  d.AllocateSamples();
  for (int f = 0; f < c.num_frames; ++f) {
    for (int p = 0; p < d.num_points; ++p) {
      const size_t s = d.Index(f, p);
      if (p < c.num_points) {
        const size_t sc = c.Index(f, p);
        for (int k = 0; k < 3; ++k) d.xyz[3 * s + k] = c.xyz[3 * sc + k];
        d.residual[s] = c.residual[sc];
        d.camera_mask[s] = c.camera_mask[sc];
        continue;
      }
      // Segment points 100 mm apart along x, 10 mm further each frame.
      for (int k = 0; k < 3; ++k) {
        d.xyz[3 * s + k] = static_cast<float>(k == 0 ? 2000 + 100 * (p - c.num_points) + 10 * f : 700);
      }
      d.residual[s] = 0.0f;
    }
  }
  d.SetMissing(4, c.num_points + 3);  // LFEP missing at frame 4: absent from the joint centres
  MarkerSynthOptions o;
  o.c3d_path = "small.c3d";
  o.place = "none";
  const MarkerTake t = SynthesizeFromMarkers(ViaFile(d, "pig"), o);
  // Segment points are no recorded markers.
  EXPECT_EQ(t.truth.names.size(), 7u);
  ASSERT_EQ(t.joint_centres.names, (std::vector<std::string>{"l_hip", "l_knee"}));
  ASSERT_EQ(t.joint_centres.size(), t.info.num_frames);
  for (int f = 0; f < t.info.num_frames; ++f) {
    const Eigen::Matrix3Xd& x = t.joint_centres.positions[f];
    EXPECT_NEAR(x(0, 1), 2.0 + 0.01 * f, 1e-6) << "LFEO, frame " << f;  // knee
    EXPECT_NEAR(x(2, 1), 0.7, 1e-6);
    if (f == 4) {
      EXPECT_FALSE(x.col(0).allFinite());
    } else {
      EXPECT_NEAR(x(0, 0), 2.3 + 0.01 * f, 1e-6) << "LFEP, frame " << f;  // hip
    }
  }
  EXPECT_EQ(t.info.markers["joint_centres"]["points"]["l_knee"], "Kim:LFEO");
  // Auto placement moves them with the markers.
  o.place = "auto";
  const MarkerTake placed = SynthesizeFromMarkers(ViaFile(d, "pig2"), o);
  const int knee = Label(placed, "LKNE");
  const Eigen::Vector3d shift_raw = t.joint_centres.positions[0].col(1) - t.truth.positions[0].col(knee);
  const Eigen::Vector3d shift = placed.joint_centres.positions[0].col(1) - placed.truth.positions[0].col(knee);
  EXPECT_NEAR(shift.norm(), shift_raw.norm(), 1e-6);
  // A recording without them: none, and no file.
  const MarkerTake plain = SynthesizeFromMarkers(SmallRecording(2), o);
  EXPECT_TRUE(plain.joint_centres.names.empty());
  EXPECT_FALSE(plain.info.markers.contains("joint_centres"));
}

TEST(MarkerSynthTest, DeterministicWithTheSeedAndNoiseOnTop) {
  MarkerSynthOptions o;
  o.c3d_path = "small.c3d";
  o.detection_rate = 0.8;
  o.false_positives_pct = 50.0;
  o.noise_px = 1.0;
  o.seed = 7;
  MarkerSynthSummary s;
  const MarkerTake a = SynthesizeFromMarkers(SmallRecording(), o, &s);
  const MarkerTake b = SynthesizeFromMarkers(SmallRecording(), o);
  EXPECT_GT(s.missed, 0);
  EXPECT_GT(s.false_detections, 0);
  bool differs = false;
  o.seed = 8;
  const MarkerTake c = SynthesizeFromMarkers(SmallRecording(), o);
  for (int f = 0; f < 10; ++f) {
    for (int v = 0; v < 4; ++v) {
      ASSERT_EQ(a.detections.At(f, v), b.detections.At(f, v));
      ASSERT_EQ(a.detection_labels.At(f, v), b.detection_labels.At(f, v));
      differs |= a.detections.At(f, v).cols() != c.detections.At(f, v).cols() ||
                 !a.detections.At(f, v).isApprox(c.detections.At(f, v));
    }
    ASSERT_EQ(a.points.points[f], b.points.points[f]);
    ASSERT_EQ(a.points.labels[f], b.points.labels[f]);
  }
  EXPECT_TRUE(differs);
  ExpectProjectionsMatch(a, 8.0);  // 1 px sigma
}

TEST(MarkerSynthTest, PerturbedPointsGetDrNoiseAndFalsePointsOnlyWhenAsked) {
  MarkerSynthOptions o;
  o.c3d_path = "small.c3d";
  o.detection_rate = 0.5;
  o.false_positives_pct = 100.0;
  o.noise_mm = 5.0;
  MarkerSynthSummary s;
  const MarkerTake plain = SynthesizeFromMarkers(SmallRecording(), o, &s);
  EXPECT_EQ(s.points, 7 * 10 - 1 + 9);  // every recorded point, exactly
  EXPECT_EQ(s.false_points, 0);
  o.perturb_points = true;
  const MarkerTake t = SynthesizeFromMarkers(SmallRecording(), o, &s);
  EXPECT_GT(s.false_points, 20);  // Poisson(7) a frame
  long labelled = 0, kept = 0;
  for (int f = 0; f < 10; ++f) {
    // The detections do not depend on perturb_points.
    for (int v = 0; v < 4; ++v) ASSERT_EQ(t.detections.At(f, v), plain.detections.At(f, v));
    for (size_t k = 0; k < t.points.labels[f].size(); ++k) {
      const int m = t.points.labels[f][k];
      if (m < 0) continue;
      ++labelled;
      const double d = (t.points.points[f].col(static_cast<Eigen::Index>(k)) - t.truth.positions[f].col(m)).norm();
      EXPECT_GT(d, 0.0);
      EXPECT_LT(d, 0.05);  // 5 mm sigma per axis
    }
    kept += static_cast<long>(t.points.labels[f].size());
  }
  EXPECT_GT(labelled, 10);
  EXPECT_LT(labelled, 69);  // DR 0.5 of 69 labelled samples
  EXPECT_EQ(kept, s.points);
  EXPECT_EQ(t.info.synthesis["perturb_points"], true);
}

TEST(MarkerSynthTest, WrittenTakeReadsBackAndTheNineteenMarkerReaderRefusesIt) {
  MarkerSynthOptions o;
  o.c3d_path = "small.c3d";
  o.false_positives_pct = 30.0;
  const MarkerTake t = SynthesizeFromMarkers(SmallRecording(), o);
  const std::string dir = TempDir("write");
  {
    OutputFolder out(dir, OutputRule{"synth"});
    WriteMarkerTakeFiles(t, out);
    out.Commit();
  }
  const MarkerTake r = ReadMarkerTake(dir);
  EXPECT_EQ(r.truth.names, t.truth.names);
  ASSERT_EQ(r.truth.size(), 10);
  EXPECT_FALSE(r.truth.positions[3].col(Label(t, "LKNE")).allFinite());
  EXPECT_LT((r.truth.positions[2] - t.truth.positions[2]).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(r.detections.TotalCount(), t.detections.TotalCount());
  EXPECT_EQ(r.points.TotalCount(), t.points.TotalCount());
  const DetectionLabels dl =
      ReadDetectionLabelsCsv(dir + "/detection_labels.csv", dir + "/detections.csv", 10, 4, &r.truth.names);
  EXPECT_EQ(dl.labels, t.detection_labels.labels);
  PointFrames pts = r.points;
  ReadPointLabelsCsv(dir + "/point_labels.csv", dir + "/points.csv", r.truth.names, &pts);
  EXPECT_EQ(pts.labels, t.points.labels);
  try {
    ReadTake(dir);
    ADD_FAILURE() << "ReadTake read a take of recorded markers";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("subject"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ReadTakeHeader(dir), UsageError);
  fs::remove_all(dir);
}

TEST(MarkerSynthTest, ErrorsForARecordingWithoutLabelledMarkersAndBadOptions) {
  C3dData c = SmallRecording();
  for (std::string& l : c.labels) l = "*" + std::to_string(&l - &c.labels[0] + 1);
  MarkerSynthOptions o;
  o.c3d_path = "small.c3d";
  EXPECT_THROW(SynthesizeFromMarkers(c, o), InputError);
  o.place = "centre";
  EXPECT_THROW(SynthesizeFromMarkers(SmallRecording(), o), UsageError);
  o.place = "auto";
  o.views = {0, 16};
  EXPECT_THROW(SynthesizeFromMarkers(SmallRecording(), o), UsageError);
  o.views = {};
  o.frame_begin = 20;
  EXPECT_THROW(SynthesizeFromMarkers(SmallRecording(), o), UsageError);
}

// The shared recordings, with pear16 and the real Qualisys rig.
TEST(MarkerSynthTest, SharedRecordingsProjectAndCountUp) {
  SWARMCAP_REQUIRE_SHARED_MARKERS(markers);
  SWARMCAP_REQUIRE_SHARED_MOCAP(mocap);
  const std::string qca = mocap + "/calib_pose2sim_4cam_qualisys.qca.txt";
  for (const char* file : {"pycgm_walk_movement_trial.c3d", "nimble_squat.c3d", "cmu_s02_punch_t05.c3d"}) {
    const C3dData data = ReadC3d(markers + "/" + file);
    for (const std::string rig : {std::string("pear16"), qca}) {
      SCOPED_TRACE(std::string(file) + " on " + rig);
      MarkerSynthOptions o;
      o.c3d_path = file;
      o.rig = rig;
      o.frame_end = 240;
      MarkerSynthSummary s;
      const MarkerTake t = SynthesizeFromMarkers(data, o, &s);
      EXPECT_EQ(t.info.num_frames, 240);
      EXPECT_EQ(t.rig.num_cameras(), 4);
      EXPECT_GE(s.markers, 39);
      ExpectProjectionsMatch(t, 1e-6);
      // Every labelled marker visible in a view is detected there exactly once (DR 1).
      for (int f = 0; f < 240; f += 7) {
        for (int v = 0; v < 4; ++v) {
          const std::vector<int>& l = t.detection_labels.At(f, v);
          for (Eigen::Index m = 0; m < t.truth.positions[f].cols(); ++m) {
            const Eigen::Vector3d x = t.truth.positions[f].col(m);
            Eigen::Vector2d px;
            const bool in = x.allFinite() && t.rig.cameras[v].Project(x, &px) && t.rig.cameras[v].InImage(px);
            EXPECT_EQ(std::count(l.begin(), l.end(), static_cast<int>(m)), in ? 1 : 0)
                << "frame " << f << " view " << v;
          }
        }
      }
      // Counts add up: detections = markers + unlabelled points + false ones; each
      // present labelled sample is detected or outside an image in every view.
      EXPECT_EQ(t.detections.TotalCount(), s.marker_detections + s.ghost_detections + s.false_detections);
      long present = 0, labelled_points = 0, truth_samples = 0;
      for (int f = 0; f < 240; ++f) {
        for (Eigen::Index m = 0; m < t.truth.positions[f].cols(); ++m)
          truth_samples += t.truth.positions[f].col(m).allFinite();
        for (int l : t.points.labels[f]) labelled_points += l >= 0;
        present += t.points.points[f].cols();
      }
      EXPECT_EQ(labelled_points, truth_samples);
      EXPECT_EQ(present, s.points);
      EXPECT_EQ(s.gap_misses, (240L * s.markers - truth_samples) * 4);
      EXPECT_LE(s.marker_detections, truth_samples * 4);
      EXPECT_EQ(s.marker_detections + s.ghost_detections + s.outside_image, (present)*4);
      EXPECT_TRUE(s.views_not_seeing.empty());
      if (std::string(file) == "pycgm_walk_movement_trial.c3d") {
        EXPECT_EQ(s.unlabelled_points, 42);
        // Vicon's Plug-in Gait joint centres: hips, knees, ankles, shoulders, elbows, wrists.
        EXPECT_EQ(t.joint_centres.names.size(), 12u);
        ASSERT_EQ(t.joint_centres.size(), 240);
        const int knee = Label(t, "LKNE");
        const Eigen::Vector3d kjc = t.joint_centres.positions[0].col(1);
        EXPECT_EQ(t.joint_centres.names[1], "l_knee");
        // The knee joint centre lies inside the knee, a few cm from its lateral marker.
        EXPECT_LT((kjc - t.truth.positions[0].col(knee)).norm(), 0.12);
        EXPECT_GT((kjc - t.truth.positions[0].col(knee)).norm(), 0.02);
      } else {
        EXPECT_TRUE(t.joint_centres.names.empty()) << file;
      }
    }
  }
}

}  // namespace
}  // namespace swarmcap
