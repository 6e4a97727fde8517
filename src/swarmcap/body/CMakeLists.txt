swarmcap_module(body DEPS geometry util LIBS nlohmann_json::nlohmann_json)
