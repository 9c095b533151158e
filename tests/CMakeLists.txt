find_package(GTest REQUIRED)
include(GoogleTest)

set(TAXIDYN_TEST_TMPDIR ${CMAKE_BINARY_DIR}/test-tmp)
file(MAKE_DIRECTORY ${TAXIDYN_TEST_TMPDIR})

# One test executable for every stage's tests (tests/<stage>/*_test.cpp): in Release
# each executable's link-time optimization compiles again all the engine code it uses,
# and with one executable per stage those twelve links were a third of a Release
# build's CPU (346 s; test_run's link alone 55 s). ctest runs each test in a
# process of its own, as before.
file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*_test.cpp)
# The counting operator new (support/alloc_counter.cpp) is defined once, for all.
add_executable(taxidyn_tests ${_src} support/alloc_counter.cpp)
target_link_libraries(taxidyn_tests PRIVATE taxidyn_sweep taxidyn_run taxidyn_fftw3  # FFTW: the ISO 8608 test's Welch estimate
                      nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
target_include_directories(taxidyn_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
  ${PROJECT_SOURCE_DIR}/engine/runway   # iso8608.hpp, sampled_table.hpp
  ${PROJECT_SOURCE_DIR}/engine/config)  # toml_guard.hpp
target_compile_definitions(taxidyn_tests PRIVATE
  TAXIDYN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  TAXIDYN_BINARY="$<TARGET_FILE:taxidyn>")
add_dependencies(taxidyn_tests taxidyn)  # the command-line tests run it
# Scratch directories (::testing::TempDir()) under this build tree, not /tmp: two
# build trees (worktrees) testing at once would otherwise share, empty and remove
# each other's (support/cli_helpers.hpp scratchDir names them by test only).
gtest_discover_tests(taxidyn_tests DISCOVERY_TIMEOUT 120
  PROPERTIES TIMEOUT 900 ENVIRONMENT "TEST_TMPDIR=${TAXIDYN_TEST_TMPDIR}")

# The verification study's reduced set (tools/study --quick): asserts the source study's
# claims that must keep holding; writes its report to the build tree, never to docs/.
add_test(NAME study_quick
  COMMAND ${PROJECT_SOURCE_DIR}/tools/study --quick --which beam --taxidyn $<TARGET_FILE:taxidyn>
          --out ${CMAKE_BINARY_DIR}/study-quick)
set_tests_properties(study_quick PROPERTIES TIMEOUT 900)

# The fighter-class study's reduced set (tools/study --quick --which fighter, that is
# tools/fighter-study --quick): 4 s runs, asserts the strut-force, fs-terms and
# mode-convergence claims; writes to the build tree, never to docs/. (tools/study
# --quick runs both; CTest runs them as two tests, in parallel.)
add_test(NAME fighter_study_quick
  COMMAND ${PROJECT_SOURCE_DIR}/tools/study --quick --which fighter --taxidyn $<TARGET_FILE:taxidyn>
          --out ${CMAKE_BINARY_DIR}/fighter-study-quick)
set_tests_properties(fighter_study_quick PROPERTIES TIMEOUT 120)

# A single-node Slurm cluster of the test's own (tests/slurm/cluster.sh: munged,
# slurmctld, slurmd, everything inside a scratch directory): a 6-task job array through
# sbatch writes one file per task, all COMPLETED with ExitCode 0:0, and a job depending
# on it runs after; the cluster is stopped and the scratch removed. Skipped (77) without
# root or the packages of tools/setup.sh. RESOURCE_LOCK slurm: one Slurm test at a time.
add_test(NAME slurm_smoke COMMAND ${PROJECT_SOURCE_DIR}/tests/slurm/smoke.sh)
set_tests_properties(slurm_smoke PROPERTIES
  SKIP_RETURN_CODE 77 TIMEOUT 180 RESOURCE_LOCK slurm LABELS slurm)

# taxidyn sweep through the suite's own Slurm cluster: a 20-case sweep, local and as a
# job array, byte-identical tables and cases; the re-submitted complete sweep runs zero
# cases. Skipped (77) as slurm_smoke is.
add_test(NAME slurm_sweep COMMAND ${PROJECT_SOURCE_DIR}/tests/slurm/sweep.sh $<TARGET_FILE:taxidyn>)
set_tests_properties(slurm_sweep PROPERTIES
  SKIP_RETURN_CODE 77 TIMEOUT 400 RESOURCE_LOCK slurm LABELS slurm)
