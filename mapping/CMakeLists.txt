coseek_add_module(mapping
  PUBLIC_DEPS coseek::geometry octomap octomath
  PRIVATE_DEPS nlohmann_json::nlohmann_json yaml-cpp opencv_core opencv_imgproc opencv_imgcodecs fcl)
