// swarmcap export: an estimate folder (track/fit output) as TRC, C3D, wide
// CSV or BVH for other tools.
#include <filesystem>
#include <memory>
#include <string>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "swarmcap/exe/commands.h"
#include "swarmcap/io/bvh.h"
#include "swarmcap/io/c3d.h"
#include "swarmcap/io/output_folder.h"
#include "swarmcap/io/marker_export.h"
#include "swarmcap/io/take_files.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/json.h"
#include "swarmcap/util/text.h"

namespace swarmcap::exe {
namespace {

namespace fs = std::filesystem;

struct ExportArgs {
  std::string estimate, format, out, units = "mm", bvh_units = "m";
  double fps = 0.0;
  bool force = false;
};

// The estimate's frame rate: summary.json "fps" (track), else the fps of
// the take named by summary.json "take" (fit), else --fps.
double EstimateFps(const std::string& dir, double fps_flag) {
  if (fps_flag > 0.0) return fps_flag;
  const std::string summary_path = dir + "/summary.json";
  if (!fs::exists(summary_path)) {
    throw InputError(summary_path, 0, "", "no summary.json (not a swarmcap track/fit folder); pass --fps");
  }
  const nlohmann::json s = ReadJsonFile(summary_path);
  if (s.contains("fps")) {
    if (!s["fps"].is_number() || !(s["fps"].get<double>() > 0.0)) {
      throw InputError(summary_path, 0, "fps", "expected a number > 0");
    }
    return s["fps"].get<double>();
  }
  if (s.contains("take") && s["take"].is_string()) {
    const std::string take_json = s["take"].get<std::string>() + "/take.json";
    if (fs::exists(take_json)) {
      const nlohmann::json t = ReadJsonFile(take_json);
      if (t.contains("fps") && t["fps"].is_number() && t["fps"].get<double>() > 0.0) return t["fps"].get<double>();
      throw InputError(take_json, 0, "fps", "expected a number > 0");
    }
  }
  throw InputError(summary_path, 0, "fps", "no frame rate (and the take it names is not found); pass --fps");
}

std::string FormatFromPath(const std::string& path) {
  const std::string ext = ToLower(fs::path(path).extension().string());
  if (ext == ".trc" || ext == ".c3d" || ext == ".csv" || ext == ".bvh") return ext.substr(1);
  return "";
}

// The output rule of a single file (io/output_folder.h CheckOutputFile):
// never an input of the estimate, a folder or a device; an existing --out
// is replaced only when swarmcap wrote it (a C3D with MANUFACTURER:COMPANY
// swarmcap, a TRC whose first line ends in "swarmcap", a CSV with this
// export's header), when it already holds exactly the new contents, or
// with --force.
void CheckOutput(const ExportArgs& a, const std::string& contents, const std::string& csv_header) {
  std::vector<std::string> inputs;
  for (const char* f : {"markers.csv", "poses.csv", "frames.csv", "summary.json", "motion.bvh"}) {
    inputs.push_back(a.estimate + "/" + f);
  }
  const auto ours = [&](const std::string& path) {
    if (a.format == "c3d") return IsSwarmcapC3d(path);
    const std::string old = ReadFileToString(path);
    if (old == contents) return true;
    const std::string first = old.substr(0, old.find('\n'));
    if (a.format == "trc") {
      return StartsWith(first, "PathFileType") && first.size() >= 9 &&
             first.compare(first.size() - 9, 9, "\tswarmcap") == 0;
    }
    return a.format == "csv" && Trim(first) == csv_header;
  };
  CheckOutputFile(a.out, inputs, a.force, ours, "--out");
}

void RunExport(ExportArgs a) {
  if (a.format.empty()) a.format = FormatFromPath(a.out);
  if (a.format.empty()) throw UsageError("give --format trc|c3d|csv|bvh (the --out extension does not say)");
  if (!fs::is_directory(a.estimate)) throw InputError(a.estimate, 0, "", "no such estimate folder");
  std::string contents, csv_header;
  if (a.format == "bvh") {
    const std::string bvh = a.estimate + "/motion.bvh";
    if (!fs::exists(bvh)) {
      throw InputError(bvh, 0, "", "no motion.bvh in the estimate (a `swarmcap fit` folder has none)");
    }
    MotionClip clip = ReadBvh(bvh, MotionReadOptions{"m", "", 120.0});
    clip.info.metres_per_unit = a.bvh_units == "cm" ? 0.01 : 1.0;
    contents = BvhToString(clip);
  } else {
    const double fps = EstimateFps(a.estimate, a.fps);
    const std::string markers_path = a.estimate + "/markers.csv";
    if (!fs::exists(markers_path)) throw InputError(markers_path, 0, "", "no markers.csv in the estimate");
    const MarkerTable table = MarkerTableFromTrack(ReadMarkerCsv(markers_path), fps, markers_path);
    if (a.format == "trc") {
      contents = TrcToString(table, a.units, a.out);
    } else if (a.format == "csv") {
      contents = WideCsvToString(table);
      csv_header = WideCsvHeader(table);
    } else {
      C3dData c = C3dFromMarkerTable(table, a.units);
      c.path = a.out;
      contents = C3dToBytes(c);
    }
  }
  CheckOutput(a, contents, csv_header);
  WriteFileAtomically(a.out, contents);
  fmt::print("wrote {} ({})\n", a.out, a.format);
}

}  // namespace

void AddExportCommand(CLI::App& app) {
  auto a = std::make_shared<ExportArgs>();
  CLI::App* cmd = app.add_subcommand(
      "export", "Write an estimate folder (track/fit output) as TRC (OpenSim, Pose2Sim), labelled C3D, wide CSV or BVH");
  cmd->add_option("--estimate", a->estimate, "estimate folder (markers.csv, summary.json; motion.bvh for bvh)")
      ->required();
  cmd->add_option("--format", a->format, "trc|c3d|csv|bvh (default: from the --out extension)")
      ->check(CLI::IsMember({"trc", "c3d", "csv", "bvh"}));
  cmd->add_option("--out", a->out, "output file")->required();
  cmd->add_option("--units", a->units, "length unit of TRC and C3D: mm (OpenSim's habit) or m")
      ->check(CLI::IsMember({"mm", "m"}))
      ->capture_default_str();
  cmd->add_option("--bvh-units", a->bvh_units, "length unit of the BVH: m or cm")
      ->check(CLI::IsMember({"m", "cm"}))
      ->capture_default_str();
  cmd->add_option("--fps", a->fps, "frame rate (default: the estimate's summary.json, else its take's)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--force", a->force, "replace an existing --out that swarmcap did not write");
  cmd->callback([a] { RunExport(*a); });
}

}  // namespace swarmcap::exe
