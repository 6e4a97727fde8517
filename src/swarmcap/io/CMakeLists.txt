swarmcap_module(io DEPS body camera geometry util LIBS nlohmann_json::nlohmann_json)
