find_package(benchmark REQUIRED)
# Google Benchmark micro-benchmarks: bench/*_bench.cpp -> one executable, coseek_bench.
file(GLOB bench_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
if(bench_srcs)
  # The FMM grids of `coseek bench fmm` (apps/fmm_grids.cpp), built the same way here.
  add_executable(coseek_bench ${bench_srcs} ${PROJECT_SOURCE_DIR}/apps/fmm_grids.cpp)
  target_include_directories(coseek_bench PRIVATE ${PROJECT_SOURCE_DIR}/apps)
  target_compile_options(coseek_bench PRIVATE -Wall -Wextra -Wpedantic)
  target_link_libraries(coseek_bench PRIVATE coseek::sim coseek::robot coseek::datasets
    coseek::reasoning coseek::perception coseek::mapping coseek::geometry coseek::core
    benchmark::benchmark benchmark::benchmark_main)
  target_compile_definitions(coseek_bench PRIVATE COSEEK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
