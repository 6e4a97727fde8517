// swarmcap info [FILE]: what a motion or calibration file is.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include <fmt/core.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "swarmcap/body/body_model.h"
#include "swarmcap/body/builtin_skeleton.h"
#include "swarmcap/body/joint_mapping.h"
#include "swarmcap/body/source_markers.h"
#include "swarmcap/camera/calibration_io.h"
#include "swarmcap/exe/commands.h"
#include "swarmcap/exe/pipeline.h"
#include "swarmcap/body/marker_set.h"
#include "swarmcap/io/c3d.h"
#include "swarmcap/io/marker_take.h"
#include "swarmcap/io/vsk.h"
#include "swarmcap/io/motion_io.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap::exe {
namespace {

struct InfoArgs {
  std::string file;
  std::string skeleton;
  std::string units;
  std::string mapping;
  std::string markerset;
  CalibrationReadOptions calibration;  // --calibration-units, --intri, --extri
  bool json = false;
};

bool IsMotionFile(const std::string& path) {
  const std::string lower = ToLower(path);
  for (const char* ext : {".bvh", ".amc", ".asf"}) {
    if (lower.size() >= 4 && lower.compare(lower.size() - 4, 4, ext) == 0) return true;
  }
  return false;
}

nlohmann::ordered_json Vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

bool HasExtension(const std::string& path, const char* ext) {
  const std::string lower = ToLower(path);
  const std::string e(ext);
  return lower.size() >= e.size() && lower.compare(lower.size() - e.size(), e.size(), e) == 0;
}

double Pct(size_t part, size_t whole) {
  return whole == 0 ? 0.0 : 100.0 * static_cast<double>(part) / static_cast<double>(whole);
}

nlohmann::ordered_json C3dInfo(const C3dData& c) {
  const std::vector<C3dPointKind> kinds = ClassifyPoints(c);
  nlohmann::ordered_json labels = nlohmann::ordered_json::array(), names = nlohmann::ordered_json::array();
  std::vector<std::string> prefixes;
  size_t missing = 0, marker_samples = 0, marker_missing = 0;
  int counts[4] = {0, 0, 0, 0};
  for (int p = 0; p < c.num_points; ++p) {
    const auto k = kinds[static_cast<size_t>(p)];
    ++counts[static_cast<int>(k)];
    const std::string& l = c.labels[static_cast<size_t>(p)];
    const std::string prefix = SubjectPrefix(l);
    if (!prefix.empty() && std::find(prefixes.begin(), prefixes.end(), prefix) == prefixes.end()) {
      prefixes.push_back(prefix);
    }
    if (k != C3dPointKind::kMarker) continue;
    labels.push_back(l);
    names.push_back(StripSubjectPrefix(l));
  }
  for (int f = 0; f < c.num_frames; ++f) {
    for (int p = 0; p < c.num_points; ++p) {
      const bool m = c.Missing(f, p);
      missing += m;
      if (kinds[static_cast<size_t>(p)] == C3dPointKind::kMarker) {
        ++marker_samples;
        marker_missing += m;
      }
    }
  }
  nlohmann::ordered_json j;
  j["kind"] = "markers";
  j["file"] = c.path;
  j["format"] = "c3d";
  j["processor"] = C3dProcessorName(c.processor);
  j["sample"] = C3dSampleTypeName(c.sample_type);
  j["point_scale"] = c.point_scale;
  j["frames"] = c.num_frames;
  j["first_frame"] = c.first_frame;
  j["last_frame"] = c.last_frame();
  j["rate_hz"] = c.rate_hz;
  j["duration_s"] = c.num_frames / c.rate_hz;
  j["units"] = c.units;
  j["points"] = c.num_points;
  j["markers"] = counts[static_cast<int>(C3dPointKind::kMarker)];
  j["unlabelled_points"] = counts[static_cast<int>(C3dPointKind::kUnlabelled)];
  j["model_output_points"] = counts[static_cast<int>(C3dPointKind::kModelOutput)];
  j["segment_axis_points"] = counts[static_cast<int>(C3dPointKind::kSegmentAxis)];
  j["labels"] = labels;
  j["marker_names"] = names;
  j["subjects"] = prefixes;
  j["subject_names"] = c.subjects;
  j["missing_pct"] = Pct(missing, static_cast<size_t>(c.num_frames) * static_cast<size_t>(c.num_points));
  j["markers_missing_pct"] = Pct(marker_missing, marker_samples);
  j["analog_channels"] = c.analog_channels;
  j["analog_rate_hz"] = c.analog_rate_hz;
  nlohmann::ordered_json events = nlohmann::ordered_json::array();
  for (const C3dEvent& e : c.events) {
    events.push_back({{"label", e.label},
                      {"context", e.context},
                      {"description", e.description},
                      {"time_s", e.time_s},
                      {"frame", static_cast<long>(std::lround(e.time_s * c.rate_hz)) + 1}});
  }
  j["events"] = events;
  return j;
}

nlohmann::ordered_json MarkerSetEntriesJson(const MarkerSet& set) {
  nlohmann::ordered_json markers = nlohmann::ordered_json::array();
  for (const auto& m : set.markers) {
    nlohmann::ordered_json e = {{"label", m.label}, {"segment", m.segment}};
    if (!m.source_segment.empty()) e["source_segment"] = m.source_segment;
    e["offset_m"] = Vec(m.offset_m);
    markers.push_back(e);
  }
  return markers;
}

// Which of the recording's markers the set has, which it lacks, and which
// of the set's markers the recording lacks (reported, never fatal).
nlohmann::ordered_json MarkerSetMatch(const nlohmann::ordered_json& c3d, const MarkerSet& set) {
  nlohmann::ordered_json in = nlohmann::ordered_json::array(), out = nlohmann::ordered_json::array(),
                         absent = nlohmann::ordered_json::array();
  std::vector<std::string> names;
  for (const auto& n : c3d["marker_names"]) names.push_back(n.get<std::string>());
  for (const auto& n : names) (set.Find(n) >= 0 ? in : out).push_back(n);
  for (const auto& m : set.markers) {
    if (std::find(names.begin(), names.end(), m.label) == names.end()) absent.push_back(m.label);
  }
  return {{"name", set.name}, {"source", set.source}, {"in_set", in}, {"not_in_set", out}, {"set_markers_absent", absent}};
}

nlohmann::ordered_json VskInfo(const std::string& path) {
  const VskTemplate vsk = ReadVsk(path);
  nlohmann::ordered_json j;
  j["kind"] = "marker-set";
  j["file"] = path;
  j["format"] = "vsk";
  j["name"] = vsk.markers.name;
  j["parameters"] = vsk.num_parameters;
  j["segments"] = vsk.segments;
  j["markers"] = MarkerSetEntriesJson(vsk.markers);
  return j;
}

void PrintMarkerSetText(const nlohmann::ordered_json& j) {
  fmt::print("{}: marker set '{}' ({}), {} markers\n", j["file"].get<std::string>(), j["name"].get<std::string>(),
             j["format"].get<std::string>(), j["markers"].size());
  for (const auto& m : j["markers"]) {
    fmt::print("  {:<8} {:<11} {:<14} {:8.4f} {:8.4f} {:8.4f} m\n", m["label"].get<std::string>(),
               m["segment"].get<std::string>().empty() ? "-" : m["segment"].get<std::string>(),
               m.contains("source_segment") ? m["source_segment"].get<std::string>() : "",
               m["offset_m"][0].get<double>(), m["offset_m"][1].get<double>(), m["offset_m"][2].get<double>());
  }
}

void PrintC3dText(const nlohmann::ordered_json& j) {
  fmt::print("{}: markers (c3d, {} {}), {} frames {}..{} at {:g} Hz ({:.2f} s), units {}\n",
             j["file"].get<std::string>(), j["processor"].get<std::string>(), j["sample"].get<std::string>(),
             j["frames"].get<int>(), j["first_frame"].get<int>(), j["last_frame"].get<int>(),
             j["rate_hz"].get<double>(), j["duration_s"].get<double>(), j["units"].get<std::string>());
  fmt::print("  points {}: {} labelled markers, {} unlabelled, {} model outputs, {} segment axes\n",
             j["points"].get<int>(), j["markers"].get<int>(), j["unlabelled_points"].get<int>(),
             j["model_output_points"].get<int>(), j["segment_axis_points"].get<int>());
  fmt::print("  missing {:.2f} % of all samples, {:.2f} % of the markers' samples\n", j["missing_pct"].get<double>(),
             j["markers_missing_pct"].get<double>());
  std::string subjects;
  for (const auto& s : j["subjects"]) subjects += " " + s.get<std::string>();
  fmt::print("  subject prefixes:{}\n", subjects.empty() ? " (none)" : subjects);
  std::string names;
  for (const auto& s : j["marker_names"]) names += " " + s.get<std::string>();
  fmt::print("  markers:{}\n", names);
  fmt::print("  analog: {} channels at {:g} Hz (skipped)\n", j["analog_channels"].get<int>(),
             j["analog_rate_hz"].get<double>());
  if (j.contains("markerset")) {
    const auto& m = j["markerset"];
    auto list = [](const nlohmann::ordered_json& a) {
      std::string out;
      for (const auto& s : a) out += " " + s.get<std::string>();
      return out.empty() ? std::string(" (none)") : out;
    };
    fmt::print("  marker set {}: {} of the markers in it; not in it:{}; the set's markers not recorded:{}\n",
               m["name"].get<std::string>(), m["in_set"].size(), list(m["not_in_set"]), list(m["set_markers_absent"]));
  }
  fmt::print("  events: {}\n", j["events"].size());
  for (const auto& e : j["events"]) {
    fmt::print("    {:<16} {:<8} {:.4f} s (frame {})\n", e["label"].get<std::string>(), e["context"].get<std::string>(),
               e["time_s"].get<double>(), e["frame"].get<long>());
  }
}

nlohmann::ordered_json MotionInfo(const MotionClip& clip, const std::string& mapping_path) {
  nlohmann::ordered_json j;
  j["kind"] = "motion";
  j["file"] = clip.info.path;
  j["format"] = clip.info.format;
  j["family"] = clip.info.family;
  j["units"] = {{"metres_per_unit", clip.info.metres_per_unit}, {"source", clip.info.units_source}};
  j["frames"] = clip.motion.num_frames();
  j["fps"] = clip.motion.NominalFps();
  j["frame_time_s"] = clip.motion.frame_time_s;
  j["duration_s"] = clip.motion.num_frames() * clip.motion.frame_time_s;
  j["first_frame_is_tpose"] = clip.info.first_frame_is_tpose;
  j["height_m"] = clip.skeleton.RestHeight();
  nlohmann::ordered_json joints = nlohmann::ordered_json::array();
  for (const auto& jt : clip.skeleton.joints) {
    nlohmann::ordered_json channels = nlohmann::ordered_json::array();
    for (Channel c : jt.channels) channels.push_back(ChannelName(c));
    joints.push_back({{"name", jt.name},
                      {"parent", jt.parent < 0 ? nlohmann::ordered_json(nullptr)
                                               : nlohmann::ordered_json(clip.skeleton.joints[jt.parent].name)},
                      {"channels", channels}});
  }
  j["joints"] = joints;
  nlohmann::ordered_json body;
  try {
    const JointMapping mapping = MapSkeleton(clip.skeleton, mapping_path);
    const BodyModel model = BuildBodyModel(clip, mapping);
    body["maps"] = true;
    body["method"] = mapping.method;
    body["lock_rule"] = LockRuleName(model.lock_rule());
    nlohmann::ordered_json mj;
    for (const auto& [key, joint] : mapping.source) mj[key] = joint;
    body["joints"] = mj;
    // q0..q44 by name and unit: poses.csv's header (track, fit).
    nlohmann::ordered_json params = nlohmann::ordered_json::array();
    for (int p = 0; p < kNumBodyParams; ++p) {
      params.push_back({{"index", p},
                        {"name", model.param_names()[p]},
                        {"joint", std::string(ModelJointName(model.param_joint(p)))},
                        {"unit", p < 3 ? "m" : "rad"}});
    }
    body["parameters"] = params;
    if (clip.motion.num_frames() > 0) {
      const SourceMarkerSet markers = SourceMarkerSet::Make(clip.skeleton, mapping);
      const Eigen::Matrix3Xd m = markers.Compute(clip.skeleton, clip.motion.values.row(0).transpose());
      nlohmann::ordered_json mk;
      for (int i = 0; i < kNumMarkers; ++i) mk[std::string(MarkerName(i))] = Vec(m.col(i));
      body["markers_frame0"] = mk;
    }
  } catch (const InputError& e) {
    body["maps"] = false;
    body["error"] = e.message();
  }
  j["body_model"] = body;
  return j;
}

void PrintMotionText(const nlohmann::ordered_json& j) {
  fmt::print("{}: motion ({}, family {})\n", j["file"].get<std::string>(), j["format"].get<std::string>(),
             j["family"].get<std::string>());
  fmt::print("  frames {}  fps {:.3f}  duration {:.3f} s{}\n", j["frames"].get<int>(), j["fps"].get<double>(),
             j["duration_s"].get<double>(),
             j["first_frame_is_tpose"].get<bool>() ? "  (frame 0 is a T-pose)" : "");
  fmt::print("  units: {:.6g} m per unit ({})\n", j["units"]["metres_per_unit"].get<double>(),
             j["units"]["source"].get<std::string>());
  fmt::print("  rest height {:.3f} m, {} joints:\n", j["height_m"].get<double>(), j["joints"].size());
  for (const auto& jt : j["joints"]) {
    std::string ch;
    for (const auto& c : jt["channels"]) ch += " " + c.get<std::string>();
    fmt::print("    {:<18} parent {:<18}{}\n", jt["name"].get<std::string>(),
               jt["parent"].is_null() ? "-" : jt["parent"].get<std::string>(), ch);
  }
  const auto& b = j["body_model"];
  if (b["maps"].get<bool>()) {
    fmt::print("  body model: maps ({}), locked joints at {}\n", b["method"].get<std::string>(),
               b["lock_rule"].get<std::string>());
    fmt::print("  pose parameters q0..q{} (poses.csv's header; root_t* in m, the rest in rad):\n",
               b["parameters"].size() - 1);
    std::string line;
    for (const auto& p : b["parameters"]) {
      const std::string cell = fmt::format("q{}={}", p["index"].get<int>(), p["name"].get<std::string>());
      if (line.size() + cell.size() + 1 > 74) {
        fmt::print("    {}\n", line);
        line.clear();
      }
      line += (line.empty() ? "" : " ") + cell;
    }
    if (!line.empty()) fmt::print("    {}\n", line);
    if (b.contains("markers_frame0")) {
      fmt::print("  markers at frame 0 (metres):\n");
      for (auto it = b["markers_frame0"].begin(); it != b["markers_frame0"].end(); ++it) {
        const auto& v = it.value();
        fmt::print("    {:<11} {:8.4f} {:8.4f} {:8.4f}\n", it.key(), v[0].get<double>(), v[1].get<double>(),
                   v[2].get<double>());
      }
    }
  } else {
    fmt::print("  body model: does NOT map: {}\n", b["error"].get<std::string>());
  }
}

// `format` of info --json, as README lists it: one short id per reader.
const char* CalibrationFormatId(CalibrationFormat format) {
  switch (format) {
    case CalibrationFormat::kSwarmcapJson: return "swarmcap-cameras";
    case CalibrationFormat::kEasyMocapYaml: return "opencv-yaml";
    case CalibrationFormat::kPose2SimToml: return "toml";
    case CalibrationFormat::kQualisysQca: return "qca";
  }
  return "?";
}

nlohmann::ordered_json CalibrationInfo(const std::string& path, const CalibrationReadOptions& options) {
  CalibrationReport report;
  const Rig rig = ReadCalibrationChecked(path, options, &report);
  for (const std::string& w : report.warnings) fmt::print(stderr, "warning: {}: {}\n", report.file, w);
  nlohmann::ordered_json j;
  j["kind"] = "calibration";
  j["file"] = report.file;
  j["format"] = CalibrationFormatId(report.format);
  j["format_description"] = CalibrationFormatName(report.format);
  j["units"] = {{"metres_per_unit", report.metres_per_unit}, {"source", report.units_source}};
  j["scale_m"] = report.scale_m;
  j["volume_center_m"] = report.has_volume ? Vec(report.volume_center_m) : nlohmann::ordered_json();
  j["warnings"] = report.warnings;
  nlohmann::ordered_json cams = nlohmann::ordered_json::array();
  for (const Camera& c : rig.cameras) {
    cams.push_back({{"name", c.name},
                    {"width", c.width},
                    {"height", c.height},
                    {"fx", c.K(0, 0)},
                    {"fy", c.K(1, 1)},
                    {"cx", c.K(0, 2)},
                    {"cy", c.K(1, 2)},
                    {"dist", {c.dist[0], c.dist[1], c.dist[2], c.dist[3], c.dist[4]}},
                    {"center_m", Vec(c.Center())}});
  }
  j["cameras"] = cams;
  return j;
}

void PrintCalibrationText(const nlohmann::ordered_json& j) {
  fmt::print("{}: calibration ({}), {} cameras, units {}, cameras {:.2f} m from the volume\n",
             j["file"].get<std::string>(), j["format_description"].get<std::string>(), j["cameras"].size(),
             j["units"]["source"].get<std::string>(), j["scale_m"].get<double>());
  for (const auto& c : j["cameras"]) {
    fmt::print("  {:<10} {}x{}  f {:.1f},{:.1f} px  c {:.1f},{:.1f}  centre {:.3f} {:.3f} {:.3f} m\n",
               c["name"].get<std::string>(), c["width"].get<int>(), c["height"].get<int>(),
               c["fx"].get<double>(), c["fy"].get<double>(), c["cx"].get<double>(), c["cy"].get<double>(),
               c["center_m"][0].get<double>(), c["center_m"][1].get<double>(), c["center_m"][2].get<double>());
  }
}

// A take folder (holding take.json): what it holds. A take of recorded
// markers is read whole (its markers, detections and points counted).
nlohmann::ordered_json TakeFolderInfo(const std::string& dir) {
  TakeInfo info;
  Rig rig;
  ReadTakeInfoAndRig(dir, &info, &rig);
  nlohmann::ordered_json j;
  j["kind"] = "take";
  j["file"] = dir;
  j["frames"] = info.num_frames;
  j["fps"] = info.fps;
  j["views"] = info.views;
  if (!IsRecordedMarkerTake(info)) {
    j["markers"] = {{"model", "virtual19"}, {"count", kNumMarkers}};
    j["tracking"] = "swarmcap track --take " + dir;
    return j;
  }
  const MarkerTake t = ReadMarkerTake(dir);
  std::vector<long> per_view(rig.num_cameras(), 0);
  for (int f = 0; f < t.detections.num_frames(); ++f) {
    for (int v = 0; v < rig.num_cameras(); ++v) per_view[v] += t.detections.At(f, v).cols();
  }
  long truth_samples = 0;
  for (const Eigen::Matrix3Xd& p : t.truth.positions) {
    for (Eigen::Index m = 0; m < p.cols(); ++m) truth_samples += p.col(m).allFinite();
  }
  const nlohmann::json& mk = info.markers;
  j["markers"] = {{"model", kRecordedMarkerModel},
                  {"count", t.truth.names.size()},
                  {"labels", t.truth.names},
                  {"marker_set", mk.value("marker_set", std::string())},
                  {"unlabelled_points", mk.value("unlabelled_points", 0)},
                  {"gap_pct", mk.value("gap_pct", 0.0)}};
  j["truth_samples"] = truth_samples;
  j["detections"] = t.detections.TotalCount();
  j["detections_per_view"] = per_view;
  j["points"] = t.points.TotalCount();
  j["source"] = info.source.value("c3d", std::string());
  j["placement"] = info.placement;
  j["cameras_not_seeing_subject"] =
      info.synthesis.contains("cameras_not_seeing_subject") ? info.synthesis["cameras_not_seeing_subject"]
                                                             : nlohmann::json::array();
  j["tracking"] = "needs a subject calibrated from the recording (swarmcap subject); track of the 19-marker model "
                  "refuses it";
  return j;
}

void PrintTakeText(const nlohmann::ordered_json& j) {
  fmt::print("{}: take, {} frames at {:g} fps, {} views ({})\n", j["file"].get<std::string>(), j["frames"].get<int>(),
             j["fps"].get<double>(), j["views"].size(), fmt::join(j["views"].get<std::vector<std::string>>(), ","));
  const auto& m = j["markers"];
  if (m["model"] != kRecordedMarkerModel) {
    fmt::print("  markers: the 19 virtual markers of the body model\n");
    return;
  }
  fmt::print("  markers: {} recorded (marker set {}), {:.2f} % gaps, {} unlabelled points; from {}\n",
             m["count"].get<size_t>(), m["marker_set"].get<std::string>(), m["gap_pct"].get<double>(),
             m["unlabelled_points"].get<int>(), j["source"].get<std::string>());
  fmt::print("  detections {} (per view {}), points {}, truth samples {}\n", j["detections"].get<long>(),
             fmt::join(j["detections_per_view"].get<std::vector<long>>(), ","), j["points"].get<long>(),
             j["truth_samples"].get<long>());
  fmt::print("  cameras not seeing the subject: {}\n", j["cameras_not_seeing_subject"].size());
  fmt::print("  tracking: {}\n", j["tracking"].get<std::string>());
}

void RunInfo(const InfoArgs& a) {
  nlohmann::ordered_json j;
  const bool motion = a.calibration.intri_path.empty() && (a.file.empty() || IsMotionFile(a.file));
  if (!a.markerset.empty() && !a.file.empty() && !HasExtension(a.file, ".c3d")) {
    throw UsageError("--markerset goes with a .c3d file (or with no file: it prints the set)");
  }
  if (a.file.empty() && !a.markerset.empty()) {
    const MarkerSet set = LoadMarkerSetArg(a.markerset);
    if (a.json) {
      std::printf("%s", MarkerSetToJson(set).c_str());
      return;
    }
    j = {{"file", set.source}, {"name", set.name}, {"format", "swarmcap-markerset"},
         {"markers", MarkerSetEntriesJson(set)}};
    PrintMarkerSetText(j);
    return;
  }
  std::error_code take_ec;
  if (!a.file.empty() && std::filesystem::is_directory(a.file, take_ec) &&
      std::filesystem::exists(a.file + "/take.json", take_ec)) {
    j = TakeFolderInfo(a.file);
    if (!a.json) PrintTakeText(j);
  } else if (!a.file.empty() && HasExtension(a.file, ".c3d")) {
    if (!std::filesystem::exists(a.file)) throw InputError(a.file, 0, "", "no such file");
    j = C3dInfo(ReadC3d(a.file));
    if (!a.markerset.empty()) j["markerset"] = MarkerSetMatch(j, LoadMarkerSetArg(a.markerset));
    if (!a.json) PrintC3dText(j);
  } else if (!a.file.empty() && HasExtension(a.file, ".vsk")) {
    if (!std::filesystem::exists(a.file)) throw InputError(a.file, 0, "", "no such file");
    j = VskInfo(a.file);
    if (!a.json) PrintMarkerSetText(j);
  } else if (motion) {
    MotionClip clip;
    if (a.file.empty()) {
      clip = BuiltinRestClip();
      clip.info.path = "builtin";
    } else {
      std::error_code ec;
      if (!std::filesystem::exists(a.file, ec)) throw InputError(a.file, 0, "", "no such file");
      MotionReadOptions ro;
      ro.units = a.units;
      ro.skeleton_path = a.skeleton;
      clip = ReadMotion(a.file, ro);
    }
    j = MotionInfo(clip, a.mapping);
    if (!a.json) PrintMotionText(j);
  } else {
    std::error_code ec;
    if (a.calibration.intri_path.empty() && !std::filesystem::exists(a.file, ec)) {
      throw InputError(a.file, 0, "", "no such file or folder");
    }
    j = CalibrationInfo(a.file, a.calibration);
    if (!a.json) PrintCalibrationText(j);
  }
  if (a.json) std::printf("%s\n", j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
}

}  // namespace

void AddInfoCommand(CLI::App& app) {
  auto args = std::make_shared<InfoArgs>();
  CLI::App* cmd = app.add_subcommand(
      "info", "Describe a motion file (.bvh, .amc with --skeleton, .asf), a marker recording (.c3d), a Vicon subject "
              "template (.vsk) or a calibration "
              "(cameras.json, intri.yml/extri.yml, .toml, .qca.txt); without FILE, the built-in skeleton");
  cmd->add_option("file", args->file, "motion, marker (.c3d) or calibration file");
  cmd->add_option("--skeleton", args->skeleton, "the subject's ASF skeleton (needed for an AMC file)");
  cmd->add_option("--units", args->units, "BVH length unit: m|cm|mm|inch|cmu (default: guessed and reported)");
  cmd->add_option("--mapping", args->mapping, "joint-mapping JSON file (model joint -> source joint)");
  cmd->add_option("--markerset", args->markerset,
                  "with a .c3d: which of its markers a marker set has (virtual19, plug-in-gait, cmu41, squat53, "
                  "a marker-set .json or a .vsk); without FILE: print the set");
  cmd->add_option("--calibration-units", args->calibration.units,
                  "unit of a calibration's camera positions: m|mm (default: the format's, a TOML/YAML "
                  "in mm recognised by its scale)");
  cmd->add_option("--intri", args->calibration.intri_path, "EasyMocap intrinsics YAML (with --extri)");
  cmd->add_option("--extri", args->calibration.extri_path, "EasyMocap extrinsics YAML (with --intri)");
  cmd->add_flag("--json", args->json, "print JSON (keys documented in README)");
  cmd->callback([args] { RunInfo(*args); });
}

}  // namespace swarmcap::exe
