coseek_add_module(reasoning
  PUBLIC_DEPS coseek::geometry coseek::mapping coseek::perception
  PRIVATE_DEPS nlohmann_json::nlohmann_json yaml-cpp)
