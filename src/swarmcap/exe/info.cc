// swarmcap info [FILE]: what a motion or calibration file is.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "swarmcap/body/body_model.h"
#include "swarmcap/body/builtin_skeleton.h"
#include "swarmcap/body/joint_mapping.h"
#include "swarmcap/body/source_markers.h"
#include "swarmcap/camera/calibration_io.h"
#include "swarmcap/exe/commands.h"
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

nlohmann::ordered_json CalibrationInfo(const std::string& path, const CalibrationReadOptions& options) {
  CalibrationReport report;
  const Rig rig = ReadCalibrationChecked(path, options, &report);
  for (const std::string& w : report.warnings) fmt::print(stderr, "warning: {}: {}\n", report.file, w);
  nlohmann::ordered_json j;
  j["kind"] = "calibration";
  j["file"] = report.file;
  j["format"] = CalibrationFormatName(report.format);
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
             j["file"].get<std::string>(), j["format"].get<std::string>(), j["cameras"].size(),
             j["units"]["source"].get<std::string>(), j["scale_m"].get<double>());
  for (const auto& c : j["cameras"]) {
    fmt::print("  {:<10} {}x{}  f {:.1f},{:.1f} px  c {:.1f},{:.1f}  centre {:.3f} {:.3f} {:.3f} m\n",
               c["name"].get<std::string>(), c["width"].get<int>(), c["height"].get<int>(),
               c["fx"].get<double>(), c["fy"].get<double>(), c["cx"].get<double>(), c["cy"].get<double>(),
               c["center_m"][0].get<double>(), c["center_m"][1].get<double>(), c["center_m"][2].get<double>());
  }
}

void RunInfo(const InfoArgs& a) {
  nlohmann::ordered_json j;
  const bool motion = a.calibration.intri_path.empty() && (a.file.empty() || IsMotionFile(a.file));
  if (motion) {
    MotionClip clip;
    if (a.file.empty()) {
      clip = BuiltinRestClip();
      clip.info.path = "builtin";
    } else {
      if (!std::filesystem::exists(a.file)) throw InputError(a.file, 0, "", "no such file");
      MotionReadOptions ro;
      ro.units = a.units;
      ro.skeleton_path = a.skeleton;
      clip = ReadMotion(a.file, ro);
    }
    j = MotionInfo(clip, a.mapping);
    if (!a.json) PrintMotionText(j);
  } else {
    if (a.calibration.intri_path.empty() && !std::filesystem::exists(a.file)) {
      throw InputError(a.file, 0, "", "no such file or folder");
    }
    j = CalibrationInfo(a.file, a.calibration);
    if (!a.json) PrintCalibrationText(j);
  }
  if (a.json) std::printf("%s\n", j.dump(2).c_str());
}

}  // namespace

void AddInfoCommand(CLI::App& app) {
  auto args = std::make_shared<InfoArgs>();
  CLI::App* cmd = app.add_subcommand(
      "info", "Describe a motion file (.bvh, .amc with --skeleton, .asf) or a calibration "
              "(cameras.json, intri.yml/extri.yml, .toml, .qca.txt); without FILE, the built-in skeleton");
  cmd->add_option("file", args->file, "motion or calibration file");
  cmd->add_option("--skeleton", args->skeleton, "the subject's ASF skeleton (needed for an AMC file)");
  cmd->add_option("--units", args->units, "BVH length unit: m|cm|mm|inch|cmu (default: guessed and reported)");
  cmd->add_option("--mapping", args->mapping, "joint-mapping JSON file (model joint -> source joint)");
  cmd->add_option("--calibration-units", args->calibration.units,
                  "unit of a calibration's camera positions: m|mm (default: the format's, a TOML/YAML "
                  "in mm recognised by its scale)");
  cmd->add_option("--intri", args->calibration.intri_path, "EasyMocap intrinsics YAML (with --extri)");
  cmd->add_option("--extri", args->calibration.extri_path, "EasyMocap extrinsics YAML (with --intri)");
  cmd->add_flag("--json", args->json, "print JSON (keys documented in README)");
  cmd->callback([args] { RunInfo(*args); });
}

}  // namespace swarmcap::exe
