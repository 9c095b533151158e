# Benchmarks: speed and memory figures, not tests (nothing here is added to ctest).
# Run them through tools/bench, or build/bench/synth_bench directly.
find_package(benchmark REQUIRED)

if(NOT CMAKE_BUILD_TYPE STREQUAL "Release")
  message(WARNING "bench: CMAKE_BUILD_TYPE is '${CMAKE_BUILD_TYPE}'; figures mean something only in Release")
endif()

add_executable(synth_bench synth_bench.cpp)
target_link_libraries(synth_bench PRIVATE taxidyn_synth taxidyn_run benchmark::benchmark)
# The full runs read configs/ from the source tree.
target_compile_definitions(synth_bench PRIVATE TAXIDYN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(kernels_bench kernels_bench.cpp)
target_link_libraries(kernels_bench PRIVATE taxidyn_config taxidyn_gear taxidyn_common benchmark::benchmark)
target_compile_definitions(kernels_bench PRIVATE TAXIDYN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
