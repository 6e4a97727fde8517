swarmcap_module(util LIBS fmt::fmt nlohmann_json::nlohmann_json)
