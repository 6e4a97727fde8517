// swarmcap live: track detections as they arrive (stdin or one TCP
// client), one JSON line per frame as soon as it is solved.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <fmt/core.h>

#include "swarmcap/camera/calibration_io.h"
#include "swarmcap/exe/commands.h"
#include "swarmcap/exe/pipeline.h"
#include "swarmcap/io/bvh.h"
#include "swarmcap/io/motion_io.h"
#include "swarmcap/io/take.h"
#include "swarmcap/track/live.h"
#include "swarmcap/track/oracle_fit.h"
#include "swarmcap/track/track_output.h"
#include "swarmcap/util/error.h"

namespace swarmcap::exe {
namespace {

struct LiveArgs {
  std::string cameras, subject, units, mapping, listen, smooth = "off", noise_px = "auto";
  CalibrationReadOptions calibration;
  TrackerOptions options;
  double fps = 0.0;
  int particles = 0, iterations = 0;
  bool use_stdin = false, paper = false, strict = false, quiet = false;
};

// Writes all of `text` to fd; false when the reader has gone.
bool WriteAll(int fd, const std::string& text) {
  size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    done += static_cast<size_t>(n);
  }
  return true;
}

// "HOST:PORT" with an IPv4 address and a port in 0..65535 (0: any free one).
sockaddr_in ParseListen(const std::string& text) {
  const size_t colon = text.rfind(':');
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  const std::string host = colon == std::string::npos ? "" : text.substr(0, colon);
  const std::string port = colon == std::string::npos ? "" : text.substr(colon + 1);
  char* end = nullptr;
  const long p = port.empty() ? -1 : std::strtol(port.c_str(), &end, 10);
  if (host.empty() || p < 0 || p > 65535 || *end != '\0' || ::inet_pton(AF_INET, host.c_str(), &addr.sin_addr) != 1) {
    throw UsageError("--listen takes IPV4:PORT (e.g. 127.0.0.1:5000; port 0 picks a free one), got '" + text + "'");
  }
  addr.sin_port = htons(static_cast<uint16_t>(p));
  return addr;
}

// Listens on `addr`, prints where, and returns the first client's socket.
int AcceptOneClient(const sockaddr_in& addr, std::string* name) {
  const int server = ::socket(AF_INET, SOCK_STREAM, 0);
  if (server < 0) throw std::runtime_error(std::string("cannot open a socket: ") + std::strerror(errno));
  const int yes = 1;
  ::setsockopt(server, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  if (::bind(server, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0 || ::listen(server, 1) != 0) {
    const std::string why = std::strerror(errno);
    ::close(server);
    throw UsageError(fmt::format("--listen: cannot listen on {}:{}: {}", inet_ntoa(addr.sin_addr),
                                 ntohs(addr.sin_port), why));
  }
  sockaddr_in bound{};
  socklen_t len = sizeof bound;
  ::getsockname(server, reinterpret_cast<sockaddr*>(&bound), &len);
  *name = fmt::format("tcp {}:{}", inet_ntoa(bound.sin_addr), ntohs(bound.sin_port));
  fmt::print(stderr, "swarmcap live: listening on {}:{}\n", inet_ntoa(bound.sin_addr), ntohs(bound.sin_port));
  std::fflush(stderr);
  int client;
  do {
    client = ::accept(server, nullptr, nullptr);
  } while (client < 0 && errno == EINTR);
  const std::string why = std::strerror(errno);
  ::close(server);
  if (client < 0) throw std::runtime_error("--listen: accept failed: " + why);
  return client;
}

// The subject: a skeleton file (BVH, ASF) or a folder holding subject.bvh
// (a take, or `swarmcap subject`'s output).
MotionClip ReadSubject(const LiveArgs& a) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_directory(a.subject, ec)) {
    const std::string bvh = (fs::path(a.subject) / "subject.bvh").string();
    if (!fs::exists(bvh, ec)) throw InputError(a.subject, 0, "--subject", "the folder has no subject.bvh");
    return ReadBvh(bvh, MotionReadOptions{a.units.empty() ? "m" : a.units, "", 120.0});
  }
  return ReadMotion(a.subject, MotionReadOptions{a.units, "", 120.0});
}

void RunLiveCommand(LiveArgs& a) {
  TrackerOptions& opt = a.options;
  opt.init = "auto";
  opt.noise_px = ParseNoisePxArg(a.noise_px);
  if (a.particles < 0 || a.iterations < 0) throw UsageError("--particles and --iterations must be >= 1");
  for (int s = 0; s < kNumPartitions - 1; ++s) {
    opt.particles[s] = a.particles;
    opt.iterations[s] = a.iterations;
  }
  if (a.paper) {
    opt = TrackerOptions::Paper(opt);
    opt.init = "auto";
  }
  LiveOptions live;
  live.tracker = opt;
  live.fps = a.fps;
  live.smoother = TrackSmootherOptions(opt, a.smooth);
  std::string error;
  if (!live.IsValid(&error)) throw UsageError(error);
  if (a.use_stdin == !a.listen.empty()) throw UsageError("give exactly one of --stdin and --listen IPV4:PORT");
  WarnAboutThreads(opt.threads);
  const sockaddr_in addr = a.listen.empty() ? sockaddr_in{} : ParseListen(a.listen);

  // Every file is read and checked before any input is taken.
  CalibrationReport report;
  const Rig rig = ReadCalibrationChecked(a.cameras, a.calibration, &report);
  for (const std::string& w : report.warnings) fmt::print(stderr, "swarmcap: warning: {}: {}\n", report.file, w);
  Take subject_take;
  subject_take.subject = ReadSubject(a);
  const BodyModel model = BuildTakeBodyModel(subject_take, a.mapping);

  std::signal(SIGPIPE, SIG_IGN);  // a client that leaves ends the run, not the process
  int in_fd = STDIN_FILENO, out_fd = STDOUT_FILENO;
  std::string name = "stdin";
  if (!a.listen.empty()) {
    in_fd = out_fd = AcceptOneClient(addr, &name);
    const int one = 1;
    ::setsockopt(in_fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);  // each pose leaves at once
  }
  struct CloseFd {
    int fd;
    ~CloseFd() {
      if (fd != STDIN_FILENO) ::close(fd);
    }
  } close_fd{in_fd};
  LiveDetectionsReader input(in_fd, name, rig.num_cameras());
  const LiveSummary s = RunLive(model, rig, live, &input, [&](const LiveResult& r) {
    return WriteAll(out_fd, LiveResultJson(r) + "\n");
  });
  if (!a.quiet) {
    fmt::print(stderr,
               "swarmcap live: {} frames from {}; latency p50 {:.2f} ms, p99 {:.2f} ms, max {:.2f} ms; solve p50 "
               "{:.2f} ms{}\n",
               s.frames, name, Percentile(s.latency_ms, 50), Percentile(s.latency_ms, 99),
               Percentile(s.latency_ms, 100), Percentile(s.solve_ms, 50),
               s.stopped ? "; the reader left before the end" : "");
  }
  if (s.lost + s.uncertain + s.recovered > 0) {
    fmt::print(stderr, "swarmcap: warning: {} of {} frames not tracked with confidence: {} lost, {} recovered, {} "
               "uncertain (the status of each JSON line)\n",
               s.lost + s.uncertain + s.recovered, s.frames, s.lost, s.recovered, s.uncertain);
  }
  if (a.strict && s.lost > 0) throw CommandExit{kExitLost};
}

}  // namespace

void AddLiveCommand(CLI::App& app) {
  auto a = std::make_shared<LiveArgs>();
  TrackerOptions& o = a->options;
  CLI::App* cmd = app.add_subcommand(
      "live", "Track detections as they arrive (detections.csv rows on stdin or one TCP client): one JSON line per "
              "frame, as soon as it is solved");
  cmd->add_option("--cameras", a->cameras, "the calibration (any format `info` reads)")->required();
  cmd->add_option("--subject", a->subject,
                  "the subject's skeleton: a BVH/ASF file, or a folder holding subject.bvh (a take)")
      ->required();
  cmd->add_option("--fps", a->fps, "the sender's frame rate, (0, 10000]")->required();
  cmd->add_flag("--stdin", a->use_stdin, "read the detections from stdin, write the poses to stdout");
  cmd->add_option("--listen", a->listen,
                  "accept one TCP client on IPV4:PORT (port 0: a free one, printed on stderr); detections in, poses "
                  "back on the same connection");
  cmd->add_option("--smooth", a->smooth, "off, or lag:N (frame t leaves once t + N is tracked)")->capture_default_str();
  cmd->add_option("--config", o.config, "particle budget preset: " + ConfigPresetNames())->capture_default_str();
  cmd->add_option("--particles", a->particles,
                  "particles of stages 1-5, 1.." + std::to_string(kMaxParticles) + " (default: the preset's; fewer "
                  "for a higher frame rate)");
  cmd->add_option("--iterations", a->iterations,
                  "iterations of stages 1-5, 1.." + std::to_string(kMaxIterations) + " (default: the preset's)");
  AddSeedOption(cmd, "--seed", &o.seed, "random seed");
  cmd->add_option("--threads", o.threads, "threads evaluating particles, 1.." + std::to_string(kMaxThreads))
      ->capture_default_str();
  cmd->add_option("--noise-px", a->noise_px, "detection noise: auto, a value in (0, 1000] px, or 0 (off)")
      ->capture_default_str();
  cmd->add_flag("--paper", a->paper, "the paper's tracker (see track --paper), initialised from the detections");
  cmd->add_option("--units", a->units, "the subject file's length unit m|cm|mm|inch|cmu (default: guessed)");
  cmd->add_option("--mapping", a->mapping, "joint-mapping JSON file");
  cmd->add_option("--calibration-units", a->calibration.units, "unit of the calibration's camera positions: m|mm");
  cmd->add_flag("--strict", a->strict, "exit with status 4 when any frame was lost");
  cmd->add_flag("--quiet", a->quiet, "no latency summary on stderr at the end");
  cmd->callback([a] { RunLiveCommand(*a); });
}

}  // namespace swarmcap::exe
