// The study behind the robust likelihood's defaults (docs/LIKELIHOOD.md).
// Not run by ctest (DISABLED_); run it by hand:
//
//   build/src/swarmcap/likelihood/likelihood_likelihood_tuning_test
//     --gtest_also_run_disabled_tests
//
// Environment: SWARMCAP_TUNING_MOTIONS (comma separated, default
// builtin:walk,builtin:wave,cmu_s16_walk_t11.bvh; shared clip names are
// looked up in ../shared/data/mocap), SWARMCAP_TUNING_FRAMES (default 30),
// SWARMCAP_TUNING_SEEDS (default 3), SWARMCAP_TUNING_GRID (settings
// GATE:SCALE[:EPIPOLAR_WEIGHT[:MISS_FRACTION]] or "epipolar", comma
// separated; default the grid of docs/LIKELIHOOD.md).
//
// It tracks each take with a small stand-in for the paper's tracker (the
// annealed PSO of eq. 9-12 over the six stages, 80 particles x 10
// iterations, 30 x 10 for the head, the root refined with sigma/10 in
// stages 2-6, the zero-velocity motion model with 0.1 rad and 3 cm), from
// the truth pose at frame 0, and prints the mean and maximum marker error
// (mm) for every likelihood setting under the noise conditions of the
// paper's experiments.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "swarmcap/body/kinematics.h"
#include "swarmcap/likelihood/likelihood.h"
#include "swarmcap/likelihood/likelihood_test_util.h"
#include "swarmcap/likelihood/stage_evaluator.h"
#include "swarmcap/util/random.h"
#include "tests/testing.h"

namespace swarmcap {
namespace {

struct Stage {
  std::vector<int> params;
  std::vector<double> sigma;
  int particles;
};

// The paper's six stages: torso, four limbs and the head, the root refined
// with sigma / 10 in stages 2-6.
std::vector<Stage> Stages(const BodyModel& model) {
  std::vector<Stage> stages;
  for (const BodyPartition& p : model.partitions()) {
    Stage s;
    s.particles = p.name == "head" ? 30 : 80;
    const bool torso = p.name == "torso";
    if (!torso) {
      for (int i = 0; i < 6; ++i) {
        s.params.push_back(i);
        s.sigma.push_back((i < 3 ? 0.03 : 0.1) / 10);
      }
    }
    for (int i : p.params) {
      s.params.push_back(i);
      s.sigma.push_back(i < 3 ? 0.03 : 0.1);
    }
    stages.push_back(s);
  }
  return stages;
}

// Annealed PSO (eq. 9-12) of one stage from `center`.
Eigen::VectorXd SearchStage(StageEvaluator& eval, const Stage& st, const Eigen::VectorXd& center,
                            int iterations, Rng& rng) {
  eval.SetStage(st.params);
  eval.SetBase(center);
  const int d = static_cast<int>(st.params.size());
  const int n = st.particles;
  std::vector<Eigen::VectorXd> x(n, center), best(n);
  std::vector<Eigen::VectorXd> vel(n, Eigen::VectorXd::Zero(d));
  std::vector<double> best_cost(n);
  Eigen::VectorXd g = center;
  double g_cost = eval.Evaluate(center);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < d; ++k) x[i][st.params[k]] += st.sigma[k] * rng.Normal();
    best[i] = x[i];
    best_cost[i] = eval.Evaluate(x[i]);
    if (best_cost[i] < g_cost) {
      g_cost = best_cost[i];
      g = x[i];
    }
  }
  for (int it = 1; it < iterations; ++it) {
    const double a = std::sqrt(1.0 - 0.8 * it / iterations);
    for (int i = 0; i < n; ++i) {
      for (int k = 0; k < d; ++k) {
        const int p = st.params[k];
        const double v = a * st.sigma[k] * rng.Normal() + rng.Uniform() * (best[i][p] - x[i][p]) +
                         rng.Uniform() * (g[p] - x[i][p]);
        x[i][p] += v;
      }
      const double c = eval.Evaluate(x[i]);
      if (c < best_cost[i]) {
        best_cost[i] = c;
        best[i] = x[i];
      }
      if (c < g_cost) {
        g_cost = c;
        g = x[i];
      }
    }
  }
  return g;
}

struct Condition {
  const char* name;
  double dr, fp, noise_mm;
};

std::vector<std::string> Split(const std::string& s) {
  std::vector<std::string> out;
  size_t a = 0;
  while (a <= s.size()) {
    const size_t b = s.find(',', a);
    const std::string t = s.substr(a, b == std::string::npos ? std::string::npos : b - a);
    if (!t.empty()) out.push_back(t);
    if (b == std::string::npos) break;
    a = b + 1;
  }
  return out;
}

std::string ResolveMotion(const std::string& m) {
  if (m.rfind("builtin:", 0) == 0) return m;
  const std::string dir = testing::SharedMocapDir();
  return dir.empty() ? m : dir + "/" + m;
}

TEST(LikelihoodTuning, DISABLED_GateAndScaleGrid) {
  const char* env_motions = std::getenv("SWARMCAP_TUNING_MOTIONS");
  const char* env_frames = std::getenv("SWARMCAP_TUNING_FRAMES");
  const char* env_seeds = std::getenv("SWARMCAP_TUNING_SEEDS");
  const std::vector<std::string> motions =
      Split(env_motions ? env_motions : "builtin:walk,builtin:wave,cmu_s16_walk_t11.bvh");
  const int frames = env_frames ? std::atoi(env_frames) : 30;
  const int seeds = env_seeds ? std::atoi(env_seeds) : 3;
  const std::vector<Condition> conditions = {
      {"clean", 1.0, 0, 0},          {"dr0.6", 0.6, 0, 0},          {"fp20_s20", 0.9, 20, 20},
      {"fp20_s40", 0.9, 20, 40},     {"fp40_s20", 0.9, 40, 20},
  };
  struct Setting {
    std::string type;
    double gate, scale, epi;
    double miss_fraction = 1.0;  // miss penalty = this * rho(gate)
  };
  std::vector<Setting> settings;
  if (const char* grid = std::getenv("SWARMCAP_TUNING_GRID")) {
    // GATE:SCALE[:EPIPOLAR_WEIGHT[:MISS_FRACTION]],... or "epipolar"
    for (const std::string& item : Split(grid)) {
      if (item == "epipolar") {
        settings.push_back({"epipolar", 0, 0, 0});
        continue;
      }
      Setting st{"robust", 25, 5, 0};
      std::sscanf(item.c_str(), "%lf:%lf:%lf:%lf", &st.gate, &st.scale, &st.epi, &st.miss_fraction);
      settings.push_back(st);
    }
  } else {
    settings.push_back({"epipolar", 0, 0, 0});
    for (double gate : {15.0, 25.0, 35.0}) {
      for (double scale : {4.0, 6.0, 8.0}) settings.push_back({"robust", gate, scale, 0.0});
    }
    settings.push_back({"robust", 25.0, 6.0, 0.0, 0.6});
    settings.push_back({"robust", 25.0, 6.0, 0.5});
  }

  for (const std::string& motion : motions) {
    for (const Condition& cond : conditions) {
      std::vector<double> mean_mm(settings.size(), 0.0), max_mm(settings.size(), 0.0);
      double px_per_mm = 0.0;
      for (int seed = 1; seed <= seeds; ++seed) {
        const double duration = (frames + 1) / 25.0;  // built-in motions, at 25 fps
        auto fx = testing::MakeLikelihoodFixture(ResolveMotion(motion), cond.dr, cond.fp, duration,
                                                 cond.noise_mm, seed, frames + 1);
        const BodyModel& model = *fx->model;
        const int n = std::min<int>(frames, fx->take.info.num_frames);
        // Pixels per millimetre at the subject (f / depth of the pelvis).
        if (seed == 1) {
          const Camera& cam = fx->take.rig.cameras[0];
          const Eigen::Vector3d p = cam.R * fx->take.truth->positions[0].col(kPelvis) + cam.t;
          px_per_mm = cam.K(0, 0) / (1000.0 * p.z());
        }
        const std::vector<Stage> stages = Stages(model);
        for (size_t si = 0; si < settings.size(); ++si) {
          LikelihoodOptions o;
          o.type = settings[si].type;
          if (o.type == "robust") {
            o.gate_px = settings[si].gate;
            o.kernel_scale_px = settings[si].scale;
            o.epipolar_weight = settings[si].epi;
            const double c2 = o.kernel_scale_px * o.kernel_scale_px;
            if (settings[si].miss_fraction != 1.0) {
              o.miss_penalty_px2 = settings[si].miss_fraction * c2 * std::log1p(o.gate_px * o.gate_px / c2);
            }
          }
          const auto lik = MakeLikelihood(o);
          FrameObservations obs;
          obs.SetRig(fx->take.rig);
          lik->ConfigureObservations(&obs);
          StageEvaluator eval(model, *lik, obs);
          BodyData data(model);
          Rng rng(DeriveSeed(seed, {si}));
          Eigen::VectorXd q = fx->TruthPose(0);
          double sum = 0.0, worst = 0.0;
          for (int f = 1; f < n; ++f) {
            obs.SetFrame(fx->take.detections, f);
            for (const Stage& st : stages) q = SearchStage(eval, st, q, 10, rng);
            ForwardKinematics(model, q, &data);
            const double err =
                1000.0 * (data.markers - fx->take.truth->positions[f]).colwise().norm().mean();
            sum += err;
            worst = std::max(worst, err);
          }
          mean_mm[si] += sum / (n - 1) / seeds;
          max_mm[si] = std::max(max_mm[si], worst);
        }
      }
      std::printf("\n%s  %s (DR %.1f, FP %.0f, noise %.0f mm = %.1f px at the pelvis)\n", motion.c_str(),
                  cond.name, cond.dr, cond.fp, cond.noise_mm, cond.noise_mm * px_per_mm);
      for (size_t si = 0; si < settings.size(); ++si) {
        if (settings[si].type == "epipolar") {
          std::printf("  %-43s mean %7.1f mm  max %7.1f mm\n", "epipolar", mean_mm[si], max_mm[si]);
        } else {
          char label[64];
          std::snprintf(label, sizeof(label), "robust gate %2.0f scale %1.0f epi %.1f miss %.1f",
                        settings[si].gate, settings[si].scale, settings[si].epi, settings[si].miss_fraction);
          std::printf("  %-43s mean %7.1f mm  max %7.1f mm\n", label, mean_mm[si], max_mm[si]);
        }
      }
      std::fflush(stdout);
    }
  }
}

}  // namespace
}  // namespace swarmcap
