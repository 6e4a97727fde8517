// The Python module `swarmcap` (pybind11): the library's readers, synthesis,
// tracker and metrics with NumPy arrays in and out. Units as everywhere in
// swarmcap: metres and radians in arrays, pixels for detections,
// millimetres in the metrics. Errors are the library's: InputError ->
// swarmcap.InputError, UsageError -> swarmcap.UsageError (both ValueError),
// with the same file:line:field text as the command line.
#include <cmath>
#include <string>
#include <vector>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "swarmcap/body/markers.h"
#include "swarmcap/camera/calibration_io.h"
#include "swarmcap/eval/metrics.h"
#include "swarmcap/io/motion_io.h"
#include "swarmcap/io/take.h"
#include "swarmcap/io/take_files.h"
#include "swarmcap/io/take_range.h"
#include "swarmcap/synth/synthesize.h"
#include "swarmcap/track/oracle_fit.h"
#include "swarmcap/track/track_output.h"
#include "swarmcap/track/tracker.h"
#include "swarmcap/util/error.h"

namespace py = pybind11;
using namespace pybind11::literals;

namespace swarmcap {
namespace {

// frames x markers x 3 (NaN where a marker is absent) from a MarkerTrack.
py::array_t<double> MarkerArray(const MarkerTrack& track) {
  const py::ssize_t n = track.size();
  py::array_t<double> out({n, static_cast<py::ssize_t>(kNumMarkers), static_cast<py::ssize_t>(3)});
  auto a = out.mutable_unchecked<3>();
  for (py::ssize_t f = 0; f < n; ++f) {
    for (int m = 0; m < kNumMarkers; ++m) {
      for (int k = 0; k < 3; ++k) a(f, m, k) = track.positions[f](k, m);
    }
  }
  return out;
}

// The inverse: `frames` (length F) and an F x M x 3 array.
MarkerTrack MarkerTrackFromArray(const std::vector<int>& frames, const py::array_t<double>& markers) {
  if (markers.ndim() != 3 || markers.shape(1) != kNumMarkers || markers.shape(2) != 3) {
    throw UsageError("markers: expected an array of shape (frames, " + std::to_string(kNumMarkers) + ", 3)");
  }
  if (static_cast<size_t>(markers.shape(0)) != frames.size()) {
    throw UsageError("frames: expected one frame number per row of markers");
  }
  auto a = markers.unchecked<3>();
  MarkerTrack track;
  track.frames = frames;
  for (py::ssize_t f = 0; f < markers.shape(0); ++f) {
    Eigen::Matrix3Xd p(3, kNumMarkers);
    for (int m = 0; m < kNumMarkers; ++m) {
      for (int k = 0; k < 3; ++k) p(k, m) = a(f, m, k);
    }
    track.positions.push_back(p);
  }
  return track;
}

std::vector<std::string> MarkerNameList() {
  std::vector<std::string> names;
  for (int m = 0; m < kNumMarkers; ++m) names.emplace_back(MarkerName(m));
  return names;
}

py::dict CameraDict(const Camera& c) {
  return py::dict("name"_a = c.name, "width"_a = c.width, "height"_a = c.height, "K"_a = c.K,
                  "dist"_a = Eigen::VectorXd(c.dist), "R"_a = c.R, "t"_a = c.t, "center"_a = c.Center());
}

py::list CameraList(const Rig& rig) {
  py::list cams;
  for (const Camera& c : rig.cameras) cams.append(CameraDict(c));
  return cams;
}

// N x 4 (frame, view, u, v), in (frame, view, file) order.
py::array_t<double> DetectionArray(const Detections& d) {
  const py::ssize_t n = d.TotalCount();
  py::array_t<double> out({n, static_cast<py::ssize_t>(4)});
  auto a = out.mutable_unchecked<2>();
  py::ssize_t row = 0;
  for (int f = 0; f < d.num_frames(); ++f) {
    for (int v = 0; v < d.num_views(); ++v) {
      const Eigen::Matrix2Xd& px = d.At(f, v);
      for (int k = 0; k < px.cols(); ++k, ++row) {
        a(row, 0) = f;
        a(row, 1) = v;
        a(row, 2) = px(0, k);
        a(row, 3) = px(1, k);
      }
    }
  }
  return out;
}

// A take read from a folder (or synthesised), kept whole so that track() and
// the arrays come from the same data.
struct PyTake {
  Take take;
  std::string dir;  // where it was read from ("" for a synthesised take not written)
};

py::array_t<double> PoseArray(const PoseTrack& poses) {
  const py::ssize_t n = poses.size();
  const py::ssize_t dof = n ? poses.q[0].size() : kNumBodyParams;
  py::array_t<double> out({n, dof});
  auto a = out.mutable_unchecked<2>();
  for (py::ssize_t f = 0; f < n; ++f) {
    for (py::ssize_t k = 0; k < dof; ++k) a(f, k) = poses.q[f](k);
  }
  return out;
}

struct PyTrackResult {
  TrackReport report;
};

void SetIfGiven(const py::dict& kw, const char* key, auto* field) {
  if (kw.contains(key)) *field = kw[key].cast<std::remove_pointer_t<decltype(field)>>();
}

TrackerOptions TrackerOptionsFromKwargs(uint64_t seed, const std::string& init, const py::kwargs& kw) {
  TrackerOptions o;
  o.seed = seed;
  o.init = init;
  bool paper = false;
  std::vector<std::string> known = {"algorithm", "likelihood", "config", "threads", "paper",
                                    "point_prior", "recovery_sweeps", "refine", "prediction"};
  for (auto item : kw) {
    const std::string key = py::str(item.first);
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      throw UsageError("track: unknown option '" + key + "'");
    }
  }
  SetIfGiven(kw, "algorithm", &o.algorithm);
  SetIfGiven(kw, "likelihood", &o.likelihood.type);
  SetIfGiven(kw, "config", &o.config);
  SetIfGiven(kw, "threads", &o.threads);
  SetIfGiven(kw, "paper", &paper);
  SetIfGiven(kw, "point_prior", &o.point_prior_weight);
  SetIfGiven(kw, "recovery_sweeps", &o.recovery_sweeps);
  SetIfGiven(kw, "refine", &o.refine);
  SetIfGiven(kw, "prediction", &o.prediction);
  if (paper) o = TrackerOptions::Paper(o);
  std::string error;
  if (!o.IsValid(&error)) throw UsageError(error);
  return o;
}

}  // namespace
}  // namespace swarmcap

PYBIND11_MODULE(swarmcap, m) {
  using namespace swarmcap;
  m.doc() =
      "swarmcap: marker-based human motion capture from calibrated multi-view 2-D marker detections.\n"
      "Arrays are NumPy: metres and radians for positions and poses, pixels for detections,\n"
      "millimetres in the metrics. Errors raise swarmcap.InputError (a bad file; the message names\n"
      "the file, line and field) or swarmcap.UsageError (a bad option), both ValueErrors.";
  static py::exception<InputError> input_error(m, "InputError", PyExc_ValueError);
  static py::exception<UsageError> usage_error(m, "UsageError", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      input_error(e.what());
    } catch (const UsageError& e) {
      usage_error(e.what());
    }
  });
  m.attr("__version__") = "0.1.0";
  m.attr("marker_names") = MarkerNameList();

  m.def(
      "read_motion",
      [](const std::string& path, const std::string& skeleton, const std::string& units) {
        MotionReadOptions o;
        o.skeleton_path = skeleton;
        o.units = units;
        const MotionClip clip = ReadMotion(path, o);
        py::list joints;
        for (const SkeletonJoint& j : clip.skeleton.joints) {
          py::list channels;
          for (Channel c : j.channels) channels.append(ChannelName(c));
          joints.append(py::dict("name"_a = j.name, "parent"_a = j.parent, "offset"_a = j.offset,
                                 "channels"_a = channels));
        }
        return py::dict("path"_a = clip.info.path, "format"_a = clip.info.format, "family"_a = clip.info.family,
                        "metres_per_unit"_a = clip.info.metres_per_unit, "units_source"_a = clip.info.units_source,
                        "fps"_a = clip.motion.NominalFps(), "frame_time_s"_a = clip.motion.frame_time_s,
                        "joints"_a = joints, "values"_a = clip.motion.values,
                        "first_frame_is_tpose"_a = clip.info.first_frame_is_tpose);
      },
      "path"_a, "skeleton"_a = "", "units"_a = "",
      "Reads a motion file (.bvh, .amc with skeleton=ASF, .asf). Returns a dict: joints (name, parent,\n"
      "offset in metres, channels), values (frames x channels: metres and radians), fps, format,\n"
      "family, metres_per_unit and how the unit was found (units= overrides: m|cm|mm|inch|cmu).");

  m.def(
      "read_calibration", [](const std::string& path) { return CameraList(ReadCalibration(path)); }, "path"_a,
      "Reads a calibration (cameras.json, OpenCV intri.yml/extri.yml, Pose2Sim/anipose .toml, Qualisys\n"
      ".qca.txt, or a folder holding one). Returns a list of cameras: name, width, height, K (3x3),\n"
      "dist (k1 k2 p1 p2 k3), R and t (x_cam = R x_world + t, metres), center (metres).");

  py::class_<PyTake>(m, "Take", "A take: cameras, unlabelled 2-D detections and, when known, the truth.")
      .def_property_readonly("dir", [](const PyTake& t) { return t.dir; }, "the folder it was read from")
      .def_property_readonly("fps", [](const PyTake& t) { return t.take.info.fps; })
      .def_property_readonly("num_frames", [](const PyTake& t) { return t.take.info.num_frames; })
      .def_property_readonly("views", [](const PyTake& t) { return t.take.info.views; }, "camera names")
      .def_property_readonly("cameras", [](const PyTake& t) { return CameraList(t.take.rig); })
      .def_property_readonly("detections", [](const PyTake& t) { return DetectionArray(t.take.detections); },
                             "N x 4 array: frame, view, u, v (pixels)")
      .def_property_readonly("marker_names", [](const PyTake&) { return MarkerNameList(); })
      .def_property_readonly(
          "truth",
          [](const PyTake& t) -> py::object {
            if (!t.take.truth) return py::none();
            return MarkerArray(*t.take.truth);
          },
          "frames x markers x 3 array (metres, NaN where absent), or None")
      .def_property_readonly("truth_frames",
                             [](const PyTake& t) -> py::object {
                               if (!t.take.truth) return py::none();
                               return py::cast(t.take.truth->frames);
                             })
      .def("__repr__", [](const PyTake& t) {
        return "<swarmcap.Take " + (t.dir.empty() ? std::string("(in memory)") : t.dir) + ": " +
               std::to_string(t.take.info.num_frames) + " frames, " + std::to_string(t.take.info.views.size()) +
               " views>";
      });

  m.def(
      "read_take", [](const std::string& dir) { return PyTake{ReadTake(dir), dir}; }, "dir"_a,
      "Reads a take folder (docs/FORMATS.md).");

  m.def(
      "synth",
      [](const std::string& motion, const std::string& out, const std::string& skeleton,
         const std::vector<int>& views, double fps, double detection_rate, double false_positives,
         const std::string& clutter, double noise_mm, double noise_px, int frame_begin, int frame_end,
         uint64_t seed, const std::string& truth, double duration_s) {
        SynthOptions o;
        o.motion = motion;
        o.skeleton_path = skeleton;
        o.views = views;
        o.fps = fps;
        o.detection_rate = detection_rate;
        o.false_positives_pct = false_positives;
        o.clutter = clutter;
        o.noise_mm = noise_mm;
        o.noise_px = noise_px;
        o.frame_begin = frame_begin;
        o.frame_end = frame_end;
        o.seed = seed;
        o.truth = truth;
        o.builtin_duration_s = duration_s;
        std::string error;
        if (!o.IsValid(&error)) throw UsageError(error);
        PyTake t{Synthesize(o), out};
        if (!out.empty()) WriteTake(t.take, out);
        return t;
      },
      "motion"_a, "out"_a = "", "skeleton"_a = "", "views"_a = std::vector<int>{0, 4, 8, 12}, "fps"_a = 25.0,
      "detection_rate"_a = 1.0, "false_positives"_a = 0.0, "clutter"_a = "uniform", "noise_mm"_a = 0.0,
      "noise_px"_a = 0.0, "frame_begin"_a = 0, "frame_end"_a = -1, "seed"_a = 1, "truth"_a = "source",
      "duration_s"_a = 4.0,
      "Synthesises a take from a clip (.bvh, .amc with skeleton=) or builtin:walk|jog|jump|skip|wave|stretch,\n"
      "as `swarmcap synth` does (same defaults); writes it to `out` when given. Returns a Take.");

  py::class_<PyTrackResult>(m, "TrackResult", "What track() found, frame by frame.")
      .def_property_readonly("markers", [](const PyTrackResult& r) { return MarkerArray(r.report.result.markers); },
                             "frames x markers x 3 (metres)")
      .def_property_readonly("smooth", [](const PyTrackResult& r) { return r.report.summary["smooth"].dump(); },
                             "what the smoother did (JSON text)")
      .def_property_readonly("marker_names", [](const PyTrackResult&) { return MarkerNameList(); })
      .def_property_readonly("frame_numbers", [](const PyTrackResult& r) { return r.report.result.poses.frames; })
      .def_property_readonly("poses", [](const PyTrackResult& r) { return PoseArray(r.report.result.poses); },
                             "frames x 45 pose parameters q0..q44 (metres, radians), named by pose_names")
      .def_property_readonly("pose_names", [](const PyTrackResult& r) { return r.report.result.poses.names; },
                             "the 45 pose parameters' names (poses.csv's header: root_tx, ..., neck_r?)")
      .def_property_readonly(
          "frames",
          [](const PyTrackResult& r) {
            std::vector<int> frame;
            std::vector<double> fitness, ms, support, reproj_px;
            std::vector<long> evaluations;
            std::vector<std::string> status, unsupported;
            for (const FrameEstimate& f : r.report.result.frames) {
              frame.push_back(f.frame);
              fitness.push_back(f.fitness);
              evaluations.push_back(f.evaluations);
              ms.push_back(f.ms);
              support.push_back(f.quality.support);
              reproj_px.push_back(f.quality.reproj_px);
              status.push_back(f.status);
              std::string u;
              for (const std::string& p : f.quality.unsupported) u += (u.empty() ? "" : "|") + p;
              unsupported.push_back(u);
            }
            return py::dict("frame"_a = frame, "fitness"_a = fitness, "evaluations"_a = evaluations, "ms"_a = ms,
                            "support"_a = support, "reproj_px"_a = reproj_px, "status"_a = status,
                            "unsupported"_a = unsupported);
          },
          "the columns of frames.csv, as lists: frame, fitness, evaluations, ms, support (share of markers\n"
          "matched in >= 2 views), reproj_px (NaN when none), status (tracked|uncertain|lost|recovered),\n"
          "unsupported (the limbs without support, '|'-joined)")
      .def_property_readonly("summary", [](const PyTrackResult& r) { return r.report.summary.dump(); },
                             "summary.json as text")
      .def_property_readonly("mean_mm",
                             [](const PyTrackResult& r) { return r.report.eval ? r.report.eval->mean_mm : std::nan(""); },
                             "mu against the take's truth (mm), NaN without truth")
      .def(
          "write_markers_csv",
          [](const PyTrackResult& r, const std::string& path) { WriteMarkerCsv(path, r.report.result.markers); },
          "path"_a, "Writes markers.csv exactly as `swarmcap track` does.");

  m.def(
      "track",
      [](const py::object& take, uint64_t seed, const std::string& init, const std::string& mapping,
         const std::string& smooth, const py::object& frames, const py::kwargs& kw) {
        const TrackerOptions o = TrackerOptionsFromKwargs(seed, init, kw);
        PyTake owned;
        const PyTake* t = nullptr;
        if (py::isinstance<py::str>(take)) {
          owned = PyTake{ReadTake(take.cast<std::string>()), take.cast<std::string>()};
          t = &owned;
        } else {
          t = &take.cast<const PyTake&>();
        }
        const SmootherOptions smoother = TrackSmootherOptions(o, smooth);
        // frames=(A, B): the CLI's --frames A:B (B exclusive; None: the whole take).
        FrameRange range;
        if (!frames.is_none()) {
          const auto ab = frames.cast<std::pair<int, int>>();
          range = ResolveFrameRange(FrameRange{ab.first, ab.second}, t->take.info.num_frames);
        }
        PyTrackResult r;
        {
          py::gil_scoped_release release;
          r.report = TrackLoadedTake(t->take, t->dir, o, mapping, {}, smoother, range);
        }
        return r;
      },
      "take"_a, "seed"_a = 1, "init"_a = "auto", "mapping"_a = "", "smooth"_a = "offline", "frames"_a = py::none(),
      "Tracks a take (a Take or a folder) as `swarmcap track` does: the same seed and options give the\n"
      "CLI's markers.csv exactly. smooth='off'|'lag:N'|'offline' (the CLI's default). frames=(A, B):\n"
      "only frames A..B-1, as --frames A:B (the result keeps the take's frame numbers). Options as the\n"
      "CLI's: algorithm=, likelihood=, config=, threads=, paper=True, point_prior=, recovery_sweeps=,\n"
      "refine=, prediction=. Returns a TrackResult.");

  m.def(
      "eval",
      [](const std::vector<int>& frames, const py::array_t<double>& truth, const py::array_t<double>& estimate,
         double threshold_mm, bool allow_missing) {
        EvalOptions o;
        o.threshold_mm = threshold_mm;
        o.allow_missing = allow_missing;
        const EvalResult r =
            Evaluate(MarkerTrackFromArray(frames, truth), MarkerTrackFromArray(frames, estimate), o);
        return py::module_::import("json").attr("loads")(EvalResultToJson(r).dump());
      },
      "frames"_a, "truth"_a, "estimate"_a, "threshold_mm"_a = 100.0, "allow_missing"_a = false,
      "The paper's metrics (mm) of an estimate against the truth, both frames x markers x 3 arrays\n"
      "(metres) over the same frame numbers: the dict of `swarmcap eval --json`.");
}
