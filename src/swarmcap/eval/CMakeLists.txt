swarmcap_module(eval DEPS io body camera geometry util LIBS nlohmann_json::nlohmann_json)
