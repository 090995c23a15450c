find_package(GTest REQUIRED)
include(GoogleTest)
# Real captures shared by developers and CI; tests skip with a message where they are absent.
set(COSEEK_REAL_DATA_DEFAULT "${PROJECT_SOURCE_DIR}/../shared/datasets/real")

# One gtest executable per folder: tests/<suite>/*_test.cpp -> coseek_<suite>_tests.
file(GLOB suites LIST_DIRECTORIES true CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(suite ${suites})
  if(NOT IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${suite})
    continue()
  endif()
  file(GLOB test_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${suite}/*_test.cpp)
  if(NOT test_srcs)
    continue()
  endif()
  set(exe coseek_${suite}_tests)
  add_executable(${exe} ${test_srcs} ${CMAKE_CURRENT_SOURCE_DIR}/support/per_process_tmp.cpp)
  target_compile_options(${exe} PRIVATE -Wall -Wextra -Wpedantic)
  target_include_directories(${exe} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  # The robot's parts with invariants of their own are tested through its private headers.
  if(suite STREQUAL "robot")
    target_include_directories(${exe} PRIVATE ${PROJECT_SOURCE_DIR}/robot/src)
  endif()
  # The robot suite runs the robot on recorded data, as behind a real robot's drivers: it links
  # everything but the simulator (it may run the coseek executable to record a sequence).
  if(suite STREQUAL "robot" OR suite STREQUAL "core")
    set(modules coseek::robot coseek::datasets)
  else()
    set(modules coseek::sim coseek::robot coseek::datasets)
  endif()
  target_link_libraries(${exe} PRIVATE ${modules} coseek::reasoning coseek::perception
    coseek::mapping coseek::geometry coseek::core GTest::gtest GTest::gmock GTest::gtest_main
    nlohmann_json::nlohmann_json yaml-cpp opencv_core opencv_imgcodecs ${PCL_LIBRARIES})
  # Tests may check outputs with OpenCV (PNG) and PCL (clouds) directly.
  target_include_directories(${exe} SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_compile_definitions(${exe} PRIVATE
    COSEEK_BIN="$<TARGET_FILE:coseek>"
    COSEEK_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    COSEEK_REAL_DATA_DEFAULT="${COSEEK_REAL_DATA_DEFAULT}")
  add_dependencies(${exe} coseek)
  gtest_discover_tests(${exe} DISCOVERY_TIMEOUT 120
    PROPERTIES ENVIRONMENT "COSEEK_TEST_TMP=${CMAKE_BINARY_DIR}/test_tmp")
endforeach()
