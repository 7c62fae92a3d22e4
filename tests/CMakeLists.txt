find_package(GTest CONFIG REQUIRED)
include(GoogleTest)

# Tests read configs and committed results from SMCTUNE_SOURCE_DIR and write only below the
# build tree (SMCTUNE_TEST_OUTPUT_DIR), never into results/.
set(SMCTUNE_TEST_DEFINITIONS
  SMCTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SMCTUNE_TEST_OUTPUT_DIR="${CMAKE_CURRENT_BINARY_DIR}/output"
  SMCTUNE_BINARY="$<TARGET_FILE:smctune>")

# Helpers: smctune_test_util (configs, paper runs; the config layer) and smctune_test_cli (the
# command line in-process). Each test links the lowest target it needs.
add_library(smctune_test_util STATIC test_util.cc)
target_include_directories(smctune_test_util PUBLIC ${PROJECT_SOURCE_DIR})  # "tests/..."
target_link_libraries(smctune_test_util PUBLIC smctune_config GTest::gtest GTest::gmock)
target_compile_definitions(smctune_test_util PUBLIC ${SMCTUNE_TEST_DEFINITIONS})
smctune_set_warnings(smctune_test_util)
add_library(smctune_test_cli STATIC cli_util.cc)
target_link_libraries(smctune_test_cli PUBLIC smctune_test_util smctune_cli)
smctune_set_warnings(smctune_test_cli)

# Per-test timeout: instrumented builds (tests/sanitize/run) run 2-10x slower.
if(SMCTUNE_SANITIZE)
  set(SMCTUNE_TEST_TIMEOUT 3000)
else()
  set(SMCTUNE_TEST_TIMEOUT 300)
endif()

# One executable per unit test file: smctune_add_test(NAME SOURCE [LINK target...] [LABELS l...]).
# LINK defaults to smctune_test_util. Labels: "slow" (the optimum-quality regression, skipped by
# `ctest -LE slow`), "process" (spawns smctune and signals it or waits for its files: the
# tests that depend on process scheduling; `ctest -L process` runs them alone).
function(smctune_add_test name source)
  cmake_parse_arguments(arg "" "TIMEOUT" "LINK;LABELS" ${ARGN})
  if(NOT arg_TIMEOUT)
    set(arg_TIMEOUT ${SMCTUNE_TEST_TIMEOUT})
  endif()
  if(NOT arg_LINK)
    set(arg_LINK smctune_test_util)
  endif()
  add_executable(${name} ${source})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE ${SMCTUNE_TEST_DEFINITIONS})
  target_link_libraries(${name} PRIVATE ${arg_LINK} GTest::gtest GTest::gmock GTest::gtest_main)
  smctune_set_warnings(${name})
  # Native plant files compile into the build tree's cache, never the user's (~/.cache/smctune).
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${arg_TIMEOUT}
                       ENVIRONMENT "SMCTUNE_CACHE_DIR=${CMAKE_BINARY_DIR}/native-cache"
                       LABELS "${arg_LABELS}")
endfunction()

smctune_add_test(docs_test docs/docs_test.cc)
smctune_add_test(violations_test core/violations_test.cc LINK smctune_core)
smctune_add_test(enum_names_test core/enum_names_test.cc LINK smctune_core)
smctune_add_test(signed_power_test core/signed_power_test.cc LINK smctune_core)
smctune_add_test(parallel_test core/parallel_test.cc LINK smctune_core)
smctune_add_test(atomic_file_test core/atomic_file_test.cc)
smctune_add_test(expression_test core/expression_test.cc LINK smctune_core)
smctune_add_test(reference_test model/reference_test.cc)
smctune_add_test(intsmc_test controllers/intsmc_test.cc)
smctune_add_test(ntsmc_test controllers/ntsmc_test.cc)
smctune_add_test(baselines_test controllers/baselines_test.cc)
smctune_add_test(pid_test controllers/pid_test.cc)
smctune_add_test(controller_conformance_test controllers/controller_conformance_test.cc
                 LINK smctune_controllers)
smctune_add_test(plant_conformance_test problems/plant_conformance_test.cc)
smctune_add_test(robot_2dof_test problems/robot_2dof_test.cc)
smctune_add_test(hydraulic_axis_test problems/hydraulic_axis_test.cc)
smctune_add_test(declarative_plant_test problems/declarative_plant_test.cc)
smctune_add_test(plant_file_test problems/plant_file_test.cc LINK smctune_test_cli)
smctune_add_test(closed_loop_test sim/closed_loop_test.cc)
smctune_add_test(simulate_test sim/simulate_test.cc)
smctune_add_test(vector_kernels_test sim/vector_kernels_test.cc
                 LINK smctune_sim SUNDIALS::nvecserial)
set_source_files_properties(sim/vector_kernels_test.cc PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
smctune_add_test(oracle_test sim/oracle_test.cc)
smctune_add_test(convergence_test sim/convergence_test.cc)
smctune_add_test(acceptance_test sim/acceptance_test.cc)
smctune_add_test(global_search_test optim/global_search_test.cc LINK smctune_optim)
smctune_add_test(local_refine_test optim/local_refine_test.cc LINK smctune_optim)
smctune_add_test(sensitivity_test optim/sensitivity_test.cc LINK smctune_optim)
smctune_add_test(metrics_test objective/metrics_test.cc)
smctune_add_test(robust_objective_test objective/robust_objective_test.cc)
smctune_add_test(gain_set_run_test config/gain_set_run_test.cc LINK smctune_test_cli)
smctune_add_test(key_reader_test config/key_reader_test.cc)
smctune_add_test(accuracy_guard_test tuning/accuracy_guard_test.cc)
smctune_add_test(adversary_test tuning/adversary_test.cc)
smctune_add_test(tuning_problem_test tuning/tuning_problem_test.cc)
smctune_add_test(pareto_test tuning/pareto_test.cc)
smctune_add_test(tune_test tuning/tune_test.cc LINK smctune_test_cli)
smctune_add_test(search_space_test tuning/search_space_test.cc)
smctune_add_test(seed_study_test tuning/seed_study_test.cc LINK smctune_test_cli)
add_dependencies(tune_test smctune)
smctune_add_test(trajectory_csv_test report/trajectory_csv_test.cc)
smctune_add_test(validate_test report/validate_test.cc)
smctune_add_test(gnuplot_test report/gnuplot_test.cc)
smctune_add_test(json_io_test report/json_io_test.cc)
smctune_add_test(html_test report/html_test.cc)
smctune_add_test(report_test report/report_test.cc LINK smctune_test_cli)
smctune_add_test(cli_test cli/cli_test.cc LINK smctune_test_cli)
smctune_add_test(kill_test cli/kill_test.cc LABELS process)
add_dependencies(kill_test smctune)
# Four interrupted and resumed tunes in one test (about 90 s alone, 150 s beside the suite).
smctune_add_test(resume_test cli/resume_test.cc TIMEOUT 900 LABELS process)
add_dependencies(resume_test smctune)
# Kills at 12 points and 20 damaged journals, each resumed (about a minute on 2 cores).
smctune_add_test(fault_campaign_test cli/fault_campaign_test.cc TIMEOUT 900 LABELS process)
add_dependencies(fault_campaign_test smctune)
smctune_add_test(concurrent_tune_test cli/concurrent_tune_test.cc LABELS process)
add_dependencies(concurrent_tune_test smctune)
smctune_add_test(journal_file_test report/journal_file_test.cc)
smctune_add_test(tuning_regression_test regression/tuning_regression_test.cc LINK smctune_test_cli
                 LABELS slow)

# The installed package, used by a separate project (find_package(smctune)). Not in sanitizer
# or fuzzer builds: their static libraries need the instrumentation's runtime, which a plain
# consumer does not link.
if(NOT SMCTUNE_SANITIZE AND NOT SMCTUNE_FUZZ)
  add_test(NAME consumer_test
           COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                   -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/output/consumer
                   "-DPYTHON=$<$<BOOL:${SMCTUNE_PYTHON_MODULE}>:${Python_EXECUTABLE}>"
                   "-DPYTHON_DIR=${SMCTUNE_PYTHON_DIR}"
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.cmake)
  set_tests_properties(consumer_test PROPERTIES TIMEOUT 600 LABELS install)
endif()

# Fuzz targets (tests/fuzz). Every build replays each target's seed corpus and the inputs of past
# findings (tests/fuzz/regressions/) without libFuzzer; SMCTUNE_FUZZ=ON (clang) also builds the
# fuzzers themselves, run by tests/fuzz/run.
foreach(target config plant_file gains_json)
  add_executable(fuzz_replay_${target} fuzz/replay_main.cc fuzz/${target}_fuzzer.cc)
  target_include_directories(fuzz_replay_${target} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(fuzz_replay_${target} PRIVATE smctune_config)
  target_compile_definitions(fuzz_replay_${target} PRIVATE SMCTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  smctune_set_warnings(fuzz_replay_${target})
  add_test(NAME fuzz_replay_${target}
           COMMAND fuzz_replay_${target} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/${target}
                   ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/regressions/${target})
  set_tests_properties(fuzz_replay_${target} PROPERTIES TIMEOUT ${SMCTUNE_TEST_TIMEOUT})
  if(SMCTUNE_FUZZ)
    add_executable(fuzz_${target} fuzz/${target}_fuzzer.cc)
    target_include_directories(fuzz_${target} PRIVATE ${PROJECT_SOURCE_DIR})
    target_link_libraries(fuzz_${target} PRIVATE smctune_config)
    target_compile_definitions(fuzz_${target} PRIVATE SMCTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()

# The Python module's tests (pytest, Debian's python3-pytest), against the command line.
if(SMCTUNE_PYTHON_MODULE)
  execute_process(COMMAND ${Python_EXECUTABLE} -c "import pytest, numpy"
                  RESULT_VARIABLE smctune_pytest_missing OUTPUT_QUIET ERROR_QUIET)
  if(smctune_pytest_missing)
    message(STATUS "smctune: the Python tests need python3-pytest and python3-numpy")
  else()
    add_test(NAME python_test
             COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
                     ${CMAKE_CURRENT_SOURCE_DIR}/python)
    set_tests_properties(python_test PROPERTIES
      TIMEOUT 600
      ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;SMCTUNE_SOURCE_DIR=${PROJECT_SOURCE_DIR};SMCTUNE_BIN=$<TARGET_FILE:smctune>")
  endif()
endif()

