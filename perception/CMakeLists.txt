coseek_add_module(perception
  PUBLIC_DEPS coseek::mapping
  PRIVATE_DEPS ${PCL_LIBRARIES} opencv_core opencv_imgproc opencv_imgcodecs CGAL::CGAL
               nlohmann_json::nlohmann_json yaml-cpp
  SYSTEM_INCLUDES ${PCL_INCLUDE_DIRS}
  DEFINITIONS ${PCL_DEFINITIONS})
