// The one rule by which every swarmcap verb writes a folder (docs/FORMATS.md,
// "Output folders"):
//
//  - A verb writes into a folder that does not exist, is empty, or was
//    written by the same verb (its marker file `.swarmcap.json` says so).
//    Anything else is refused before any work (UsageError naming the folder
//    and --force).
//  - With force it also writes into any other folder, but even then it
//    replaces only the files it writes itself, and removes only the files
//    that an earlier run of the same verb wrote (listed in the marker);
//    nothing else in the folder is touched.
//  - An output equal to an input, inside an input folder, or holding an
//    input is refused, force or not.
//  - Nothing half-written: files are staged in a hidden folder and each is
//    moved into place whole once all are written (a new folder is renamed
//    into place at once); a failure before Commit() leaves the folder as it
//    was and removes the staging folder.
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace swarmcap {

inline constexpr const char* kSwarmcapVersion = "0.1.0";
inline constexpr const char* kOutputMarkerFile = ".swarmcap.json";

struct OutputRule {
  OutputRule(std::string verb_name, bool force_flag = false, std::vector<std::string> input_paths = {},
             std::string flag_name = "--out")
      : verb(std::move(verb_name)), force(force_flag), inputs(std::move(input_paths)), flag(std::move(flag_name)) {}

  std::string verb;                 // "synth", "fit", "track", ...: recorded in the marker
  bool force = false;               // --force
  std::vector<std::string> inputs;  // files and folders the verb reads
  std::string flag = "--out";       // how the command line names the output (for messages)
};

// What an existing folder holds, by the rule above.
struct OutputFolderState {
  bool exists = false;
  bool empty = false;
  std::string marker_verb;          // the verb of its marker; empty without one
  std::vector<std::string> files;   // files the marker lists (relative, checked)
};

// Reads `dir`'s state; throws UsageError when `dir` exists but is not a folder.
OutputFolderState ReadOutputFolderState(const std::string& dir, const OutputRule& rule);

// Checks `dir` against the rule without writing anything: the folder rule,
// the inputs, and that the nearest existing ancestor is a writable folder.
// Throws UsageError.
void CheckOutputFolder(const std::string& dir, const OutputRule& rule);

// Stages a verb's output. The constructor checks (CheckOutputFolder) and
// creates the staging folder, so an unwritable output fails before the work.
class OutputFolder {
 public:
  OutputFolder(const std::string& dir, OutputRule rule);
  ~OutputFolder();
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;

  // The staging folder: write every output file under it (subfolders too).
  const std::string& staging() const { return staging_; }
  // staging() + "/" + name.
  std::string Path(const std::string& name) const { return staging_ + "/" + name; }
  const std::string& dir() const { return dir_; }

  // Moves every staged file into `dir`, removes files of the previous run of
  // the same verb that this run did not write, and writes the marker last.
  void Commit();

 private:
  std::string dir_;
  OutputRule rule_;
  OutputFolderState state_;
  std::string staging_;
  std::vector<std::string> created_parents_;  // folders made for a new `dir`, deepest first
  bool committed_ = false;
};

// For a single output file (eval --per-frame, export --out): refuses
// (UsageError) a path equal to an input, an existing non-regular file, and
// an existing file that `ours` does not recognise as written by swarmcap,
// unless force.
void CheckOutputFile(const std::string& path, const std::vector<std::string>& inputs, bool force,
                     const std::function<bool(const std::string& path)>& ours, const std::string& flag);

}  // namespace swarmcap
