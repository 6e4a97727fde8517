swarmcap_module(experiment DEPS track eval synth io body camera util LIBS nlohmann_json::nlohmann_json fmt::fmt)
# The runner finds scripts/plot_experiments.py in the source tree by default.
target_compile_definitions(swarmcap_experiment PRIVATE SWARMCAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
