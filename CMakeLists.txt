cmake_minimum_required(VERSION 3.22)
# C is required: Debian's PCL config pulls VTK, whose VTK::mpi target needs MPI::MPI_C.
project(coseek VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(COSEEK_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(COSEEK_BUILD_TESTS "Build the test suites" ON)
option(COSEEK_BUILD_BENCH "Build the benchmarks" ON)

if(COSEEK_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(CoseekDependencies)
include(CoseekModule)

# Modules, lowest first; dependencies point one way (docs/architecture.md).
add_subdirectory(core)
add_subdirectory(geometry)
add_subdirectory(mapping)
add_subdirectory(perception)
add_subdirectory(datasets)
add_subdirectory(reasoning)
add_subdirectory(robot)
add_subdirectory(sim)
add_subdirectory(apps)

if(COSEEK_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(COSEEK_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# Exported package: find_package(coseek) gives coseek::<module> targets.
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/coseekConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/coseekConfig.cmake
  INSTALL_DESTINATION lib/cmake/coseek)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/coseekConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(EXPORT coseekTargets NAMESPACE coseek:: DESTINATION lib/cmake/coseek)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/coseekConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/coseekConfigVersion.cmake
  cmake/CoseekDependencies.cmake
  DESTINATION lib/cmake/coseek)
install(DIRECTORY datasets/scenes DESTINATION share/coseek)
install(FILES config/default.yaml DESTINATION share/coseek)
install(PROGRAMS scripts/plot_experiment.py DESTINATION share/coseek/scripts)
export(EXPORT coseekTargets NAMESPACE coseek:: FILE ${CMAKE_CURRENT_BINARY_DIR}/coseekTargets.cmake)
