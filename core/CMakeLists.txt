coseek_add_module(core
  PUBLIC_DEPS nlohmann_json::nlohmann_json)
