coseek_add_module(datasets
  PUBLIC_DEPS coseek::perception coseek::mapping
  PRIVATE_DEPS ${PCL_LIBRARIES} opencv_core opencv_imgcodecs nlohmann_json::nlohmann_json yaml-cpp
  SYSTEM_INCLUDES ${PCL_INCLUDE_DIRS}
  DEFINITIONS ${PCL_DEFINITIONS})
