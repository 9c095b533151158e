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

if(TAXIDYN_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
add_compile_options(-Wall -Wextra -Wpedantic)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)

# One library per stage of the stream (see ../shared/design/architecture.md).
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

taxidyn_stage(common spdlog::spdlog)
taxidyn_stage(structure taxidyn_common)
taxidyn_stage(runway taxidyn_common)
taxidyn_stage(gear taxidyn_common)
taxidyn_stage(loads taxidyn_structure)
taxidyn_stage(timehist taxidyn_structure taxidyn_gear taxidyn_runway)
taxidyn_stage(stream taxidyn_common)
taxidyn_stage(synth taxidyn_stream PkgConfig::FFTW3)
taxidyn_stage(config taxidyn_structure taxidyn_gear taxidyn_runway taxidyn_loads tomlplusplus::tomlplusplus)
taxidyn_stage(run taxidyn_config taxidyn_timehist taxidyn_synth taxidyn_loads taxidyn_stream)

add_executable(taxidyn apps/taxidyn/main.cpp)
target_link_libraries(taxidyn PRIVATE taxidyn_run CLI11::CLI11 spdlog::spdlog)

if(TAXIDYN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TAXIDYN_BUILD_BENCH)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
    add_subdirectory(bench)
  endif()
endif()

# libFuzzer targets for the config loader and the profile reader (clang; see fuzz/).
option(TAXIDYN_FUZZ "Build the libFuzzer targets in fuzz/ (needs clang)" OFF)
if(TAXIDYN_FUZZ)
  add_subdirectory(fuzz)
endif()
