cmake_minimum_required(VERSION 3.20)
project(taxidyn VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Link-time optimization in Release: the physics calls across stage libraries sit in
# the innermost loop (strut and tire laws, profile queries).
include(CheckIPOSupported)
check_ipo_supported(RESULT _ipo OUTPUT _ipo_msg LANGUAGES CXX)
if(_ipo)
  set(CMAKE_INTERPROCEDURAL_OPTIMIZATION_RELEASE ON)
  # GCC 12 reports false string-overflow warnings from libstdc++ at LTO link time.
  add_link_options($<$<CONFIG:Release>:-Wno-stringop-overflow> $<$<CONFIG:Release>:-Wno-restrict>)
endif()

option(TAXIDYN_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(TAXIDYN_BUILD_TESTS "Build the test suite" ON)
option(TAXIDYN_BUILD_BENCH "Build the benchmarks" ON)
option(TAXIDYN_FUZZ "Build the libFuzzer targets in tests/fuzz/ (needs clang)" OFF)

if(TAXIDYN_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
add_compile_options(-Wall -Wextra -Wpedantic)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3 REQUIRED)  # the binary modal format's JSON sidecar
# Spectra (header-only, Debian's libspectra-dev): shift-invert Lanczos for the lowest
# modes of large stick models, where a dense eigensolution of every DOF costs seconds.
find_package(spectra REQUIRED)
find_package(Threads REQUIRED)
# zlib: -o FILE.csv.gz streams gzip (engine/stream/csv_sink.cpp); deflate written here
# would be slower and less trusted than the library every gzip reader agrees with.
find_package(ZLIB REQUIRED)

# A static executable starts in a third of the time of one that loads eight shared
# libraries (~2.5 ms against ~8 ms here), which is most of a short run's CPU time in a
# batch of thousands. Then spdlog, fmt and toml++ are compiled in from their headers
# and FFTW is taken from its archive (Debian ships libfftw3.a).
option(TAXIDYN_STATIC "Link the taxidyn executable statically" ON)
if(TAXIDYN_SANITIZE OR TAXIDYN_FUZZ)
  set(TAXIDYN_STATIC OFF)  # sanitizer runtimes are shared; tests/fuzz/ compiles toml++ itself
endif()
if(TAXIDYN_STATIC)
  add_library(taxidyn_fftw3 INTERFACE)
  find_path(FFTW3_INCLUDE_DIR fftw3.h REQUIRED)
  find_library(FFTW3_ARCHIVE libfftw3.a REQUIRED)
  target_include_directories(taxidyn_fftw3 INTERFACE ${FFTW3_INCLUDE_DIR})
  target_link_libraries(taxidyn_fftw3 INTERFACE ${FFTW3_ARCHIVE})
  add_library(taxidyn_zlib INTERFACE)
  find_library(ZLIB_ARCHIVE libz.a REQUIRED)
  target_include_directories(taxidyn_zlib INTERFACE ${ZLIB_INCLUDE_DIRS})
  target_link_libraries(taxidyn_zlib INTERFACE ${ZLIB_ARCHIVE})
  add_library(taxidyn_spdlog INTERFACE)
  target_compile_definitions(taxidyn_spdlog INTERFACE SPDLOG_FMT_EXTERNAL)
  target_include_directories(taxidyn_spdlog INTERFACE
    $<TARGET_PROPERTY:spdlog::spdlog_header_only,INTERFACE_INCLUDE_DIRECTORIES>)
  target_link_libraries(taxidyn_spdlog INTERFACE fmt::fmt-header-only Threads::Threads)
  add_library(taxidyn_toml INTERFACE)
  target_include_directories(taxidyn_toml INTERFACE
    $<TARGET_PROPERTY:tomlplusplus::tomlplusplus,INTERFACE_INCLUDE_DIRECTORIES>)
  target_compile_definitions(taxidyn_toml INTERFACE TOML_HEADER_ONLY=1)
else()
  pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
  add_library(taxidyn_fftw3 ALIAS PkgConfig::FFTW3)
  add_library(taxidyn_zlib ALIAS ZLIB::ZLIB)
  add_library(taxidyn_spdlog ALIAS spdlog::spdlog)
  add_library(taxidyn_toml ALIAS tomlplusplus::tomlplusplus)
endif()

# One library per stage of the stream: config, model, time history, synthesis, loads, sinks.
function(taxidyn_stage name)
  file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/engine/${name}/*.cpp)
  if(_src)
    add_library(taxidyn_${name} STATIC ${_src})
    set(_scope PUBLIC)
  else()
    add_library(taxidyn_${name} INTERFACE)  # a stage with no sources yet
    set(_scope INTERFACE)
  endif()
  target_include_directories(taxidyn_${name} ${_scope} ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(taxidyn_${name} ${_scope} Eigen3::Eigen ${ARGN})
endfunction()

taxidyn_stage(common taxidyn_spdlog)
# The vector kernels give the same bits on every instruction set only if no FMA is
# contracted into them; -fno-trapping-math (no value changes: FP exception flags are
# never read) lets the compiler vectorize their selects.
set_source_files_properties(engine/common/vecmath.cpp PROPERTIES
  COMPILE_OPTIONS "-ffp-contract=off;-fno-trapping-math")
taxidyn_stage(structure taxidyn_common Spectra::Spectra)
taxidyn_stage(runway taxidyn_common)
# The ISO 8608 block kernel is built for AVX2 and the baseline: without FMA contraction
# both give the same bits, so a profile does not depend on the machine's instruction set.
set_source_files_properties(engine/runway/iso8608.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
taxidyn_stage(gear taxidyn_common)
taxidyn_stage(loads taxidyn_structure)
# The load maps' kernel is built for AVX2 and the baseline: without FMA contraction
# they give the same bits.
set_source_files_properties(engine/loads/load_recovery.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
taxidyn_stage(statics taxidyn_structure taxidyn_gear)
taxidyn_stage(timehist taxidyn_statics taxidyn_structure taxidyn_gear taxidyn_runway)
taxidyn_stage(stream taxidyn_common taxidyn_zlib taxidyn_fftw3)  # zlib: gzip output; FFTW: the Welch PSD
taxidyn_stage(synth taxidyn_stream taxidyn_fftw3)
# The recurrence's step works on four-double vectors, inlined within the file: none
# crosses a call boundary, so GCC's note on their ABI without AVX (-Wpsabi) does not apply.
# Its clones (x86-64-v4, AVX2, the baseline) give the same bits only without FMA contraction.
set_source_files_properties(engine/synth/synth.cpp PROPERTIES COMPILE_OPTIONS "-Wno-psabi;-ffp-contract=off")
# The higher modes' recurrence kernel and the in-interval response's sums are built for
# AVX2 and the baseline (same bits).
set_source_files_properties(engine/synth/higher_modes.cpp engine/synth/interval_response.cpp PROPERTIES
  COMPILE_OPTIONS "-ffp-contract=off")
# Readers of the FE solvers' files (CalculiX, Nastran) and of the neutral modal format.
taxidyn_stage(import taxidyn_structure taxidyn_toml nlohmann_json::nlohmann_json)
taxidyn_stage(config taxidyn_structure taxidyn_gear taxidyn_runway taxidyn_loads taxidyn_import taxidyn_toml)
taxidyn_stage(run taxidyn_config taxidyn_import taxidyn_statics taxidyn_timehist taxidyn_synth taxidyn_loads taxidyn_stream)
target_compile_definitions(taxidyn_run PRIVATE TAXIDYN_VERSION="${PROJECT_VERSION}")
# Sweeps: cases in worker processes or a Slurm job array; the table of peaks.
taxidyn_stage(sweep taxidyn_run taxidyn_config nlohmann_json::nlohmann_json)

add_executable(taxidyn apps/taxidyn/main.cpp)
target_link_libraries(taxidyn PRIVATE taxidyn_sweep taxidyn_run CLI11::CLI11 taxidyn_spdlog)
if(TAXIDYN_STATIC)
  target_link_options(taxidyn PRIVATE -static)
endif()

if(TAXIDYN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TAXIDYN_BUILD_BENCH)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tests/bench/CMakeLists.txt)
    add_subdirectory(tests/bench)  # build/tests/bench/
  endif()
endif()

# libFuzzer targets for the config loader and the profile reader (clang; see tests/fuzz/).
if(TAXIDYN_FUZZ)
  add_subdirectory(tests/fuzz)  # build-fuzz/tests/fuzz/
endif()
