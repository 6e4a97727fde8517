// swarmcap track: the paper's tracker (annealed PSO, six-stage search) on a take.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <map>
#include <string>
#include <vector>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "swarmcap/exe/commands.h"
#include "swarmcap/exe/pipeline.h"
#include "swarmcap/synth/synthesize.h"
#include "swarmcap/track/presets.h"
#include "swarmcap/util/error.h"

namespace swarmcap::exe {
namespace {

std::vector<std::string> AlgorithmNameList() {
  std::vector<std::string> names;
  for (const TrackerAlgorithm& a : TrackerAlgorithms()) names.push_back(a.name);
  return names;
}

// On stderr: the frames that are not `tracked`, and an ambiguous --init auto.
void WarnAboutQuality(const TrackReport& r) {
  const std::vector<StatusRange> ranges = NonTrackedRanges(r.result);
  if (!ranges.empty()) {
    std::map<std::string, std::string> by_status;
    std::map<std::string, int> count;
    for (const StatusRange& s : ranges) {
      std::string& list = by_status[s.status];
      list += (list.empty() ? "" : ",") +
              (s.first == s.last ? std::to_string(s.first) : fmt::format("{}-{}", s.first, s.last));
      count[s.status] += s.last - s.first + 1;
    }
    std::string text;
    for (const char* s : {"lost", "recovered", "uncertain"}) {
      if (count.count(s)) text += fmt::format("{}{} {} (frames {})", text.empty() ? "" : "; ", count[s], s, by_status[s]);
    }
    std::fprintf(stderr, "swarmcap: warning: %d of %zu frames not tracked with confidence: %s (frames.csv, status)\n",
                 count["lost"] + count["recovered"] + count["uncertain"], r.result.frames.size(), text.c_str());
  }
  const InitResult& init = r.result.init;
  if (init.mode == "auto" && init.labellings == 0) {
    // No labelled start: too few points triangulated (views that do not overlap, a calibration in the wrong
    // units, heavy noise), so the start is a heading search around a guessed root.
    std::fprintf(stderr,
                 "swarmcap: warning: --init auto: the first frame gave %d triangulated points, too few to label, so the "
                 "start pose is a search around a guessed position; check the calibration and the views, or use "
                 "--init truth\n",
                 init.triangulated_points);
  }
  if (init.mode == "auto" && init.ambiguous) {
    std::fprintf(stderr,
                 "swarmcap: warning: --init auto: two labellings score alike (cost ratio %.3f, poses %.0f mm apart: "
                 "legs or arms may be swapped); check frame 0 or use --init truth\n",
                 init.cost_ratio, init.second_distance_mm);
  }
}

}  // namespace

void AddTrackCommand(CLI::App& app) {
  struct Args {
    std::string take, out, mapping, frames, subject;
    std::string input = "detections";
    std::string smooth = "offline";
    std::string noise_px = "auto";
    TrackerOptions options;
    int particles = 0, iterations = 0, head_particles = 0, head_iterations = 0;
    int label_passes = kDefaultLabelPasses;
    std::string points_solver = "labeller", proposals = "first", points_filter = "auto";
    bool init_no_limits = false, no_refine = false, paper = false;
    bool no_root_refine = false, sample_center = false, json = false, quiet = false, force = false;
    bool strict = false, no_reinit = false, limb_hypotheses = false, no_limb_hypotheses = false;
  };
  auto a = std::make_shared<Args>();
  TrackerOptions& o = a->options;
  // A real take has no truth: the command line finds the subject itself
  // unless told --init truth (the paper's protocol, as the experiments run).
  o.init = "auto";
  CLI::App* cmd = app.add_subcommand(
      "track", "Track a take: annealed PSO over the six body partitions, frame by frame; writes poses.csv, "
               "markers.csv, motion.bvh, frames.csv and summary.json");
  cmd->add_option("--take", a->take, "take folder")->required();
  cmd->add_option("--out", a->out, "output folder")->required();
  cmd->add_option("--frames", a->frames,
                  "track only frames A:B of the take (0-based, B exclusive; either side may be empty): "
                  "initialised at frame A, outputs keep the take's frame numbers")
      ->type_name("A:B");
  cmd->add_option("--algorithm", o.algorithm,
                  "apso (the paper's annealed PSO, six stages), classic-pso (six stages), or over all 45 "
                  "parameters at once: pso (annealed), pf (particle filter), apf (annealed particle filter), "
                  "pa (parametric annealing); pagmo2's peers (a build with -DSWARMCAP_WITH_PAGMO=ON): pagmo-pso, "
                  "pagmo-cmaes (six stages), pagmo-pso-unstaged, pagmo-cmaes-unstaged")
      ->check(CLI::IsMember(AlgorithmNameList()))
      ->capture_default_str();
  cmd->add_option("--likelihood", o.likelihood.type,
                  "robust (gated reprojection, ours) or epipolar (the paper's II.C)")
      ->check(CLI::IsMember({"robust", "epipolar"}))
      ->capture_default_str();
  cmd->add_option("--config", o.config, "particle budget preset: " + ConfigPresetNames())->capture_default_str();
  AddSeedOption(cmd, "--seed", &o.seed, "random seed");
  cmd->add_option("--threads", o.threads,
                  "threads evaluating particles, 1.." + std::to_string(kMaxThreads) + " (the result does not depend on it)")
      ->capture_default_str();
  cmd->add_option("--init", o.init,
                  "frame 0: auto (found from the detections, no ground truth) or truth (the oracle fit of the "
                  "take's truth, the paper's protocol)")
      ->check(CLI::IsMember({"truth", "auto"}))
      ->capture_default_str();
  const std::string np = "1.." + std::to_string(kMaxParticles), ni = "1.." + std::to_string(kMaxIterations);
  cmd->add_option("--particles", a->particles, "particles of stages 1-5, " + np + " (default: the preset's)");
  cmd->add_option("--iterations", a->iterations, "iterations of stages 1-5, " + ni + " (default: the preset's)");
  cmd->add_option("--head-particles", a->head_particles, "particles of stage 6, the head, " + np + " (default 30)");
  cmd->add_option("--head-iterations", a->head_iterations, "iterations of stage 6, " + ni + " (default 10)");
  cmd->add_option("--sigma-angle-rad", o.sigma_angle_rad, "motion-model sd of every angle at 25 fps (rad)")
      ->capture_default_str();
  cmd->add_option("--sigma-translation-m", o.sigma_translation_m,
                  "motion-model sd of the root translation at 25 fps (m)")
      ->capture_default_str();
  cmd->add_option("--p0-scale", o.p0_scale, "factor on P0 (0: automatic, doubled when fps <= 12.5)")
      ->capture_default_str();
  cmd->add_option("--prediction", o.prediction,
                  "centre of each frame's search: zero-velocity (the paper) or constant-velocity")
      ->check(CLI::IsMember({"zero-velocity", "constant-velocity"}))
      ->capture_default_str();
  cmd->add_option("--velocity-factor", o.velocity_factor, "constant-velocity: fraction of the last velocity")
      ->capture_default_str();
  cmd->add_flag("--no-root-refine", a->no_root_refine, "do not search the root again in stages 2-6");
  cmd->add_option("--root-refine-factor", o.root_refine_factor, "sigma factor of that root search")
      ->capture_default_str();
  cmd->add_flag("--sample-center", a->sample_center,
                "sample every starting particle (the paper) instead of starting one at the previous estimate");
  cmd->add_option("--gate-px", o.likelihood.gate_px, "robust: gating radius (px)")->capture_default_str();
  cmd->add_option("--kernel-scale-px", o.likelihood.kernel_scale_px, "robust: Cauchy kernel scale (px)")
      ->capture_default_str();
  cmd->add_option("--epipolar-weight", o.likelihood.epipolar_weight, "robust: weight of the epipolar term")
      ->capture_default_str();
  cmd->add_flag("--paper", a->paper,
                "the paper's tracker: zero-velocity, every particle sampled, no point prior, no refinement, no "
                "recovery, no smoothing (overrides --prediction, --sample-center, --point-prior, --no-refine, "
                "--recovery-sweeps; --smooth only when not given)");
  cmd->add_flag("--no-refine", a->no_refine,
                "no gradient refinement after the six stages (the paper's tracker)");
  cmd->add_option("--refine-iterations", o.refine_options.max_iterations, "refinement: LM iterations")
      ->capture_default_str();
  cmd->add_option("--refine-gate-px", o.refine_options.gate_px, "refinement: association radius (px)")
      ->capture_default_str();
  cmd->add_option("--refine-kernel-px", o.refine_options.huber_px, "refinement: Cauchy kernel scale (px)")
      ->capture_default_str();
  cmd->add_option("--recovery-sweeps", o.recovery_sweeps,
                  "extra sweeps on a frame whose cost jumps (0: off, the paper's fixed budget)")
      ->capture_default_str();
  cmd->add_option("--recovery-ratio", o.recovery_ratio, "recovery: cost jump that triggers it (x previous)")
      ->capture_default_str();
  CLI::Option* smooth_option =
      cmd->add_option("--smooth", a->smooth,
                      "smoothing over time after tracking: off, lag:N (online, frame t final once t + N is tracked: "
                      "N frames of delay) or offline (the whole take in one batch solve); its gate and kernel are "
                      "the refinement's; --paper: off unless given")
          ->capture_default_str();
  CLI::Option* point_prior_option =
      cmd->add_option("--point-prior", o.point_prior_weight,
                      "weight of a term asking every frame's triangulated points to be explained (0: off, the paper; "
                      "--subject on 2-D detections with --proposals first: 0 unless given, the labeller takes the "
                      "points)")
          ->capture_default_str();
  cmd->add_option("--noise-px", a->noise_px,
                  "detection noise (px per image axis) that the kernel, gates and triangulation thresholds follow: "
                  "auto (estimated from the take as it is tracked), a value in (0, 1000], or 0 (off: the fixed "
                  "clean-take thresholds; --paper's)")
      ->capture_default_str();
  cmd->add_option("--point-prior-points", o.point_prior_full_points,
                  "point prior: a mean over at least this many points (fewer each keep 1/N of the weight; 1: a plain "
                  "mean)")
      ->capture_default_str();
  cmd->add_option("--motion-prior", o.motion_prior_weight,
                  "weight of the limb motion term: each limb's markers continue their own velocity (0: off)")
      ->capture_default_str();
  cmd->add_option("--motion-prior-scale-m", o.motion_prior_scale_m,
                  "limb motion term: Cauchy scale (m) of a marker's distance from its prediction (raised with the "
                  "noise)")
      ->capture_default_str();
  cmd->add_flag("--limb-hypotheses", a->limb_hypotheses,
                "search a flagged or jumped leg again from its own constant-velocity prediction (off by default)");
  cmd->add_flag("--no-limb-hypotheses", a->no_limb_hypotheses, "never do that (the default)");
  cmd->add_flag("--recenter", o.recenter,
                "re-centre each frame's search on its fit to the triangulated points when that costs less "
                "(experimental; off by default)");
  cmd->add_flag("--point-fit-proposal", o.point_fit_proposal,
                "after each frame's search, offer its fit to the frame's triangulated points (articulated ICP, "
                "--recenter's fit); kept when it costs less than 0.9 x the search's (experimental; off by default)");
  AutoInitOptions& ai = o.auto_init;
  cmd->add_option("--init-hypotheses", ai.yaw_hypotheses, "auto init: headings tried")->capture_default_str();
  cmd->add_option("--init-rounds", ai.rounds, "auto init: sweeps per heading")->capture_default_str();
  cmd->add_option("--init-final-rounds", ai.final_rounds, "auto init: sweeps of the best heading")
      ->capture_default_str();
  cmd->add_option("--init-sigma-scale", ai.start_sigma_scale, "auto init: sigma factor of the first sweep")
      ->capture_default_str();
  cmd->add_option("--init-gate-px", ai.wide_gate_px, "auto init: robust gate during the search (px)")
      ->capture_default_str();
  cmd->add_option("--init-point-weight", ai.point_prior_weight,
                  "auto init: weight of the triangulated-points term (0: off)")
      ->capture_default_str();
  cmd->add_flag("--init-no-limits", a->init_no_limits, "auto init: search without the anatomical joint limits");
  CLI::Option* mapping_option = cmd->add_option("--mapping", a->mapping, "joint-mapping JSON file");
  CLI::Option* subject_option = cmd->add_option(
      "--subject", a->subject,
      "a calibrated subject (folder of `swarmcap subject`): track a take of recorded markers (synth --markers) "
      "with its model and markers; also writes labels.csv and markers.c3d");
  CLI::Option* label_passes_option =
      cmd->add_option("--label-passes", a->label_passes,
                      "with --subject: passes (0..10) that relabel the detections with each marker's measured offset "
                      "from the model (triangulated from its labels, running median over +-15 frames; track/detection_labels.h)")
          ->capture_default_str();
  CLI::Option* input_option =
      cmd->add_option("--input", a->input,
                      "with --subject: what to track, the take's 2-D detections (detections.csv) or its 3-D points "
                      "(points.csv: the 3-D nearest-point likelihood, gate --point-gate-mm, kernel "
                      "--point-kernel-mm; labels.csv then numbers points.csv's rows)")
          ->check(CLI::IsMember({"detections", "points"}))
          ->capture_default_str();
  CLI::Option* points_solver_option =
      cmd->add_option("--points-solver", a->points_solver,
                      "--input points: labeller (the points labelled over time from each marker's trajectory and the "
                      "model, one-to-one, as swarmcap label; each frame's pose fitted to them) or swarm (the "
                      "tracker's search on the 3-D nearest-point likelihood; needed for --init truth)")
          ->check(CLI::IsMember({"labeller", "swarm"}))
          ->capture_default_str();
  CLI::Option* points_filter_option =
      cmd->add_option("--points-filter-hz", a->points_filter,
                      "--input points, the labeller: low-pass each labelled trajectory before the frame's fit, a "
                      "Gaussian of this cut-off in Hz (gaps never filled); auto: 6 Hz when the labeller's noise "
                      "estimate is above 1 mm, else off; 0: off")
          ->capture_default_str();
  CLI::Option* proposals_option =
      cmd->add_option("--proposals", a->proposals,
                      "with --subject on 2-D detections: every frame's detections triangulated and the points "
                      "labelled over time as swarmcap label does; first: each frame's labelled pose, refined, is "
                      "kept without a search when the body and every limb are supported and its cost is no jump "
                      "over the last frames' (else the frame is searched and the pose kept when it costs less); "
                      "labeller: every frame searched, the pose kept when it costs less; none: the tracker alone")
          ->check(CLI::IsMember({"labeller", "first", "none"}))
          ->capture_default_str();
  auto point_gate_mm = std::make_shared<double>(1000.0 * o.likelihood.point_gate_m);
  auto point_kernel_mm = std::make_shared<double>(1000.0 * o.likelihood.point_kernel_scale_m);
  auto match_mm = std::make_shared<double>(1000.0 * o.quality.match_m);
  CLI::Option* point_gate_option =
      cmd->add_option("--point-gate-mm", *point_gate_mm,
                      "--input points: a marker farther than this from every point is a miss (mm, (0, 10000])")
          ->capture_default_str();
  CLI::Option* point_kernel_option =
      cmd->add_option("--point-kernel-mm", *point_kernel_mm,
                      "--input points: scale of the robust (Cauchy) kernel on a marker's 3-D distance (mm, (0, 10000])")
          ->capture_default_str();
  CLI::Option* match_mm_option =
      cmd->add_option("--match-mm", *match_mm,
                      "--input points: a marker matches a point this close (quality, labels.csv; mm, (0, 10000])")
          ->capture_default_str();
  cmd->add_flag("--strict", a->strict, "exit with status 4 when any frame is lost (the output is still written)");
  cmd->add_flag("--no-reinit", a->no_reinit, "never re-initialise a lost body from the detections");
  cmd->add_option("--match-px", o.quality.match_px, "quality: a marker matches a detection this close (px)")
      ->capture_default_str();
  cmd->add_option("--lost-support", o.quality.lost_support,
                  "quality: a frame is lost below this share of markers matched in >= 2 views")
      ->capture_default_str();
  cmd->add_flag("--json", a->json, "print summary.json");
  cmd->add_flag("--quiet", a->quiet, "no progress (a bar on a terminal, otherwise a line every 5 s with the time left)");
  AddForceFlag(cmd, &a->force);
  cmd->callback([a, smooth_option, mapping_option, subject_option, label_passes_option, input_option,
                 points_solver_option, proposals_option, point_gate_option, point_kernel_option, match_mm_option,
                 point_gate_mm, point_kernel_mm, match_mm, points_filter_option, point_prior_option] {
    TrackerOptions& opt = a->options;
    const bool points = a->input == "points";
    if (points && subject_option->count() == 0) {
      throw UsageError("--input points tracks a calibrated subject's markers: it needs --subject");
    }
    if (!points && (point_gate_option->count() > 0 || point_kernel_option->count() > 0 ||
                    match_mm_option->count() > 0 || points_solver_option->count() > 0)) {
      throw UsageError("--point-gate-mm, --point-kernel-mm, --match-mm and --points-solver go with --input points");
    }
    if (points && opt.likelihood.type == "epipolar") {
      throw UsageError("--input points: the epipolar likelihood scores 2-D detections (leave --likelihood out)");
    }
    if (points && smooth_option->count() > 0 && a->smooth != "off") {
      throw UsageError("--input points: the smoother reprojects into the 2-D detections; use --smooth off");
    }
    auto in_range = [](double mm, const char* flag) {
      if (!(mm > 0.0 && mm <= 10000.0)) throw UsageError(fmt::format("{} must be in (0, 10000] mm", flag));
      return mm / 1000.0;
    };
    opt.input = points ? TrackInput::kPoints : TrackInput::kDetections;
    opt.likelihood.point_gate_m = in_range(*point_gate_mm, "--point-gate-mm");
    opt.likelihood.point_kernel_scale_m = in_range(*point_kernel_mm, "--point-kernel-mm");
    opt.quality.match_m = in_range(*match_mm, "--match-mm");
    for (int s = 0; s < kNumPartitions - 1; ++s) {
      opt.particles[s] = a->particles;
      opt.iterations[s] = a->iterations;
    }
    opt.particles[kNumPartitions - 1] = a->head_particles;
    opt.iterations[kNumPartitions - 1] = a->head_iterations;
    if (a->particles < 0 || a->iterations < 0 || a->head_particles < 0 || a->head_iterations < 0) {
      throw UsageError("--particles, --iterations, --head-particles and --head-iterations must be >= 1");
    }
    opt.refine_root = !a->no_root_refine;
    opt.refine = !a->no_refine;
    opt.auto_init.anatomical_limits = !a->init_no_limits;
    opt.include_center = !a->sample_center;
    if (a->no_reinit) opt.reinit = false;
    if (a->limb_hypotheses) opt.limb_hypotheses = true;
    if (a->no_limb_hypotheses) opt.limb_hypotheses = false;
    opt.noise_px = ParseNoisePxArg(a->noise_px);
    if (a->paper) opt = TrackerOptions::Paper(opt);
    std::string error;
    if (!opt.IsValid(&error)) throw UsageError(error);
    WarnAboutThreads(opt.threads);
    SmootherOptions smooth = TrackSmootherOptions(opt, a->smooth);
    if (a->paper && smooth_option->count() == 0) smooth.mode = SmoothMode::kOff;  // the paper's output as it was
    FrameRange frames;
    ParseFrameRange(a->frames, &frames.begin, &frames.end);
    const bool with_subject = subject_option->count() > 0;
    if (with_subject && mapping_option->count() > 0) throw UsageError("track --subject: --mapping is for takes of the 19 markers");
    if ((!with_subject || points) && proposals_option->count() > 0) {
      throw UsageError("track: --proposals goes with --subject on 2-D detections (not --input points)");
    }
    if ((!with_subject || points) && label_passes_option->count() > 0) {
      throw UsageError("track: --label-passes goes with --subject on 2-D detections (not --input points)");
    }
    const TrackerAlgorithm* algorithm = FindTrackerAlgorithm(opt.algorithm);
    if (with_subject && !points && a->proposals == "first" && point_prior_option->count() == 0 && algorithm &&
        !algorithm->keeps_particles) {
      // The triangulated points reach the tracker through the labeller's
      // proposals; the prior on them measured no better (docs/RESULTS.md).
      opt.point_prior_weight = 0.0;
    }
    SubjectTrackSettings settings;
    settings.label_passes = a->label_passes;
    settings.points_solver = a->points_solver;
    settings.proposals = a->proposals;
    settings.points_filter_hz = ParseAutoOrNumberArg(a->points_filter, "--points-filter-hz", 0.0, 1000.0, -1.0,
                                                     "auto, 0 or a cut-off in (0, 1000] Hz");
    if (!points && points_filter_option->count() > 0) {
      throw UsageError("track: --points-filter-hz goes with --subject --input points");
    }
    const TrackReport r = with_subject ? TrackSubjectToFolder(a->take, a->subject, a->out, opt, a->quiet, smooth,
                                                              OutputRule{"track", a->force, {}}, frames, settings)
                                       : TrackToFolder(a->take, a->out, opt, a->mapping, a->quiet, smooth,
                                                       OutputRule{"track", a->force, {}}, frames);
    WarnAboutQuality(r);
    const int lost = r.summary["quality"]["counts"]["lost"].get<int>();
    if (a->json) {
      std::printf("%s\n", r.summary.dump(2, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
      if (a->strict && lost > 0) throw CommandExit{kExitLost};
      return;
    }
    const nlohmann::json& fr = r.summary["frame_range"];
    const std::string range = fr["begin"].get<int>() == 0 && fr["end"] == fr["take_frames"]
                                  ? std::string()
                                  : fmt::format(" ({}:{})", fr["begin"].get<int>(), fr["end"].get<int>());
    if (r.summary.value("algorithm", "") == "point-labeller") {
      // --input points by the labeller: no swarm, no budget.
      const nlohmann::json& ps = r.summary["points_solver"];
      fmt::print("tracked {}: {} frames{}, the points labelled over time and each frame fitted (point-labeller; "
                 "noise {:.2f} mm, filter {}), {:.2f} ms per frame (median; the start {:.1f} s on the first)\n",
                 a->take, r.result.frames.size(), range, ps["noise_estimate_mm"].get<double>(),
                 ps["filter_hz"].get<double>() > 0.0 ? fmt::format("{:g} Hz", ps["filter_hz"].get<double>()) : "off",
                 r.summary["median_ms"].get<double>(), ps["start_s"].get<double>());
    } else {
      fmt::print("tracked {}: {} frames{}, {} / {} / {}, seed {}, {:.2f} ms per frame (median), {:.0f} evaluations "
                 "per frame\n",
                 a->take, r.result.frames.size(), range, opt.algorithm, points ? "points" : opt.likelihood.type,
                 opt.config, opt.seed, r.summary["median_ms"].get<double>(),
                 r.summary["evaluations_per_frame"]["mean"].get<double>());
    }
    if (with_subject && !points && r.summary.contains("proposals") && r.summary["proposals"]["mode"] != "none") {
      const nlohmann::json& pj = r.summary["proposals"];
      fmt::print("  proposals (the labeller of the triangulated points): kept on {} frames, {} of them without a "
                 "search\n",
                 pj["frames_won"].get<long>(), pj["frames_not_searched"].get<long>());
    }
    if (smooth.mode != SmoothMode::kOff && r.smooth.mode != "off") {  // --input points: no smoother
      fmt::print("  smoothed ({}): cost {:.1f} -> {:.1f}, {:.2f} ms per frame\n", r.smooth.mode, r.smooth.cost_before,
                 r.smooth.cost_after, r.smooth.ms_per_frame);
    }
    if (r.eval) {
      fmt::print("  vs truth: mean {:.2f} mm, sd {:.2f} mm, MMTA {:.2f} %, MMTP {:.2f} mm, max over frames "
                 "{:.2f} mm\n",
                 r.eval->mean_mm, r.eval->std_mm, r.eval->mmta_pct, r.eval->mmtp_mm, MaxFrameError(*r.eval));
    }
    if (!r.warnings.empty()) {
      fmt::print("  input: {} warning(s) about the take (above; counts in summary.json take_warnings)\n",
                 r.warnings.lines.size());
    }
    fmt::print("  files: {}/ (poses.csv markers.csv motion.bvh frames.csv summary.json{})\n", a->out,
               with_subject ? " labels.csv markers.c3d joints.csv" : "");
    if (a->strict && lost > 0) throw CommandExit{kExitLost};
  });
}

}  // namespace swarmcap::exe
