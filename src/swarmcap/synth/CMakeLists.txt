swarmcap_module(synth DEPS optim io body camera geometry util LIBS nlohmann_json::nlohmann_json)
