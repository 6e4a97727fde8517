#include "swarmcap/io/output_folder.h"

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <set>
#include <utility>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap {
namespace fs = std::filesystem;

namespace {

// Paths are echoed whole up to 300 characters (other echoed input: 60).
std::string QuotePath(const std::string& path) { return QuoteInput(path, 300); }

// The absolute, normalised form of a path, symbolic links of its existing
// part resolved, so that two spellings of one place compare equal.
fs::path Canonical(const std::string& p) {
  std::error_code ec;
  fs::path c = fs::weakly_canonical(fs::absolute(fs::path(p), ec), ec);
  if (ec) c = fs::absolute(fs::path(p), ec).lexically_normal();
  if (c.filename().empty()) c = c.parent_path();  // "dir/" -> "dir"
  return c;
}

// Whether `inner` is `outer` or lies inside it (by path components).
bool IsWithin(const fs::path& inner, const fs::path& outer) {
  auto i = inner.begin(), o = outer.begin();
  for (; o != outer.end(); ++o, ++i) {
    if (i == inner.end() || *i != *o) return false;
  }
  return true;
}

// A marker's file name is used only when it is a plain relative path that
// stays inside the folder (a marker is input too: never trust it further).
bool SafeRelativeName(const std::string& name) {
  if (name.empty() || name.size() > 4096) return false;
  const fs::path p(name);
  if (p.is_absolute() || p.has_root_name()) return false;
  for (const fs::path& part : p) {
    if (part == ".." || part == "." || part.empty()) return false;
  }
  return p.filename() != kOutputMarkerFile;
}

void CheckInputs(const std::string& dir, const OutputRule& rule) {
  const fs::path out = Canonical(dir);
  for (const std::string& input : rule.inputs) {
    if (input.empty()) continue;
    const fs::path in = Canonical(input);
    if (IsWithin(out, in) || IsWithin(in, out)) {
      const char* how = out == in ? "is" : IsWithin(out, in) ? "lies inside" : "holds";
      throw UsageError(fmt::format("{} {}: the output folder {} the input {}; choose another {}", rule.flag,
                                   QuotePath(dir), how, QuotePath(input), rule.flag));
    }
  }
}

// The nearest existing ancestor of `p` (p itself when it exists).
fs::path NearestExisting(const fs::path& p) {
  fs::path a = p;
  std::error_code ec;
  while (!a.empty() && !fs::exists(fs::symlink_status(a, ec))) {
    if (a == a.parent_path()) break;
    a = a.parent_path();
  }
  return a;
}

void CheckWritable(const std::string& dir, const OutputRule& rule) {
  const fs::path target = fs::absolute(fs::path(dir)).lexically_normal();
  const fs::path base = NearestExisting(target);
  std::error_code ec;
  if (!fs::is_directory(base, ec)) {
    throw UsageError(fmt::format("{} {}: cannot create the folder: {} is not a folder", rule.flag, QuotePath(dir),
                                 QuotePath(base.string())));
  }
  // access() says yes to root everywhere but on a read-only mount; a probe
  // folder, made and removed at once, answers for every file system.
  const fs::path probe = base / (".swarmcap.probe." + std::to_string(::getpid()));
  const bool made = ::access(base.c_str(), W_OK | X_OK) == 0 && fs::create_directory(probe, ec) && !ec;
  if (made) fs::remove(probe, ec);
  if (!made) {
    throw UsageError(fmt::format("{} {}: cannot write there: {} is not writable", rule.flag, QuotePath(dir),
                                 QuotePath(base.string())));
  }
}

std::string RefusalMessage(const std::string& dir, const OutputRule& rule, const OutputFolderState& s) {
  const std::string whose = s.marker_verb.empty()
                                ? fmt::format("holds files that swarmcap {} did not write (no {})", rule.verb,
                                              kOutputMarkerFile)
                                : fmt::format("was written by swarmcap {}, not {}", s.marker_verb, rule.verb);
  return fmt::format(
      "{} {}: the folder exists and {}; choose another {}, or add --force to write {}'s files into it "
      "(nothing else in it is touched)",
      rule.flag, QuotePath(dir), whose, rule.flag, rule.verb);
}

}  // namespace

OutputFolderState ReadOutputFolderState(const std::string& dir, const OutputRule& rule) {
  OutputFolderState s;
  std::error_code ec;
  const fs::file_status st = fs::status(dir, ec);
  if (!fs::exists(st)) return s;
  s.exists = true;
  if (!fs::is_directory(st)) {
    throw UsageError(fmt::format("{} {}: exists and is not a folder", rule.flag, QuotePath(dir)));
  }
  fs::directory_iterator it(dir, ec);
  if (ec) throw UsageError(fmt::format("{} {}: cannot list the folder: {}", rule.flag, QuotePath(dir), ec.message()));
  s.empty = it == fs::directory_iterator();
  const fs::path marker = fs::path(dir) / kOutputMarkerFile;
  if (!fs::is_regular_file(fs::symlink_status(marker, ec))) return s;
  try {
    const nlohmann::json j = nlohmann::json::parse(ReadFileToString(marker.string()));
    if (!j.is_object() || j.value("format", "") != "swarmcap-output" || !j.contains("verb") ||
        !j["verb"].is_string()) {
      return s;
    }
    s.marker_verb = j["verb"].get<std::string>();
    if (j.contains("files") && j["files"].is_array()) {
      for (const auto& f : j["files"]) {
        if (f.is_string() && SafeRelativeName(f.get<std::string>())) s.files.push_back(f.get<std::string>());
      }
    }
  } catch (const std::exception&) {
    // An unreadable marker marks nothing: the folder counts as not ours.
    s.marker_verb.clear();
    s.files.clear();
  }
  return s;
}

void CheckOutputFolder(const std::string& dir, const OutputRule& rule) {
  SWARMCAP_CHECK(!rule.verb.empty());
  if (dir.empty()) throw UsageError(rule.flag + " needs a folder");
  CheckInputs(dir, rule);
  const OutputFolderState s = ReadOutputFolderState(dir, rule);
  if (s.exists && !s.empty && s.marker_verb != rule.verb && !rule.force) {
    throw UsageError(RefusalMessage(dir, rule, s));
  }
  CheckWritable(dir, rule);
}

OutputFolder::OutputFolder(const std::string& dir, OutputRule rule) : dir_(dir), rule_(std::move(rule)) {
  CheckOutputFolder(dir_, rule_);
  state_ = ReadOutputFolderState(dir_, rule_);
  fs::path target = fs::absolute(fs::path(dir_)).lexically_normal();
  if (target.filename().empty()) target = target.parent_path();
  std::error_code ec;
  fs::path parent = state_.exists ? target : target.parent_path();
  if (!state_.exists) {
    // Create the missing ancestors, remembering them to undo on failure.
    std::vector<fs::path> missing;
    for (fs::path a = parent; !a.empty() && !fs::exists(fs::symlink_status(a, ec)); a = a.parent_path()) {
      missing.push_back(a);
      if (a == a.parent_path()) break;
    }
    for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
      if (!fs::create_directory(*it, ec) || ec) {
        for (const std::string& p : created_parents_) fs::remove(p, ec);
        throw UsageError(fmt::format("{} {}: cannot create the folder {}", rule_.flag, QuotePath(dir_),
                                     QuotePath(it->string())));
      }
      created_parents_.insert(created_parents_.begin(), it->string());
    }
  }
  const std::string stem = state_.exists ? std::string(".swarmcap.staging") : "." + target.filename().string() + ".partial";
  for (int i = 0; i < 1000 && staging_.empty(); ++i) {
    const fs::path p = parent / (stem + "." + std::to_string(::getpid()) + "." + std::to_string(i));
    if (fs::create_directory(p, ec) && !ec) staging_ = p.string();
  }
  if (staging_.empty()) {
    for (const std::string& p : created_parents_) fs::remove(p, ec);
    throw UsageError(fmt::format("{} {}: cannot create a staging folder in {}", rule_.flag, QuotePath(dir_),
                                 QuotePath(parent.string())));
  }
}

OutputFolder::~OutputFolder() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
  for (const std::string& p : created_parents_) fs::remove(p, ec);  // only when empty
}

void OutputFolder::Commit() {
  SWARMCAP_CHECK(!committed_);
  std::error_code ec;
  // Every staged file, relative to the staging folder.
  std::vector<std::string> files;
  for (auto it = fs::recursive_directory_iterator(staging_, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec)) {
    if (it->is_regular_file(ec)) files.push_back(it->path().lexically_relative(staging_).generic_string());
  }
  if (ec) throw InputError(staging_, 0, "", "cannot list the staged output: " + ec.message());
  std::sort(files.begin(), files.end());
  nlohmann::json marker;
  marker["format"] = "swarmcap-output";
  marker["version"] = 1;
  marker["verb"] = rule_.verb;
  marker["swarmcap"] = kSwarmcapVersion;
  marker["files"] = files;
  const std::string marker_text = marker.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
  fs::path dir = fs::absolute(fs::path(dir_)).lexically_normal();
  if (dir.filename().empty()) dir = dir.parent_path();  // "out/" -> "out"

  if (!state_.exists) {
    WriteFileAtomically(Path(kOutputMarkerFile), marker_text);
    fs::rename(staging_, dir, ec);
    if (ec) throw InputError(dir_, 0, "", "cannot move the new folder into place: " + ec.message());
    committed_ = true;
    return;
  }

  // Before anything moves: every target is a file or free, every folder on
  // the way a folder.
  for (const std::string& f : files) {
    const fs::path rel(f);
    fs::path at = dir;
    for (auto part = rel.begin(); part != rel.end(); ++part) {
      at /= *part;
      const bool last = std::next(part) == rel.end();
      const fs::file_status st = fs::symlink_status(at, ec);
      if (!fs::exists(st)) break;
      if (last && fs::is_directory(st)) {
        throw InputError(at.string(), 0, "", "is a folder where swarmcap " + rule_.verb + " writes a file; not replaced");
      }
      if (!last && !fs::is_directory(st)) {
        throw InputError(at.string(), 0, "", "is not a folder but swarmcap " + rule_.verb + " writes files in it");
      }
    }
  }
  for (const std::string& f : files) {
    const fs::path to = dir / f;
    if (to.has_parent_path()) fs::create_directories(to.parent_path(), ec);
    fs::rename(fs::path(staging_) / f, to, ec);
    if (ec) throw InputError(to.string(), 0, "", "cannot move the new file into place: " + ec.message());
  }
  // Files the previous run of this verb wrote and this one did not.
  if (state_.marker_verb == rule_.verb) {
    const std::set<std::string> now(files.begin(), files.end());
    for (const std::string& f : state_.files) {
      if (now.count(f)) continue;
      const fs::path old = dir / f;
      if (fs::is_regular_file(fs::symlink_status(old, ec))) fs::remove(old, ec);
    }
  }
  WriteFileAtomically(Path(kOutputMarkerFile), marker_text);
  fs::rename(Path(kOutputMarkerFile), dir / kOutputMarkerFile, ec);
  if (ec) throw InputError((dir / kOutputMarkerFile).string(), 0, "", "cannot write the marker: " + ec.message());
  committed_ = true;
  fs::remove_all(staging_, ec);
}

void CheckOutputFile(const std::string& path, const std::vector<std::string>& inputs, bool force,
                     const std::function<bool(const std::string& path)>& ours, const std::string& flag) {
  if (path.empty()) throw UsageError(flag + " needs a file name");
  const fs::path out = Canonical(path);
  for (const std::string& input : inputs) {
    if (!input.empty() && Canonical(input) == out) {
      throw UsageError(fmt::format("{} {}: is the input {}; choose another file", flag, QuotePath(path),
                                   QuotePath(input)));
    }
  }
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (fs::exists(st)) {
    if (fs::is_directory(st)) throw UsageError(fmt::format("{} {}: is a folder, not a file", flag, QuotePath(path)));
    if (!fs::is_regular_file(st)) {
      throw UsageError(fmt::format("{} {}: is not a regular file (a device, FIFO or socket)", flag, QuotePath(path)));
    }
    if (!force && !(ours && ours(path))) {
      throw UsageError(fmt::format("{} {}: the file exists and was not written by swarmcap; choose another file, or "
                                   "add --force to replace it",
                                   flag, QuotePath(path)));
    }
  }
  fs::path parent = fs::absolute(fs::path(path)).lexically_normal().parent_path();
  if (!fs::is_directory(parent, ec)) {
    throw UsageError(fmt::format("{} {}: the folder {} does not exist", flag, QuotePath(path),
                                 QuotePath(parent.string())));
  }
  if (::access(parent.c_str(), W_OK | X_OK) != 0) {
    throw UsageError(fmt::format("{} {}: cannot write there ({} is not writable)", flag, QuotePath(path),
                                 QuotePath(parent.string())));
  }
}

}  // namespace swarmcap
