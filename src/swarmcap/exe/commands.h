// The command-line tool: one Add<Verb>Command() per sub-command. Each
// registers its options on the CLI11 app and a callback that does the work.
// Only this layer parses arguments; main() maps exceptions to exit codes:
//   0 ok, 1 other failure, 2 usage error, 3 bad input file, 4 track --strict
//   and some frame was lost (the output is written), or a batch row failed.
#pragma once

#include <CLI/CLI.hpp>

namespace swarmcap::exe {

// Thrown by a command whose work is done but which must exit with `code`
// (track --strict: 4); main() returns it without a message.
struct CommandExit {
  int code = 0;
};
inline constexpr int kExitLost = 4;

void AddInfoCommand(CLI::App& app);
void AddSynthCommand(CLI::App& app);
void AddFitCommand(CLI::App& app);
void AddEvalCommand(CLI::App& app);
void AddTrackCommand(CLI::App& app);
void AddDemoCommand(CLI::App& app);
void AddRenderCommand(CLI::App& app);  // always registered; works only with OpenCV
void AddExperimentCommand(CLI::App& app);
void AddExportCommand(CLI::App& app);
void AddViewCommand(CLI::App& app);  // always registered; works only with the viewer (three.js)
void AddSubjectCommand(CLI::App& app);
void AddBatchCommand(CLI::App& app);  // track over a manifest: local pool, GNU parallel, Slurm
void AddLiveCommand(CLI::App& app);   // detections in as they arrive, poses out as they are solved
void AddLabelCommand(CLI::App& app);   // label 3-D points (a C3D, points.csv) with a calibrated subject

}  // namespace swarmcap::exe
