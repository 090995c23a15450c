# The coseek executable: one source file per subcommand, each registers itself (apps/cli.hpp).
file(GLOB app_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(coseek ${app_srcs})
target_compile_options(coseek PRIVATE -Wall -Wextra -Wpedantic)
target_include_directories(coseek PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coseek PRIVATE coseek::sim coseek::robot coseek::datasets coseek::reasoning
  coseek::perception coseek::mapping coseek::geometry coseek::core CLI11::CLI11
  nlohmann_json::nlohmann_json yaml-cpp TBB::tbb)
target_compile_definitions(coseek PRIVATE
  COSEEK_SOURCE_SCENES_DIR="${PROJECT_SOURCE_DIR}/datasets/scenes"
  COSEEK_INSTALL_SCENES_DIR="${CMAKE_INSTALL_PREFIX}/share/coseek/scenes")
install(TARGETS coseek RUNTIME DESTINATION bin)
