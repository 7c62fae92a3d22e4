find_package(GTest CONFIG REQUIRED)
include(GoogleTest)

# Tests read configs and committed results from SMCTUNE_SOURCE_DIR and write only below the
# build tree (SMCTUNE_TEST_OUTPUT_DIR), never into results/.
set(SMCTUNE_TEST_DEFINITIONS
  SMCTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SMCTUNE_TEST_OUTPUT_DIR="${CMAKE_CURRENT_BINARY_DIR}/output"
  SMCTUNE_BINARY="$<TARGET_FILE:smctune>")

add_library(smctune_test_util STATIC test_util.cc)
target_link_libraries(smctune_test_util PUBLIC smctune_cli GTest::gtest GTest::gmock
                      nlohmann_json::nlohmann_json)
target_compile_definitions(smctune_test_util PUBLIC ${SMCTUNE_TEST_DEFINITIONS})
smctune_set_warnings(smctune_test_util)

# One executable per unit test file.
function(smctune_add_test name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE smctune_test_util GTest::gtest_main)
  smctune_set_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

smctune_add_test(violations_test core/violations_test.cc)
smctune_add_test(signed_power_test core/signed_power_test.cc)
smctune_add_test(atomic_file_test core/atomic_file_test.cc)
smctune_add_test(reference_test model/reference_test.cc)
smctune_add_test(plant_conformance_test problems/plant_conformance_test.cc)
smctune_add_test(robot_2dof_test problems/robot_2dof_test.cc)
smctune_add_test(hydraulic_axis_test problems/hydraulic_axis_test.cc)
smctune_add_test(intsmc_test controllers/intsmc_test.cc)
smctune_add_test(ntsmc_test controllers/ntsmc_test.cc)
smctune_add_test(closed_loop_test sim/closed_loop_test.cc)
smctune_add_test(simulate_test sim/simulate_test.cc)
smctune_add_test(oracle_test sim/oracle_test.cc)
smctune_add_test(convergence_test sim/convergence_test.cc)
smctune_add_test(acceptance_test sim/acceptance_test.cc)
smctune_add_test(metrics_test objective/metrics_test.cc)
smctune_add_test(trajectory_csv_test report/trajectory_csv_test.cc)
smctune_add_test(validate_test report/validate_test.cc)
smctune_add_test(cli_test cli/cli_test.cc)
smctune_add_test(global_search_test optim/global_search_test.cc)
smctune_add_test(local_refine_test optim/local_refine_test.cc)
smctune_add_test(robust_objective_test objective/robust_objective_test.cc)
smctune_add_test(tune_test cli/tune_test.cc)
add_dependencies(tune_test smctune)
smctune_add_test(tuning_regression_test regression/tuning_regression_test.cc)
smctune_add_test(sensitivity_test optim/sensitivity_test.cc)
smctune_add_test(gnuplot_test report/gnuplot_test.cc)
smctune_add_test(json_io_test report/json_io_test.cc)
smctune_add_test(report_test cli/report_test.cc)
smctune_add_test(plant_file_test cli/plant_file_test.cc)
smctune_add_test(expression_test core/expression_test.cc)
smctune_add_test(declarative_plant_test problems/declarative_plant_test.cc)
