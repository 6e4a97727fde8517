// Choosing one mocap clip per action of the paper (walk, jog, jump, skip,
// wave, stretch) from a folder of clips named like the shared ones:
//
//   <source>_<subject>_<action>_<take>.<ext>     ext: bvh or amc (any case)
//
// e.g. accad_female1_walk_B03.bvh, cmu_s127_stretch-rom_t02.amc. Actions
// are mapped to the paper's names: `run` counts as jog, `runjump` as jump,
// `stretch-rom` as stretch; the paper's six names map to themselves and
// anything else is not used. An AMC needs its subject's skeleton beside it,
// `<source>_<subject>.asf`; without it the clip is rejected. Of the usable
// clips of an action the first in byte-wise sorted file-name order is
// chosen; an action with no usable clip is reported as missing (not an
// error).
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace swarmcap {

// The paper's actions, in the order of its tables (jog, which its tables
// leave out, after walk).
inline constexpr const char* kExperimentActions[] = {"stretch", "wave", "walk", "jog", "jump", "skip"};
inline constexpr int kNumExperimentActions = 6;

// The paper's action name of a file-name action ("run" -> "jog"); "" when
// the name is not one of the paper's actions or their aliases.
std::string PaperActionName(std::string_view file_action);

struct ClipName {
  std::string source, subject, action, take, ext;  // ext lower-case, no dot
};
// Parses `<source>_<subject>_<action>_<take>.<ext>` (exactly four
// '_'-separated fields, none empty, ext bvh or amc); false otherwise.
bool ParseClipName(const std::string& file_name, ClipName* name);

struct ClipChoice {
  std::string action;         // the paper's name
  bool found = false;
  std::string file;           // the clip's file name ("builtin:walk" for a built-in motion)
  std::string motion;         // SynthOptions::motion: a path or builtin:NAME
  std::string skeleton_path;  // the ASF for an AMC, else ""
  std::vector<std::string> candidates;  // every usable clip of the action, sorted
  std::string note;           // why it is missing
};

struct ClipDiscovery {
  std::string source;               // the folder, or "built-in motions"
  std::vector<ClipChoice> actions;  // one per kExperimentActions, in that order
  // Files that look like clips but are not used, each "FILE: reason".
  std::vector<std::string> rejected;
  int NumFound() const;
  const ClipChoice* Find(std::string_view action) const;
};

// Scans `dir` (not recursively). Throws InputError naming the folder when
// it does not exist or is not a folder.
ClipDiscovery DiscoverClips(const std::string& dir);

// The procedural motions of synth (builtin:<action>), one per action.
ClipDiscovery BuiltinClips();

// Keeps only the actions in `keep` (the others become missing, "not
// selected"); an empty list keeps all. Unknown names are a UsageError.
void SelectActions(const std::vector<std::string>& keep, ClipDiscovery* clips);

}  // namespace swarmcap
