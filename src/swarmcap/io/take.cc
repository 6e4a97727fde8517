#include "swarmcap/io/take.h"

#include <unistd.h>

#include <cmath>
#include <algorithm>
#include <filesystem>

#include <fmt/core.h>

#include "swarmcap/camera/calibration_io.h"
#include "swarmcap/io/bvh.h"
#include "swarmcap/io/take_stream.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/json.h"
#include "swarmcap/util/text.h"

namespace swarmcap {
namespace fs = std::filesystem;

nlohmann::json TakeInfoToJson(const TakeInfo& info) {
  nlohmann::json j;
  j["format"] = kTakeFormat;
  j["version"] = kTakeVersion;
  j["units"] = "metres";
  j["fps"] = info.fps;
  j["frames"] = info.num_frames;
  j["views"] = info.views;
  j["source"] = info.source;
  if (!info.synthesis.empty()) j["synthesis"] = info.synthesis;
  if (!info.markers.empty()) j["markers"] = info.markers;
  if (!info.placement.empty()) j["placement"] = info.placement;
  return j;
}

namespace {

TakeInfo ParseTakeInfo(const std::string& path) {
  const std::string text = ReadFileToString(path);
  const nlohmann::json j = ParseJson(text, path);
  auto need = [&](const char* key) -> const nlohmann::json& {
    if (!j.is_object() || !j.contains(key)) throw InputError(path, 0, key, "missing key");
    return j.at(key);
  };
  if (!need("format").is_string() || need("format").get<std::string>() != kTakeFormat) {
    throw InputError(path, 0, "format", std::string("expected \"") + kTakeFormat + "\"");
  }
  if (!need("version").is_number_integer() || need("version").get<int>() != kTakeVersion) {
    throw InputError(path, 0, "version", "unsupported version (expected " + std::to_string(kTakeVersion) + ")");
  }
  if (!need("units").is_string() || need("units").get<std::string>() != "metres") {
    throw InputError(path, 0, "units", "expected \"metres\"");
  }
  TakeInfo info;
  const auto& fps = need("fps");
  if (!fps.is_number() || !(fps.get<double>() > 0.0) || !std::isfinite(fps.get<double>())) {
    throw InputError(path, 0, "fps", "expected a positive number");
  }
  info.fps = fps.get<double>();
  const auto& frames = need("frames");
  if (!frames.is_number_integer() || frames.get<long long>() < 0) {
    throw InputError(path, 0, "frames", "expected a non-negative integer");
  }
  if (frames.get<long long>() > kMaxTakeFrames) {
    throw InputError(path, 0, "frames",
                     "is " + frames.dump() + ", more than the limit of " + std::to_string(kMaxTakeFrames) + " frames");
  }
  info.num_frames = frames.get<int>();
  const auto& views = need("views");
  if (!views.is_array() || views.empty()) throw InputError(path, 0, "views", "expected a non-empty array of camera names");
  if (views.size() > static_cast<size_t>(kMaxTakeViews)) {
    throw InputError(path, 0, "views", "lists " + std::to_string(views.size()) + " views, more than the limit of " +
                                           std::to_string(kMaxTakeViews));
  }
  if (static_cast<long>(info.num_frames) * static_cast<long>(views.size()) > kMaxTakeFrameViews) {
    throw InputError(path, 0, "frames",
                     std::to_string(info.num_frames) + " frames x " + std::to_string(views.size()) +
                         " views is more than the limit of " + std::to_string(kMaxTakeFrameViews) + " (frame, view) pairs");
  }
  for (size_t i = 0; i < views.size(); ++i) {
    if (!views[i].is_string()) throw InputError(path, 0, "views[" + std::to_string(i) + "]", "expected a string");
    info.views.push_back(views[i].get<std::string>());
  }
  if (j.contains("source")) info.source = j["source"];
  if (j.contains("synthesis")) info.synthesis = j["synthesis"];
  if (j.contains("markers")) {
    const nlohmann::json& m = j["markers"];
    if (!m.is_object() || (m.contains("model") && !m["model"].is_string())) {
      throw InputError(path, 0, "markers", "expected an object with a string \"model\"");
    }
    info.markers = m;
  }
  if (j.contains("placement")) info.placement = j["placement"];
  return info;
}

}  // namespace

namespace {

std::string JoinInts(const std::vector<int>& v) {
  std::string out;
  for (size_t i = 0; i < v.size() && i < 20; ++i) out += (i ? "," : "") + std::to_string(v[i]);
  if (v.size() > 20) out += ",...";
  return out;
}

// What FindTakeWarnings needs of the per-frame files, from the whole take in
// memory or from the streaming scans (io/take_stream.h).
struct TakeCounts {
  int frames = 0, views = 0;
  std::vector<long> per_view;         // detections per view
  int frames_without_detections = 0;
  int truth_frames = -1;              // -1: no truth.csv
  std::vector<const Eigen::Matrix3Xd*> truth_sample;  // truth frames i = 0, step, 2 step, ... (step below)
};

// The truth frames the camera check samples: every step-th of n.
int TruthSampleStep(int n) { return std::max(1, n / 50); }

// The warnings of a take that reads without error (io/take.h TakeWarnings).
TakeWarnings FindTakeWarnings(const TakeCounts& c, const Rig& rig, const std::string& dir,
                              const DetectionsCsvStats& st) {
  TakeWarnings w;
  const std::string det = dir + "/detections.csv";
  w.duplicate_detections = st.duplicate_rows;
  w.out_of_order_detections = st.out_of_order_rows;
  if (st.duplicate_rows > 0) {
    w.lines.push_back(fmt::format("{}:{}: {} detection row(s) repeat an earlier (frame, view, u, v) exactly", det,
                                  st.first_duplicate_line, st.duplicate_rows));
  }
  if (st.out_of_order_rows > 0) {
    w.lines.push_back(fmt::format("{}:{}: {} row(s) go back to an earlier frame (rows out of frame order)", det,
                                  st.first_out_of_order_line, st.out_of_order_rows));
  }
  const int frames = c.frames, views = c.views;
  if (st.rows == 0 && frames > 0) {
    w.no_detections = true;
    w.lines.push_back(fmt::format("{}: holds only its header: no detection in any of the {} frames", det, frames));
  } else if (frames > 0) {
    w.frames_without_detections = c.frames_without_detections;
    for (int v = 0; v < views; ++v) {
      if (c.per_view[v] == 0) w.empty_views.push_back(v);
    }
    if (!w.empty_views.empty()) {
      w.lines.push_back(fmt::format("{}: view(s) {} have no detection in any frame", det, JoinInts(w.empty_views)));
    }
    if (w.frames_without_detections > 0) {
      w.lines.push_back(fmt::format("{}: {} of {} frames have no detection in any view", det,
                                    w.frames_without_detections, frames));
    }
  }
  // A truth.csv for only some frames is valid (the evaluation covers those);
  // say so, since take.json's count may also be wrong.
  if (c.truth_frames >= 0 && c.truth_frames < frames) {
    w.frames_without_truth = frames - c.truth_frames;
    w.lines.push_back(fmt::format("{}/truth.csv: holds {} of the {} frames of take.json; the evaluation covers "
                                  "only those",
                                  dir, c.truth_frames, frames));
  }
  // A camera that none of the truth markers projects into (sampled frames)
  // cannot help: it faces away, or sits inside or far from the volume.
  if (c.truth_frames > 0) {
    for (int v = 0; v < rig.num_cameras(); ++v) {
      const Camera& cam = rig.cameras[v];
      bool sees = false;
      for (size_t i = 0; i < c.truth_sample.size() && !sees; ++i) {
        const Eigen::Matrix3Xd& p = *c.truth_sample[i];
        for (Eigen::Index m = 0; m < p.cols() && !sees; ++m) {
          if (!p.col(m).allFinite()) continue;
          Eigen::Vector2d px;
          sees = cam.Project(p.col(m), &px) && px.x() >= 0 && px.y() >= 0 && px.x() < cam.width &&
                 px.y() < cam.height;
        }
      }
      if (!sees) w.views_missing_truth.push_back(v);
    }
    if (!w.views_missing_truth.empty()) {
      w.lines.push_back(fmt::format("{}/cameras.json: view(s) {}: no truth marker projects into the image (camera "
                                    "facing away from the subject?)",
                                    dir, JoinInts(w.views_missing_truth)));
    }
  }
  return w;
}

// The counts of a take in memory.
TakeCounts CountTake(const Take& take) {
  TakeCounts c;
  c.frames = take.detections.num_frames();
  c.views = take.detections.num_views();
  c.per_view.assign(c.views, 0);
  for (int f = 0; f < c.frames; ++f) {
    long in_frame = 0;
    for (int v = 0; v < c.views; ++v) {
      c.per_view[v] += take.detections.At(f, v).cols();
      in_frame += take.detections.At(f, v).cols();
    }
    if (in_frame == 0) ++c.frames_without_detections;
  }
  if (take.truth) {
    c.truth_frames = take.truth->size();
    const int step = TruthSampleStep(c.truth_frames);
    for (int i = 0; i < c.truth_frames; i += step) c.truth_sample.push_back(&take.truth->positions[i]);
  }
  return c;
}

// take.json and cameras.json of a take of the 19 virtual markers.
void ReadVirtualTakeInfoAndRig(const std::string& dir, Take* take) {
  ReadTakeInfoAndRig(dir, &take->info, &take->rig);
  const nlohmann::json& m = take->info.markers;
  if (m.is_object() && m.value("model", std::string()) == "recorded") {
    const size_t count = m.contains("labels") && m["labels"].is_array() ? m["labels"].size() : 0;
    throw UsageError(fmt::format(
        "{} is a take of {} recorded markers (marker set {}), not of the 19 virtual markers of the body model: "
        "tracking or fitting it needs a subject calibrated from the recording (swarmcap subject); "
        "`swarmcap info {}` describes it",
        dir, count, m.contains("marker_set") ? m["marker_set"].dump() : std::string("unknown"), dir));
  }
}

bool HasTruthFile(const std::string& dir) {
  std::error_code ec;
  return fs::exists(fs::symlink_status(dir + "/truth.csv", ec));
}

}  // namespace

void ReadTakeInfoAndRig(const std::string& dir, TakeInfo* info, Rig* rig) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    throw InputError(dir, 0, "", fs::exists(dir, ec) ? "is a file, not a take folder" : "no such take folder");
  }
  const std::string info_path = dir + "/take.json";
  *info = ParseTakeInfo(info_path);
  const std::string cam_path = dir + "/cameras.json";
  *rig = ReadCalibration(cam_path);
  if (rig->num_cameras() != static_cast<int>(info->views.size())) {
    throw InputError(cam_path, 0, "cameras",
                     "has " + std::to_string(rig->num_cameras()) + " cameras but take.json lists " +
                         std::to_string(info->views.size()) + " views");
  }
  for (size_t v = 0; v < info->views.size(); ++v) {
    if (rig->cameras[v].name != info->views[v]) {
      throw InputError(cam_path, 0, "cameras[" + std::to_string(v) + "].name",
                       "is '" + rig->cameras[v].name + "' but take.json view " + std::to_string(v) + " is '" +
                           info->views[v] + "'");
    }
  }
}

Take ReadTake(const std::string& dir) {
  Take take;
  ReadVirtualTakeInfoAndRig(dir, &take);
  DetectionsCsvStats stats;
  take.detections = ReadDetectionsCsv(dir + "/detections.csv", take.info.num_frames,
                                      static_cast<int>(take.info.views.size()), &stats);
  if (HasTruthFile(dir)) take.truth = ReadMarkerCsv(dir + "/truth.csv", take.info.num_frames);
  take.subject = ReadBvh(dir + "/subject.bvh", MotionReadOptions{"m", "", 120.0});
  take.warnings = FindTakeWarnings(CountTake(take), take.rig, dir, stats);
  return take;
}

std::optional<TakeHeader> ReadTakeHeader(const std::string& dir) {
  TakeHeader h;
  Take& take = h.take;
  ReadVirtualTakeInfoAndRig(dir, &take);
  const int frames = take.info.num_frames, views = static_cast<int>(take.info.views.size());
  const DetectionsScan det = ScanDetectionsCsv(dir + "/detections.csv", frames, views);
  if (!det.sorted) return std::nullopt;
  TakeCounts c;
  c.frames = frames;
  c.views = views;
  c.per_view = det.per_view;
  c.frames_without_detections = det.frames_without_detections;
  std::vector<Eigen::Matrix3Xd> sample;
  if (HasTruthFile(dir)) {
    const std::string truth_path = dir + "/truth.csv";
    const MarkerScan ms = ScanMarkerCsv(truth_path, frames);
    if (!ms.sorted) return std::nullopt;
    h.truth_frames = ms.frames;
    c.truth_frames = ms.frames;
    // Frame 0 for --init truth, and the frames the camera check samples.
    MarkerFrameReader reader(truth_path, frames);
    const int step = TruthSampleStep(ms.frames);
    int frame = 0;
    Eigen::Matrix3Xd p;
    for (int i = 0; reader.Next(&frame, &p); ++i) {
      if (frame == 0) {
        take.truth = MarkerTrack();
        take.truth->frames.push_back(0);
        take.truth->positions.push_back(p);
      }
      if (i % step == 0) sample.push_back(p);
    }
    for (const Eigen::Matrix3Xd& x : sample) c.truth_sample.push_back(&x);
    if (!take.truth) take.truth = MarkerTrack();  // a truth.csv without frame 0
  }
  take.subject = ReadBvh(dir + "/subject.bvh", MotionReadOptions{"m", "", 120.0});
  take.warnings = FindTakeWarnings(c, take.rig, dir, det.stats);
  return h;
}

void WriteTakeFiles(const Take& take, const OutputFolder& out) {
  SWARMCAP_CHECK(take.rig.num_cameras() == static_cast<int>(take.info.views.size()));
  WriteFileAtomically(out.Path("take.json"),
                      TakeInfoToJson(take.info).dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
  WriteCamerasJson(take.rig, out.Path("cameras.json"));
  WriteDetectionsCsv(out.Path("detections.csv"), take.detections);
  if (take.truth) WriteMarkerCsv(out.Path("truth.csv"), *take.truth);
  if (take.detection_labels) {
    WriteDetectionLabelsCsv(out.Path("detection_labels.csv"), take.detections, *take.detection_labels);
  }
  WriteBvh(take.subject, out.Path("subject.bvh"));
}

void WriteTake(const Take& take, const std::string& dir, const OutputRule& rule) {
  OutputFolder out(dir, rule);
  WriteTakeFiles(take, out);
  out.Commit();
}

nlohmann::json TakeWarnings::ToJson() const {
  return {{"duplicate_detections", duplicate_detections},
          {"out_of_order_detections", out_of_order_detections},
          {"no_detections", no_detections},
          {"empty_views", empty_views},
          {"frames_without_detections", frames_without_detections},
          {"views_missing_truth", views_missing_truth},
          {"frames_without_truth", frames_without_truth},
          {"count", lines.size()}};
}

}  // namespace swarmcap
