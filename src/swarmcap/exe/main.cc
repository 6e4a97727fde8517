#include <cstdio>
#include <exception>
#include <filesystem>
#include <new>
#include <string>

#include <CLI/CLI.hpp>
#include <glog/logging.h>

#include "swarmcap/exe/commands.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace {
constexpr int kExitOk = 0;
constexpr int kExitOther = 1;
constexpr int kExitUsage = 2;
constexpr int kExitBadInput = 3;
}  // namespace

int main(int argc, char** argv) {
  // Ceres (the smoother, subject calibration) logs through glog: a solver
  // step it retries is not the user's business; errors still show.
  FLAGS_minloglevel = google::GLOG_ERROR;
  FLAGS_logtostderr = true;
  CLI::App app{
      "swarmcap: marker-based human motion capture from calibrated multi-view 2D "
      "marker detections (annealed PSO with search-space partitioning).\n"
      "Units: metres and radians inside; millimetres in reports.\n"
      "Exit codes: 0 ok, 1 other failure, 2 usage error, 3 bad input file, 4 track --strict: some frame\n"
      "was lost (the output is still written), or batch: some row failed."};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("swarmcap 0.1.0"));
  swarmcap::exe::AddInfoCommand(app);
  swarmcap::exe::AddSynthCommand(app);
  swarmcap::exe::AddFitCommand(app);
  swarmcap::exe::AddEvalCommand(app);
  swarmcap::exe::AddTrackCommand(app);
  swarmcap::exe::AddDemoCommand(app);
  swarmcap::exe::AddRenderCommand(app);
  swarmcap::exe::AddExperimentCommand(app);
  swarmcap::exe::AddExportCommand(app);
  swarmcap::exe::AddViewCommand(app);
  swarmcap::exe::AddSubjectCommand(app);
  swarmcap::exe::AddBatchCommand(app);
  swarmcap::exe::AddLiveCommand(app);
  swarmcap::exe::AddLabelCommand(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // CLI11's message echoes the argument as typed: escaped and bounded here.
    std::fprintf(stderr, "%s\nRun with --help for more information.\n",
                 swarmcap::EscapeForTerminal(e.what(), 2000).c_str());
    return kExitUsage;
  } catch (const swarmcap::exe::CommandExit& e) {
    return e.code;
  } catch (const swarmcap::UsageError& e) {
    std::fprintf(stderr, "swarmcap: usage error: %s\n", swarmcap::EscapeForTerminal(e.what(), 2000).c_str());
    return kExitUsage;
  } catch (const swarmcap::InputError& e) {
    std::fprintf(stderr, "swarmcap: bad input: %s\n", e.what());
    return kExitBadInput;
  } catch (const std::filesystem::filesystem_error& e) {
    // Not the library's "filesystem error: ..." text: the path and the reason.
    std::fprintf(stderr, "swarmcap: error: %s: %s\n", swarmcap::EscapeForTerminal(e.path1().string(), 300).c_str(),
                 e.code().message().c_str());
    return kExitOther;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "swarmcap: error: out of memory\n");
    return kExitOther;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "swarmcap: error: %s\n", swarmcap::EscapeForTerminal(swarmcap::JsonErrorText(e), 2000).c_str());
    return kExitOther;
  }
  return kExitOk;
}
