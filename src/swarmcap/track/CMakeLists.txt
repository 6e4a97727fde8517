swarmcap_module(track DEPS eval smooth synth likelihood optim io body camera geometry util LIBS nlohmann_json::nlohmann_json)
