coseek_add_module(sim
  PUBLIC_DEPS coseek::geometry coseek::mapping coseek::perception coseek::datasets coseek::reasoning
  PRIVATE_DEPS embree yaml-cpp nlohmann_json::nlohmann_json opencv_core opencv_imgproc
               opencv_imgcodecs TBB::tbb)
