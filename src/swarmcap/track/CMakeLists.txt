swarmcap_module(track DEPS eval synth likelihood optim io body camera geometry util LIBS nlohmann_json::nlohmann_json)
