#include "swarmcap/experiment/clips.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <system_error>

#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap {
namespace fs = std::filesystem;

std::string PaperActionName(std::string_view file_action) {
  const std::string a = ToLower(file_action);
  if (a == "run") return "jog";
  if (a == "runjump") return "jump";
  if (a == "stretch-rom") return "stretch";
  for (const char* name : kExperimentActions) {
    if (a == name) return a;
  }
  return "";
}

bool ParseClipName(const std::string& file_name, ClipName* name) {
  const size_t dot = file_name.rfind('.');
  if (dot == std::string::npos || dot == 0) return false;
  const std::string ext = ToLower(std::string_view(file_name).substr(dot + 1));
  if (ext != "bvh" && ext != "amc") return false;
  const std::vector<std::string_view> parts =
      SplitDelimited(std::string_view(file_name).substr(0, dot), '_');
  if (parts.size() != 4) return false;
  for (std::string_view p : parts) {
    if (p.empty()) return false;
  }
  name->source = std::string(parts[0]);
  name->subject = std::string(parts[1]);
  name->action = std::string(parts[2]);
  name->take = std::string(parts[3]);
  name->ext = ext;
  return true;
}

int ClipDiscovery::NumFound() const {
  return static_cast<int>(std::count_if(actions.begin(), actions.end(), [](const ClipChoice& c) { return c.found; }));
}

const ClipChoice* ClipDiscovery::Find(std::string_view action) const {
  for (const ClipChoice& c : actions) {
    if (c.action == action) return &c;
  }
  return nullptr;
}

ClipDiscovery DiscoverClips(const std::string& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) throw InputError(dir, 0, "--mocap", "mocap folder does not exist");
  if (!fs::is_directory(dir, ec)) throw InputError(dir, 0, "--mocap", "is not a folder");
  std::vector<std::string> files;
  std::map<std::string, bool> present;  // lower-cased file names
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    if (!e.is_regular_file(ec)) continue;
    const std::string n = e.path().filename().string();
    files.push_back(n);
    present[ToLower(n)] = true;
  }
  if (ec) throw InputError(dir, 0, "--mocap", "cannot list the folder: " + ec.message());
  std::sort(files.begin(), files.end());

  ClipDiscovery out;
  out.source = dir;
  std::map<std::string, std::vector<std::pair<std::string, std::string>>> usable;  // action -> (file, asf)
  for (const std::string& f : files) {
    const std::string ext = ToLower(fs::path(f).extension().string());
    if (ext != ".bvh" && ext != ".amc") continue;  // skeletons, notes, calibrations
    ClipName name;
    if (!ParseClipName(f, &name)) {
      out.rejected.push_back(f + ": name is not <source>_<subject>_<action>_<take>.<ext>");
      continue;
    }
    const std::string action = PaperActionName(name.action);
    if (action.empty()) {
      out.rejected.push_back(f + ": action '" + name.action + "' is not one of the paper's");
      continue;
    }
    std::string asf;
    if (name.ext == "amc") {
      const std::string want = name.source + "_" + name.subject + ".asf";
      // Exact name first; a different case of the extension is accepted.
      std::string found;
      for (const std::string& g : files) {
        if (ToLower(g) == ToLower(want)) {
          found = g;
          if (g == want) break;
        }
      }
      if (found.empty()) {
        out.rejected.push_back(f + ": AMC without its subject's skeleton " + want);
        continue;
      }
      asf = (fs::path(dir) / found).string();
    }
    usable[action].push_back({f, asf});
  }
  for (const char* action : kExperimentActions) {
    ClipChoice c;
    c.action = action;
    auto it = usable.find(action);
    if (it == usable.end() || it->second.empty()) {
      c.note = "no usable clip in " + dir;
    } else {
      c.found = true;
      c.file = it->second.front().first;
      c.motion = (fs::path(dir) / c.file).string();
      c.skeleton_path = it->second.front().second;
      for (const auto& [file, asf] : it->second) c.candidates.push_back(file);
    }
    out.actions.push_back(std::move(c));
  }
  return out;
}

ClipDiscovery BuiltinClips() {
  ClipDiscovery out;
  out.source = "built-in motions";
  for (const char* action : kExperimentActions) {
    ClipChoice c;
    c.action = action;
    c.found = true;
    c.file = std::string("builtin:") + action;
    c.motion = c.file;
    c.candidates = {c.file};
    out.actions.push_back(std::move(c));
  }
  return out;
}

void SelectActions(const std::vector<std::string>& keep, ClipDiscovery* clips) {
  if (keep.empty()) return;
  for (const std::string& k : keep) {
    if (!clips->Find(k)) {
      std::string known;
      for (const char* a : kExperimentActions) known += std::string(known.empty() ? "" : ", ") + a;
      throw UsageError("unknown action '" + k + "' (known: " + known + ")");
    }
  }
  for (ClipChoice& c : clips->actions) {
    if (std::find(keep.begin(), keep.end(), c.action) != keep.end()) continue;
    if (c.found) {
      c.found = false;
      c.note = "not selected (--actions)";
    }
  }
}

}  // namespace swarmcap
