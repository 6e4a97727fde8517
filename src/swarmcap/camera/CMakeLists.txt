swarmcap_module(camera DEPS geometry util LIBS nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus)
