#include "swarmcap/io/take.h"

#include <unistd.h>

#include <cmath>
#include <filesystem>

#include "swarmcap/camera/calibration_io.h"
#include "swarmcap/io/bvh.h"
#include "swarmcap/util/error.h"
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
  return j;
}

namespace {

TakeInfo ParseTakeInfo(const std::string& path) {
  const std::string text = ReadFileToString(path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // nlohmann reports a byte offset; turn it into a line number.
    int line = 1;
    for (size_t i = 0; i < e.byte && i < text.size(); ++i) line += text[i] == '\n';
    throw InputError(path, line, "", std::string("invalid JSON: ") + e.what());
  }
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
  if (!frames.is_number_integer() || frames.get<long>() < 0) {
    throw InputError(path, 0, "frames", "expected a non-negative integer");
  }
  info.num_frames = frames.get<int>();
  const auto& views = need("views");
  if (!views.is_array() || views.empty()) throw InputError(path, 0, "views", "expected a non-empty array of camera names");
  for (size_t i = 0; i < views.size(); ++i) {
    if (!views[i].is_string()) throw InputError(path, 0, "views[" + std::to_string(i) + "]", "expected a string");
    info.views.push_back(views[i].get<std::string>());
  }
  if (j.contains("source")) info.source = j["source"];
  if (j.contains("synthesis")) info.synthesis = j["synthesis"];
  return info;
}

}  // namespace

Take ReadTake(const std::string& dir) {
  if (!fs::is_directory(dir)) throw InputError(dir, 0, "", "not a take folder");
  Take take;
  const std::string info_path = dir + "/take.json";
  take.info = ParseTakeInfo(info_path);
  const std::string cam_path = dir + "/cameras.json";
  take.rig = ReadCalibration(cam_path);
  if (take.rig.num_cameras() != static_cast<int>(take.info.views.size())) {
    throw InputError(cam_path, 0, "cameras",
                     "has " + std::to_string(take.rig.num_cameras()) + " cameras but take.json lists " +
                         std::to_string(take.info.views.size()) + " views");
  }
  for (size_t v = 0; v < take.info.views.size(); ++v) {
    if (take.rig.cameras[v].name != take.info.views[v]) {
      throw InputError(cam_path, 0, "cameras[" + std::to_string(v) + "].name",
                       "is '" + take.rig.cameras[v].name + "' but take.json view " + std::to_string(v) +
                           " is '" + take.info.views[v] + "'");
    }
  }
  take.detections = ReadDetectionsCsv(dir + "/detections.csv", take.info.num_frames,
                                      static_cast<int>(take.info.views.size()));
  if (fs::exists(dir + "/truth.csv")) {
    take.truth = ReadMarkerCsv(dir + "/truth.csv", take.info.num_frames);
  }
  take.subject = ReadBvh(dir + "/subject.bvh", MotionReadOptions{"m", "", 120.0});
  return take;
}

std::string MakeStagingFolder(const std::string& dir) {
  fs::path target = fs::absolute(fs::path(dir)).lexically_normal();
  if (target.filename().empty()) target = target.parent_path();
  fs::path parent = target.parent_path();
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) throw InputError(parent.string(), 0, "", "cannot create folder: " + ec.message());
  for (int i = 0; i < 1000; ++i) {
    fs::path staged = parent / ("." + target.filename().string() + ".partial." +
                                std::to_string(::getpid()) + "." + std::to_string(i));
    if (fs::create_directory(staged, ec)) return staged.string();
  }
  throw InputError(parent.string(), 0, "", "cannot create a staging folder");
}

void CommitStagedFolder(const std::string& staged, const std::string& dir, const char* marker_file) {
  std::error_code ec;
  if (fs::exists(dir)) {
    const bool empty = fs::is_directory(dir) && fs::is_empty(dir);
    const bool ours = fs::is_directory(dir) && fs::exists(fs::path(dir) / marker_file);
    if (!empty && !ours) {
      fs::remove_all(staged, ec);
      throw InputError(dir, 0, "", std::string("exists and is not a swarmcap output folder (no ") +
                                       marker_file + "); refusing to replace it");
    }
    fs::path old = fs::path(staged).string() + ".old";
    fs::rename(dir, old, ec);
    if (ec) {
      fs::remove_all(staged, ec);
      throw InputError(dir, 0, "", "cannot move the old folder aside: " + ec.message());
    }
    fs::rename(staged, dir, ec);
    if (ec) {
      fs::rename(old, dir);  // put the old one back
      throw InputError(dir, 0, "", "cannot move the new folder into place: " + ec.message());
    }
    fs::remove_all(old, ec);
    return;
  }
  fs::rename(staged, dir, ec);
  if (ec) {
    fs::remove_all(staged, ec);
    throw InputError(dir, 0, "", "cannot move the new folder into place");
  }
}

void WriteTake(const Take& take, const std::string& dir) {
  SWARMCAP_CHECK(take.rig.num_cameras() == static_cast<int>(take.info.views.size()));
  const std::string staged = MakeStagingFolder(dir);
  try {
    WriteFileAtomically(staged + "/take.json", TakeInfoToJson(take.info).dump(2) + "\n");
    WriteCamerasJson(take.rig, staged + "/cameras.json");
    WriteDetectionsCsv(staged + "/detections.csv", take.detections);
    if (take.truth) WriteMarkerCsv(staged + "/truth.csv", *take.truth);
    if (take.detection_labels) {
      WriteDetectionLabelsCsv(staged + "/detection_labels.csv", take.detections, *take.detection_labels);
    }
    WriteBvh(take.subject, staged + "/subject.bvh");
  } catch (...) {
    std::error_code ec;
    fs::remove_all(staged, ec);
    throw;
  }
  CommitStagedFolder(staged, dir, "take.json");
}

}  // namespace swarmcap
