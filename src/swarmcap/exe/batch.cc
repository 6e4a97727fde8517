// swarmcap batch: `swarmcap track` on every row of a manifest, as child
// processes of this binary, with three engines: a local process pool, GNU
// parallel (and its --sshlogin), or a Slurm job array. Resumes (a row whose
// output folder holds a complete track output is skipped) and writes
// DIR/summary.csv (docs/FORMATS.md, "Batch runs").
//
// Each row runs as `swarmcap batch --manifest M --out DIR --row I` under
// parallel and Slurm (one task per row): that run starts `swarmcap track`,
// waits for it and writes DIR/rows/I.json, which the driver collects. No
// shell is involved in running a row: the manifest's args are split into
// words here (quotes, no expansion) and passed as argv.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <fmt/core.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "swarmcap/exe/commands.h"
#include "swarmcap/exe/pipeline.h"
#include "swarmcap/io/output_folder.h"
#include "swarmcap/util/error.h"
#include "swarmcap/util/json.h"
#include "swarmcap/util/text.h"

extern char** environ;

namespace swarmcap::exe {
namespace {
namespace fs = std::filesystem;

constexpr int kMaxBatchJobs = 256;
constexpr int kMaxManifestRows = 100000;

struct ManifestRow {
  int index = 0;  // 1-based data row (what --row and the Slurm task id say)
  int line = 0;   // line of the manifest
  std::string take, out, args_text;  // as written
  std::string take_path, out_path;   // resolved against the manifest's folder
  std::vector<std::string> args;     // args_text split into words
};

// One CSV line into fields: commas separate, a field in double quotes may
// hold commas and "" for a quote (RFC 4180, one line per record).
std::vector<std::string> SplitCsvLine(const std::string& text, const std::string& path, int line) {
  std::vector<std::string> fields(1);
  bool quoted = false, was_quoted = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        fields.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        fields.back() += c;
      }
    } else if (c == '"' && Trim(fields.back()).empty() && !was_quoted) {
      fields.back().clear();
      quoted = was_quoted = true;
    } else if (c == ',') {
      fields.emplace_back();
      was_quoted = false;
    } else if (was_quoted && c != ' ' && c != '\t') {
      throw InputError(path, line, fmt::format("column {}", fields.size()), "text after a closing quote");
    } else if (!was_quoted) {
      fields.back() += c;
    }
  }
  if (quoted) throw InputError(path, line, fmt::format("column {}", fields.size()), "a quote is never closed");
  for (std::string& f : fields) f = std::string(Trim(f));
  return fields;
}

// The manifest's args as words: whitespace separates; '...' is literal,
// "..." literal but for \" and \\, a backslash outside quotes escapes the
// next character. Nothing is expanded ($, `, *, ~ are plain characters):
// the words go to the child as argv, never through a shell.
std::vector<std::string> SplitArgs(const std::string& text, const std::string& path, int line) {
  std::vector<std::string> words;
  std::string word;
  bool in_word = false;
  char quote = 0;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (static_cast<unsigned char>(c) < 0x20 && c != '\t') {
      throw InputError(path, line, "args", "a control character in the track options");
    }
    if (quote == '\'') {
      if (c == '\'') quote = 0; else word += c;
    } else if (quote == '"') {
      if (c == '\\' && i + 1 < text.size() && (text[i + 1] == '"' || text[i + 1] == '\\')) {
        word += text[++i];
      } else if (c == '"') {
        quote = 0;
      } else {
        word += c;
      }
    } else if (c == ' ' || c == '\t') {
      if (in_word) words.push_back(word);
      word.clear();
      in_word = false;
    } else {
      in_word = true;
      if (c == '\'' || c == '"') {
        quote = c;
      } else if (c == '\\' && i + 1 < text.size()) {
        word += text[++i];
      } else {
        word += c;
      }
    }
  }
  if (quote) throw InputError(path, line, "args", fmt::format("a {} quote is never closed", quote));
  if (in_word) words.push_back(word);
  // The batch sets these itself.
  for (const std::string& w : words) {
    for (const char* own : {"--take", "--out", "--help", "-h"}) {
      if (w == own || StartsWith(w, std::string(own) + "=")) {
        throw InputError(path, line, "args",
                         fmt::format("{} is the batch's own (the columns take and out give the folders)", own));
      }
    }
  }
  return words;
}

std::string Resolve(const fs::path& base, const std::string& p) {
  const fs::path path(p);
  return fs::absolute(path.is_absolute() ? path : base / path).lexically_normal().string();
}

std::vector<ManifestRow> ReadManifest(const std::string& path) {
  const std::string text = ReadFileToString(path);
  std::vector<std::string> lines = SplitLines(text);
  if (!lines.empty() && StartsWith(lines[0], "\xEF\xBB\xBF")) lines[0] = lines[0].substr(3);
  if (lines.empty() || Trim(lines[0]).empty()) {
    throw InputError(path, 1, "header", "expected a header with the columns take,out (and optionally args)");
  }
  const std::vector<std::string> header = SplitCsvLine(lines[0], path, 1);
  std::map<std::string, int> column;
  for (size_t i = 0; i < header.size(); ++i) {
    const std::string& h = header[i];
    if (h != "take" && h != "out" && h != "args") {
      throw InputError(path, 1, h.empty() ? fmt::format("column {}", i + 1) : h,
                       fmt::format("unknown column {}: a manifest has take, out and optionally args",
                                   QuoteInput(h)));
    }
    if (!column.emplace(h, static_cast<int>(i)).second) {
      throw InputError(path, 1, h, "column given twice");
    }
  }
  for (const char* need : {"take", "out"}) {
    if (!column.count(need)) throw InputError(path, 1, need, fmt::format("the header has no column {}", need));
  }
  const fs::path base = fs::absolute(fs::path(path)).parent_path();
  std::vector<ManifestRow> rows;
  std::map<std::string, int> out_line;
  for (size_t i = 1; i < lines.size(); ++i) {
    const int line = static_cast<int>(i) + 1;
    if (Trim(lines[i]).empty()) continue;
    const std::vector<std::string> f = SplitCsvLine(lines[i], path, line);
    if (f.size() != header.size()) {
      throw InputError(path, line, f.size() < header.size() ? header[f.size()] : "row",
                       fmt::format("expected {} fields ({}), got {}", header.size(), fmt::format("{}", fmt::join(header, ",")), f.size()));
    }
    ManifestRow r;
    r.index = static_cast<int>(rows.size()) + 1;
    r.line = line;
    r.take = f[column["take"]];
    r.out = f[column["out"]];
    if (r.take.empty()) throw InputError(path, line, "take", "empty: a take folder is needed");
    if (r.out.empty()) throw InputError(path, line, "out", "empty: an output folder is needed");
    if (column.count("args")) {
      r.args_text = f[column["args"]];
      r.args = SplitArgs(r.args_text, path, line);
    }
    r.take_path = Resolve(base, r.take);
    r.out_path = Resolve(base, r.out);
    auto [it, fresh] = out_line.emplace(r.out_path, line);
    if (!fresh) {
      throw InputError(path, line, "out", fmt::format("output folder {} is also the output of line {}",
                                                      QuoteInput(r.out), it->second));
    }
    rows.push_back(std::move(r));
    if (static_cast<int>(rows.size()) > kMaxManifestRows) {
      throw InputError(path, line, "row", fmt::format("more than {} rows", kMaxManifestRows));
    }
  }
  if (rows.empty()) throw InputError(path, 2, "take", "the manifest has no row");
  return rows;
}

// What one row gave: summary.csv's row, and DIR/rows/I.json.
struct RowResult {
  int index = 0;
  std::string status = "failed";  // ok | skipped | failed
  std::optional<int> exit_code;
  std::string message;
  std::optional<int> frames, lost_frames;
  std::optional<double> mu_mm, ms_per_frame;

  nlohmann::json ToJson() const {
    nlohmann::json j = {{"row", index}, {"status", status}, {"message", message}};
    j["exit_code"] = exit_code ? nlohmann::json(*exit_code) : nlohmann::json();
    j["frames"] = frames ? nlohmann::json(*frames) : nlohmann::json();
    j["lost_frames"] = lost_frames ? nlohmann::json(*lost_frames) : nlohmann::json();
    j["mu_mm"] = mu_mm ? nlohmann::json(*mu_mm) : nlohmann::json();
    j["ms_per_frame"] = ms_per_frame ? nlohmann::json(*ms_per_frame) : nlohmann::json();
    return j;
  }
  static RowResult FromJson(const nlohmann::json& j) {
    RowResult r;
    r.index = j.at("row").get<int>();
    r.status = j.at("status").get<std::string>();
    r.message = j.at("message").get<std::string>();
    if (!j.at("exit_code").is_null()) r.exit_code = j["exit_code"].get<int>();
    if (!j.at("frames").is_null()) r.frames = j["frames"].get<int>();
    if (!j.at("lost_frames").is_null()) r.lost_frames = j["lost_frames"].get<int>();
    if (!j.at("mu_mm").is_null()) r.mu_mm = j["mu_mm"].get<double>();
    if (!j.at("ms_per_frame").is_null()) r.ms_per_frame = j["ms_per_frame"].get<double>();
    return r;
  }
};

// A complete track output: written by `track` (its marker, written last
// by the output rule) with a summary.json.
std::optional<nlohmann::json> CompleteTrackOutput(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_regular_file(dir + "/summary.json", ec) || !fs::is_regular_file(dir + "/" + kOutputMarkerFile, ec)) {
    return std::nullopt;
  }
  try {
    const OutputFolderState state = ReadOutputFolderState(dir, OutputRule{"track"});
    if (state.marker_verb != "track") return std::nullopt;
    nlohmann::json s = ReadJsonFile(dir + "/summary.json");
    if (!s.is_object() || !s.contains("frames")) return std::nullopt;
    return s;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

void FillFromSummary(const nlohmann::json& s, RowResult* r) {
  try {
    r->frames = s.at("frames").get<int>();
    r->lost_frames = s.at("quality").at("counts").at("lost").get<int>();
    if (s.contains("ms_per_frame")) r->ms_per_frame = s["ms_per_frame"].at("mean").get<double>();
    if (s.contains("eval") && s["eval"].is_object() && s["eval"]["mean_mm"].is_number()) {
      r->mu_mm = s["eval"]["mean_mm"].get<double>();
    }
  } catch (const std::exception&) {
    // An older or foreign summary: the numbers stay empty.
  }
}

std::string SelfExe() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot find this program's own path (/proc/self/exe)");
  return p.string();
}

std::string RowLog(const std::string& dir, int index) { return fmt::format("{}/logs/{}.log", dir, index); }
std::string RowRecord(const std::string& dir, int index) { return fmt::format("{}/rows/{}.json", dir, index); }

// Starts argv[0] (searched in PATH when search) with stdin from /dev/null
// and stdout + stderr into `log` (truncated; /dev/null when empty).
pid_t Spawn(const std::vector<std::string>& argv, const std::string& log, bool search = false) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.empty() ? "/dev/null" : log.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = -1;
  const int rc = search ? posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ)
                        : posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw std::runtime_error(fmt::format("cannot start {}: {}", argv[0], std::strerror(rc)));
  return pid;
}

// The exit code of a child (128 + signal when killed).
int ExitCodeOf(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return 1;
}

int WaitFor(pid_t pid) {
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return 1;
  }
  return ExitCodeOf(status);
}

// Runs argv (searched in PATH), returns its exit code and its stdout.
int RunCapture(const std::vector<std::string>& argv, std::string* out) {
  int fds[2];
  if (pipe(fds) != 0) throw std::runtime_error("pipe failed");
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, fds[1], STDERR_FILENO);
  posix_spawn_file_actions_addclose(&actions, fds[0]);
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(fds[1]);
  if (rc != 0) {
    close(fds[0]);
    throw std::runtime_error(fmt::format("cannot start {}: {}", argv[0], std::strerror(rc)));
  }
  out->clear();
  char buf[4096];
  ssize_t n;
  while ((n = read(fds[0], buf, sizeof buf)) > 0 || (n < 0 && errno == EINTR)) {
    if (n > 0) out->append(buf, static_cast<size_t>(n));
  }
  close(fds[0]);
  return WaitFor(pid);
}

// On PATH?
bool HaveProgram(const std::string& name) {
  const char* path = std::getenv("PATH");
  if (!path) return false;
  for (std::string_view dir : SplitDelimited(path, ':')) {
    if (dir.empty()) continue;
    const std::string p = std::string(dir) + "/" + name;
    if (::access(p.c_str(), X_OK) == 0) return true;
  }
  return false;
}

// The error of a row's log: its last "swarmcap: ..." line that is not a
// warning, else (an option CLI11 refused) its first line that is not
// progress or a warning.
std::string ErrorFromLog(const std::string& log) {
  std::string found, first;
  try {
    for (const std::string& l : SplitLines(ReadFileToString(log))) {
      if (StartsWith(l, "swarmcap: warning") || Trim(l).empty() || StartsWith(l, "track ")) continue;
      if (StartsWith(l, "swarmcap: ")) found = l.substr(10);
      if (first.empty() && !StartsWith(l, "swarmcap: ")) first = l;
    }
  } catch (const std::exception&) {
  }
  return found.empty() ? first : found;
}

std::vector<std::string> TrackArgv(const std::string& self, const ManifestRow& row, bool rerun) {
  std::vector<std::string> argv = {self, "track", "--take", row.take_path, "--out", row.out_path};
  argv.insert(argv.end(), row.args.begin(), row.args.end());
  if (rerun) argv.push_back("--force");
  return argv;
}

// The result of a finished track child.
RowResult FinishRow(const ManifestRow& row, int exit_code, const std::string& log) {
  RowResult r;
  r.index = row.index;
  r.exit_code = exit_code;
  const std::optional<nlohmann::json> summary = CompleteTrackOutput(row.out_path);
  if (summary) FillFromSummary(*summary, &r);
  if (exit_code == 0 && summary) {
    r.status = "ok";
  } else {
    r.status = "failed";
    std::string why = ErrorFromLog(log);
    if (exit_code == kExitLost) why = "some frame was lost (track --strict exited with 4)";
    if (why.empty() && exit_code > 128) why = fmt::format("killed by signal {}", exit_code - 128);
    if (why.empty() && exit_code == 0) why = "track wrote no complete output";
    if (why.empty()) why = fmt::format("track exited with {}", exit_code);
    r.message = why;
  }
  return r;
}

RowResult SkippedRow(const ManifestRow& row, const nlohmann::json& summary) {
  RowResult r;
  r.index = row.index;
  r.status = "skipped";
  r.message = "complete output found (resumed)";
  FillFromSummary(summary, &r);
  return r;
}

std::string CsvCell(const std::string& text) {
  std::string t;
  for (char c : text) t += (static_cast<unsigned char>(c) < 0x20) ? ' ' : c;
  if (t.size() > 500) t = t.substr(0, 500) + "...";
  if (t.find_first_of(",\"") == std::string::npos && Trim(t) == t) return t;
  std::string q = "\"";
  for (char c : t) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string SummaryCsv(const std::vector<ManifestRow>& rows, const std::vector<RowResult>& results) {
  std::string s = "take,out,status,frames,lost_frames,mu_mm,ms_per_frame,exit_code,message\n";
  for (size_t i = 0; i < rows.size(); ++i) {
    const RowResult& r = results[i];
    s += fmt::format("{},{},{},{},{},{},{},{},{}\n", CsvCell(rows[i].take), CsvCell(rows[i].out), r.status,
                     r.frames ? std::to_string(*r.frames) : "", r.lost_frames ? std::to_string(*r.lost_frames) : "",
                     r.mu_mm ? fmt::format("{:.3f}", *r.mu_mm) : "",
                     r.ms_per_frame ? fmt::format("{:.3f}", *r.ms_per_frame) : "",
                     r.exit_code ? std::to_string(*r.exit_code) : "", CsvCell(r.message));
  }
  return s;
}

void PrintRow(const ManifestRow& row, const RowResult& r, int done, int total) {
  std::string what = r.status;
  if (r.frames) what += fmt::format(", {} frames", *r.frames);
  if (r.lost_frames && *r.lost_frames > 0) what += fmt::format(", {} lost", *r.lost_frames);
  if (r.mu_mm) what += fmt::format(", mu {:.2f} mm", *r.mu_mm);
  if (r.status == "failed") what += ": " + r.message;
  fmt::print("[{}/{}] {}: {}\n", done, total, EscapeForTerminal(row.take, 200), EscapeForTerminal(what, 400));
  std::fflush(stdout);
}

// --engine local: at most `jobs` track children at once.
std::vector<RowResult> RunLocal(const std::string& self, const std::vector<const ManifestRow*>& todo,
                                const std::string& dir, int jobs, bool rerun, bool quiet) {
  std::vector<RowResult> results;
  std::map<pid_t, const ManifestRow*> running;
  size_t next = 0;
  while (next < todo.size() || !running.empty()) {
    while (next < todo.size() && static_cast<int>(running.size()) < jobs) {
      const ManifestRow* row = todo[next++];
      running[Spawn(TrackArgv(self, *row, rerun), RowLog(dir, row->index))] = row;
    }
    int status = 0;
    const pid_t pid = waitpid(-1, &status, 0);
    if (pid < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error("waitpid failed while running the batch");
    }
    auto it = running.find(pid);
    if (it == running.end()) continue;
    const ManifestRow& row = *it->second;
    running.erase(it);
    results.push_back(FinishRow(row, ExitCodeOf(status), RowLog(dir, row.index)));
    WriteFileAtomically(RowRecord(dir, row.index), results.back().ToJson().dump(1) + "\n");
    if (!quiet) PrintRow(row, results.back(), static_cast<int>(results.size()), static_cast<int>(todo.size()));
  }
  return results;
}

std::string JoinIndices(const std::vector<const ManifestRow*>& todo, const char* sep) {
  std::string s;
  for (const ManifestRow* r : todo) s += (s.empty() ? "" : sep) + std::to_string(r->index);
  return s;
}

std::vector<std::string> SplitOptionWords(const std::string& text, const std::string& flag) {
  try {
    std::vector<std::string> words = SplitArgs(text, flag, 0);
    return words;
  } catch (const InputError& e) {
    throw UsageError(flag + ": " + e.message());
  }
}

std::string ShellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// The per-row invocation (`batch --row I`) the external engines run.
std::vector<std::string> RowArgv(const std::string& self, const std::string& manifest, const std::string& dir,
                                 bool rerun) {
  std::vector<std::string> argv = {self, "batch", "--manifest", manifest, "--out", dir};
  if (rerun) argv.push_back("--rerun");
  return argv;
}

// --engine parallel: GNU parallel runs `swarmcap batch --row {}` for every
// row (-q: it quotes every word of the command itself).
void RunParallel(const std::string& self, const std::vector<const ManifestRow*>& todo, const std::string& manifest,
                 const std::string& dir, int jobs, bool rerun, const std::string& parallel_args) {
  if (!HaveProgram("parallel")) {
    throw UsageError("--engine parallel needs GNU parallel on PATH (Debian package parallel; scripts/setup.sh "
                     "installs it)");
  }
  std::vector<std::string> argv = {"parallel", "--will-cite", "--halt", "never"};
  if (jobs > 0) {
    argv.push_back("--jobs");
    argv.push_back(std::to_string(jobs));
  }
  for (const std::string& w : SplitOptionWords(parallel_args, "--parallel-args")) argv.push_back(w);
  argv.push_back("-q");
  for (const std::string& w : RowArgv(self, manifest, dir, rerun)) argv.push_back(w);
  argv.push_back("--row");
  argv.push_back("{}");
  argv.push_back(":::");
  for (const ManifestRow* r : todo) argv.push_back(std::to_string(r->index));
  const int code = WaitFor(Spawn(argv, dir + "/logs/parallel.log", true));
  if (code != 0) {
    // parallel's exit code counts the failed jobs; a --row run fails only
    // when it could not write its record, which the collection reports.
    std::fprintf(stderr, "swarmcap: warning: GNU parallel exited with %d (%s/logs/parallel.log)\n", code,
                 dir.c_str());
  }
}

// --engine slurm: DIR/batch.sbatch, one array task per row, submitted with
// sbatch; then squeue is polled until no task of the job is left.
void RunSlurm(const std::string& self, const std::vector<const ManifestRow*>& todo, const std::string& manifest,
              const std::string& dir, int jobs, bool rerun, const std::string& slurm_args, double poll_s,
              bool quiet) {
  for (const char* p : {"sbatch", "squeue"}) {
    if (!HaveProgram(p)) {
      throw UsageError(fmt::format("--engine slurm needs Slurm's {} on PATH (Debian slurm-wlm and munge; "
                                   "scripts/slurm_local.sh start runs a one-node Slurm on this machine)",
                                   p));
    }
  }
  std::string script =
      "#!/bin/sh\n"
      "# Written by swarmcap batch --engine slurm: one array task per manifest row\n"
      "# (the task id is the row); each task tracks its row and writes rows/ID.json.\n"
      "exec";
  std::vector<std::string> row_argv = RowArgv(self, manifest, dir, rerun);
  for (const std::string& w : row_argv) script += " " + ShellQuote(w);
  script += " --row \"$SLURM_ARRAY_TASK_ID\"\n";
  const std::string script_path = dir + "/batch.sbatch";
  WriteFileAtomically(script_path, script);
  fs::permissions(script_path, fs::perms::owner_exec, fs::perm_options::add);
  std::string array = JoinIndices(todo, ",");
  if (jobs > 0) array += "%" + std::to_string(jobs);
  std::vector<std::string> argv = {"sbatch", "--parsable", "--job-name=swarmcap-batch", "--array=" + array,
                                   "--output=" + dir + "/logs/slurm_%a.out", "--chdir=" + dir};
  for (const std::string& w : SplitOptionWords(slurm_args, "--slurm-args")) argv.push_back(w);
  argv.push_back(script_path);
  std::string out;
  const int code = RunCapture(argv, &out);
  const std::string job(Trim(out.substr(0, out.find(';'))));
  if (code != 0 || job.empty() || job.find_first_not_of("0123456789") != std::string::npos) {
    throw std::runtime_error(fmt::format("sbatch failed (exit {}): {}", code, EscapeForTerminal(Trim(out), 500)));
  }
  if (!quiet) {
    fmt::print("submitted Slurm job {} ({} array tasks): {}\n", job, todo.size(), script_path);
    std::fflush(stdout);
  }
  // Wait: until squeue lists no task of the job (or no longer knows it).
  int misses = 0;
  while (true) {
    std::this_thread::sleep_for(std::chrono::duration<double>(poll_s));
    const int q = RunCapture({"squeue", "--noheader", "--jobs=" + job, "--format=%i %T"}, &out);
    if (q == 0 && Trim(out).empty()) break;
    if (q != 0) {
      if (out.find("Invalid job id") != std::string::npos) break;  // finished and purged
      if (++misses >= 5) {
        throw std::runtime_error(fmt::format("squeue failed 5 times (exit {}): {}", q,
                                             EscapeForTerminal(Trim(out), 500)));
      }
    } else {
      misses = 0;
    }
  }
}

// The row records (DIR/rows/I.json) written by the external engines.
RowResult CollectRow(const ManifestRow& row, const std::string& dir, const std::string& engine) {
  const std::string record = RowRecord(dir, row.index);
  try {
    if (fs::exists(record)) {
      RowResult r = RowResult::FromJson(ReadJsonFile(record));
      r.index = row.index;
      return r;
    }
  } catch (const std::exception&) {
  }
  RowResult r;
  r.index = row.index;
  r.message = fmt::format("the {} task wrote no result (logs/{}.log{})", engine, row.index,
                          engine == "slurm" ? fmt::format(", logs/slurm_{}.out", row.index) : "");
  return r;
}

struct BatchArgs {
  std::string manifest, out, engine = "local", parallel_args, slurm_args;
  int jobs = 0, row = 0;
  double poll_s = 5.0;
  bool force = false, rerun = false, quiet = false;
};

// --row I: the one row, as a parallel or Slurm task.
void RunOneRow(const BatchArgs& a, const std::vector<ManifestRow>& rows) {
  if (a.row < 1 || a.row > static_cast<int>(rows.size())) {
    throw UsageError(fmt::format("--row {} is not a row of {} (1..{})", a.row, a.manifest, rows.size()));
  }
  const OutputFolderState state = ReadOutputFolderState(a.out, OutputRule{"batch"});
  if (state.marker_verb != "batch") {
    throw UsageError(fmt::format("--row: {} is not a batch folder (swarmcap batch without --row makes it)", a.out));
  }
  const ManifestRow& row = rows[a.row - 1];
  RowResult r;
  const std::optional<nlohmann::json> done = a.rerun ? std::nullopt : CompleteTrackOutput(row.out_path);
  if (done) {
    r = SkippedRow(row, *done);
  } else {
    const std::string log = RowLog(a.out, row.index);
    r = FinishRow(row, WaitFor(Spawn(TrackArgv(SelfExe(), row, a.rerun), log)), log);
  }
  WriteFileAtomically(RowRecord(a.out, row.index), r.ToJson().dump(1) + "\n");
}

void RunBatch(const BatchArgs& a) {
  if (a.jobs < 0 || a.jobs > kMaxBatchJobs) {
    throw UsageError(fmt::format("--jobs must be in 0..{} (0: every core), got {}", kMaxBatchJobs, a.jobs));
  }
  if (!(a.poll_s >= 0.1 && a.poll_s <= 3600)) throw UsageError("--poll-s must be in [0.1, 3600]");
  const std::vector<ManifestRow> rows = ReadManifest(a.manifest);
  const std::string dir = fs::absolute(a.out).lexically_normal().string();
  const std::string manifest = fs::absolute(a.manifest).lexically_normal().string();
  if (a.row > 0) return RunOneRow(BatchArgs(a), rows);
  SplitOptionWords(a.parallel_args, "--parallel-args");  // checked before any work
  SplitOptionWords(a.slurm_args, "--slurm-args");
  std::vector<std::string> inputs = {manifest};
  for (const ManifestRow& r : rows) inputs.push_back(r.take_path);
  const OutputRule rule("batch", a.force, inputs);
  nlohmann::json settings = {{"manifest", manifest}, {"engine", a.engine}, {"jobs", a.jobs},
                             {"rows", rows.size()}, {"rerun", a.rerun}};
  {
    // The folder, its marker and the settings first: the rows' logs and
    // records go into it as they finish.
    OutputFolder start(dir, rule);
    WriteFileAtomically(start.Path("batch.json"), settings.dump(2) + "\n");
    start.Commit();
  }
  fs::create_directories(dir + "/logs");
  fs::create_directories(dir + "/rows");
  const std::string self = SelfExe();
  std::vector<RowResult> results(rows.size());
  std::vector<const ManifestRow*> todo;
  int skipped = 0;
  for (size_t i = 0; i < rows.size(); ++i) {
    std::error_code ec;
    fs::remove(RowRecord(dir, rows[i].index), ec);
    const std::optional<nlohmann::json> done = a.rerun ? std::nullopt : CompleteTrackOutput(rows[i].out_path);
    if (done) {
      results[i] = SkippedRow(rows[i], *done);
      ++skipped;
    } else {
      todo.push_back(&rows[i]);
    }
  }
  if (!a.quiet) {
    fmt::print("batch {}: {} rows, {} to run, {} complete already (skipped), engine {}\n", a.manifest, rows.size(),
               todo.size(), skipped, a.engine);
    std::fflush(stdout);
  }
  // The rows' parent folders first: tracks started at once would race to
  // create a parent they share (one of them then fails).
  for (const ManifestRow* row : todo) {
    std::error_code ec;
    fs::create_directories(fs::path(row->out_path).parent_path(), ec);
  }
  if (!todo.empty()) {
    if (a.engine == "local") {
      const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
      const int jobs = a.jobs > 0 ? a.jobs : cores;
      for (const RowResult& r : RunLocal(self, todo, dir, jobs, a.rerun, a.quiet)) results[r.index - 1] = r;
    } else {
      if (a.engine == "parallel") {
        RunParallel(self, todo, manifest, dir, a.jobs, a.rerun, a.parallel_args);
      } else {
        RunSlurm(self, todo, manifest, dir, a.jobs, a.rerun, a.slurm_args, a.poll_s, a.quiet);
      }
      int done = 0;
      for (const ManifestRow* row : todo) {
        results[row->index - 1] = CollectRow(*row, dir, a.engine);
        if (!a.quiet) PrintRow(*row, results[row->index - 1], ++done, static_cast<int>(todo.size()));
      }
    }
  }
  const std::string csv = SummaryCsv(rows, results);
  OutputFolder finish(dir, rule);
  WriteFileAtomically(finish.Path("summary.csv"), csv);
  WriteFileAtomically(finish.Path("batch.json"), settings.dump(2) + "\n");
  if (a.engine == "slurm" && fs::exists(dir + "/batch.sbatch")) {
    WriteFileAtomically(finish.Path("batch.sbatch"), ReadFileToString(dir + "/batch.sbatch"));
  }
  finish.Commit();
  int failed = 0, ok = 0;
  for (const RowResult& r : results) {
    failed += r.status == "failed";
    ok += r.status == "ok";
  }
  if (!a.quiet) {
    fmt::print("batch: {} ok, {} skipped, {} failed; {}/summary.csv\n", ok, skipped, failed, a.out);
  }
  if (failed > 0) {
    std::fprintf(stderr, "swarmcap: %d of %zu rows failed (summary.csv: status, message; logs/ROW.log)\n", failed,
                 rows.size());
    throw CommandExit{kExitLost};
  }
}

}  // namespace

void AddBatchCommand(CLI::App& app) {
  auto a = std::make_shared<BatchArgs>();
  CLI::App* cmd = app.add_subcommand(
      "batch", "Track every take of a manifest (CSV: take,out[,args]) with a local process pool, GNU parallel or a "
               "Slurm job array; resumes; writes DIR/summary.csv");
  cmd->add_option("--manifest", a->manifest,
                  "CSV with the columns take,out and optionally args (extra track options); paths relative to "
                  "its folder")
      ->required();
  cmd->add_option("--out", a->out, "batch folder: summary.csv, logs/, rows/ (the tracks go where out says)")
      ->required();
  cmd->add_option("--engine", a->engine,
                  "local (a process pool here), parallel (GNU parallel; --parallel-args) or slurm (a job array "
                  "submitted with sbatch, waited for with squeue)")
      ->check(CLI::IsMember({"local", "parallel", "slurm"}))
      ->capture_default_str();
  cmd->add_option("--jobs", a->jobs,
                  "rows at once, 0.." + std::to_string(kMaxBatchJobs) +
                      " (0: every core for local, parallel's default, no Slurm limit)")
      ->capture_default_str();
  cmd->add_option("--parallel-args", a->parallel_args,
                  "options for GNU parallel, e.g. \"--sshlogin 4/host1,4/host2\" (split into words, no shell)");
  cmd->add_option("--slurm-args", a->slurm_args,
                  "options for sbatch, e.g. \"--partition=cpu --time=01:00:00\" (split into words, no shell)");
  cmd->add_option("--poll-s", a->poll_s, "slurm: seconds between squeue polls")->capture_default_str();
  cmd->add_option("--row", a->row,
                  "run only row I (1-based) of the manifest into a batch folder made by swarmcap batch: what "
                  "each parallel or Slurm task runs");
  cmd->add_flag("--rerun", a->rerun, "track every row again, even those with a complete output (track --force)");
  cmd->add_flag("--quiet", a->quiet, "no line per finished row");
  AddForceFlag(cmd, &a->force);
  cmd->callback([a] { RunBatch(*a); });
}

}  // namespace swarmcap::exe
