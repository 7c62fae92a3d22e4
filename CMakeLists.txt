cmake_minimum_required(VERSION 3.20)
project(smctune VERSION 0.1.0 LANGUAGES CXX)

option(SMCTUNE_WARNINGS_AS_ERRORS "Treat compiler warnings as errors" OFF)
option(SMCTUNE_BUILD_BENCHMARKS "Build the smctune_bench target (needs libbenchmark-dev)" ON)
option(SMCTUNE_FUZZ "Build the libFuzzer targets of tests/fuzz (needs clang)" OFF)
option(SMCTUNE_PYTHON "Build the Python module where pybind11-dev and python3-dev are found" ON)
set(SMCTUNE_SANITIZE "" CACHE STRING
    "Sanitizers for every target, e.g. address,undefined or thread (see tests/sanitize/run)")
include(CTest)
include(GNUInstallDirs)

# Sanitizer and fuzzer builds instrument every target alike (tests/sanitize/run, tests/fuzz/run).
if(SMCTUNE_SANITIZE)
  add_compile_options(-fsanitize=${SMCTUNE_SANITIZE} -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${SMCTUNE_SANITIZE})
endif()
if(SMCTUNE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SMCTUNE_FUZZ needs clang (CXX=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# --- Dependencies (see README: all from Debian 12 packages) -------------------------------
find_package(Eigen3 3.3 CONFIG REQUIRED)
# SUNDIALS: no version in find_package, its version file rejects other majors.
find_package(SUNDIALS CONFIG REQUIRED COMPONENTS cvode arkode nvecserial sunmatrixdense sunlinsoldense)
if(SUNDIALS_VERSION AND NOT SUNDIALS_VERSION VERSION_GREATER_EQUAL 6.0)
  message(FATAL_ERROR "smctune needs SUNDIALS 6.x (found ${SUNDIALS_VERSION})")
endif()
# NLopt: the C++ build (nlopt_cxx) by its pinned path first; a bare search finds the C build.
find_package(NLopt CONFIG QUIET
             PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/nlopt_cxx NO_DEFAULT_PATH)
if(NOT TARGET NLopt::nlopt_cxx)
  find_package(NLopt CONFIG REQUIRED)
endif()
find_package(Ceres CONFIG REQUIRED)
find_package(Boost 1.71 CONFIG REQUIRED COMPONENTS program_options)
find_package(nlohmann_json 3.2 CONFIG REQUIRED)
find_package(muparser CONFIG REQUIRED)  # plant-file expressions (src/smctune/core/expression.cc only)
find_package(Threads REQUIRED)
if(TARGET NLopt::nlopt_cxx)
  set(SMCTUNE_NLOPT_TARGET NLopt::nlopt_cxx)
else()
  set(SMCTUNE_NLOPT_TARGET NLopt::nlopt)
endif()

function(smctune_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                         -Wno-missing-field-initializers)
  if(SMCTUNE_WARNINGS_AS_ERRORS)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# --- The library: one static target per layer ---------------------------------------------------
# Layers, each allowed to see only those below it (an arrow: "may include"):
#   core <- model <- controllers, problems, sim;  core <- optim;  sim, optim <- objective
#   objective, problems, controllers <- tuning <- report <- config <- cli
# Enforced by the include paths: headers are included as "smctune/<layer>/x.h", and each layer's
# include root (build/layers/<layer>/smctune/) holds links to its own folder and the folders of
# the layers it may see, nothing else. A lower layer including a higher one fails to compile.
# Each third-party library is PRIVATE to the one layer that uses it.
set(SMCTUNE_LAYER_ROOT "${CMAKE_CURRENT_BINARY_DIR}/layers")
set(SMCTUNE_LAYERS "")
function(smctune_layer layer)
  cmake_parse_arguments(arg "" "" "SOURCES;SEES;DEPENDS;PRIVATE" ${ARGN})
  set(target smctune_${layer})
  set(folder src/smctune/${layer})
  list(TRANSFORM arg_SOURCES PREPEND "${folder}/")
  add_library(${target} STATIC ${arg_SOURCES})
  add_library(smctune::${layer} ALIAS ${target})
  set(root "${SMCTUNE_LAYER_ROOT}/${layer}")
  file(MAKE_DIRECTORY "${root}/smctune")
  file(CREATE_LINK "${PROJECT_SOURCE_DIR}/${folder}" "${root}/smctune/${layer}" SYMBOLIC)
  target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${root}>
                                              $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_features(${target} PUBLIC cxx_std_17)
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${layer} POSITION_INDEPENDENT_CODE ON)
  target_link_libraries(${target} PUBLIC ${arg_DEPENDS} PRIVATE ${arg_PRIVATE})
  smctune_set_warnings(${target})
  set_property(GLOBAL APPEND PROPERTY SMCTUNE_LAYER_TARGETS ${target})
  set_property(GLOBAL APPEND PROPERTY SMCTUNE_LAYER_FOLDERS "${layer}=${folder}")
endfunction()

smctune_layer(core
  SOURCES atomic_file.cc expression.cc ini_file.cc native_library.cc parallel.cc param_spec.cc
          subprocess.cc violations.cc
  DEPENDS Eigen3::Eigen Threads::Threads
  PRIVATE muparser::muparser Boost::program_options ${CMAKE_DL_LIBS})
# Native plant files compile generated C++ with the compiler smctune was built with (or $SMCTUNE_CXX).
set_source_files_properties(src/smctune/core/native_library.cc PROPERTIES
  COMPILE_DEFINITIONS "SMCTUNE_CXX_COMPILER=\"${CMAKE_CXX_COMPILER}\"")
smctune_layer(model
  SOURCES controller.cc plant.cc plant_entry.cc reference.cc
  DEPENDS smctune_core)
smctune_layer(controllers
  SOURCES baselines.cc controller_table.cc intsmc.cc pid.cc ntsmc.cc
  DEPENDS smctune_model)
smctune_layer(problems
  SOURCES declarative_plant.cc hydraulic_axis.cc plant_check.cc plant_file.cc plant_table.cc
          robot_2dof.cc
  DEPENDS smctune_model)
smctune_layer(sim
  SOURCES closed_loop.cc simulation_options.cc simulate.cc
  DEPENDS smctune_model
  PRIVATE SUNDIALS::cvode SUNDIALS::arkode SUNDIALS::nvecserial SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense)
# The vector kernels (sim/vector_kernels.h) repeat SUNDIALS' rounding only
# without fused multiply-adds; GCC contracts none without FMA target flags, this says so.
set_source_files_properties(src/smctune/sim/simulate.cc PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
smctune_layer(optim
  SOURCES global_search.cc local_refine.cc sensitivity.cc
  DEPENDS smctune_core
  PRIVATE ${SMCTUNE_NLOPT_TARGET} Ceres::ceres)
smctune_layer(objective
  SOURCES metrics.cc robust_objective.cc
  DEPENDS smctune_sim smctune_optim Threads::Threads)
smctune_layer(tuning
  SOURCES accuracy_guard.cc adversary.cc pareto.cc scenario_set.cc search_space.cc seed_study.cc
          tune.cc tuning_problem.cc
  DEPENDS smctune_objective smctune_problems smctune_controllers)
smctune_layer(report
  SOURCES findings.cc figures.cc gnuplot.cc html.cc journal_file.cc json_io.cc markdown.cc
          report_data.cc trajectory_csv.cc validate.cc
  DEPENDS smctune_tuning
  PRIVATE nlohmann_json::nlohmann_json Boost::headers)
smctune_layer(config
  SOURCES data_files.cc gain_set_run.cc key_reader.cc run_config.cc tune_config.cc
          validation_runs.cc
  DEPENDS smctune_report)
# Where the shipped configs and plant files are found by name (data_files.h).
set_source_files_properties(src/smctune/config/data_files.cc PROPERTIES COMPILE_DEFINITIONS
  "SMCTUNE_INSTALL_DATA_DIR=\"${CMAKE_INSTALL_FULL_DATADIR}/smctune\";SMCTUNE_SOURCE_DATA_DIR=\"${PROJECT_SOURCE_DIR}\"")

# The whole library as one target (what find_package(smctune) consumers link).
add_library(smctune_lib INTERFACE)
add_library(smctune::smctune ALIAS smctune_lib)
set_target_properties(smctune_lib PROPERTIES EXPORT_NAME smctune)
target_link_libraries(smctune_lib INTERFACE smctune_config)

# --- The command-line application (Boost.Program_options parses argv only here) -------------
smctune_layer(cli
  SOURCES cli.cc check_plant_command.cc list_command.cc progress.cc report_command.cc
          seed_study_command.cc simulate_command.cc stop_signals.cc tune_command.cc
          validate_command.cc
  DEPENDS smctune_config
  PRIVATE Boost::program_options)

add_executable(smctune src/smctune/cli/main.cc)
target_link_libraries(smctune PRIVATE smctune_cli)
set_target_properties(smctune PROPERTIES INSTALL_RPATH_USE_LINK_PATH OFF)
smctune_set_warnings(smctune)

# --- The Python module `smctune` (pybind11 is used only in src/python/smctune_module.cc) ------
# Debian's interpreter (its numpy and pytest), not one an environment manager put first on PATH.
if(SMCTUNE_PYTHON)
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)
  endif()
  set(PYBIND11_FINDPYTHON ON)
  find_package(Python COMPONENTS Interpreter Development.Module QUIET)
  find_package(pybind11 CONFIG QUIET)
endif()
if(SMCTUNE_PYTHON AND pybind11_FOUND AND Python_FOUND)
  pybind11_add_module(smctune_python MODULE src/python/smctune_module.cc)
  target_link_libraries(smctune_python PRIVATE smctune_cli)
  # The module is `smctune`, importable from build/python (tests) and installed into the
  # prefix's site-packages (docs/python.md).
  set_target_properties(smctune_python PROPERTIES OUTPUT_NAME smctune
                        LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/python)
  smctune_set_warnings(smctune_python)
  set(SMCTUNE_PYTHON_DIR
      ${CMAKE_INSTALL_LIBDIR}/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages)
  install(TARGETS smctune_python LIBRARY DESTINATION ${SMCTUNE_PYTHON_DIR})
  set(SMCTUNE_PYTHON_MODULE ON)
  message(STATUS "smctune: the Python module (${Python_EXECUTABLE}, pybind11 ${pybind11_VERSION})")
else()
  set(SMCTUNE_PYTHON_MODULE OFF)
  message(STATUS "smctune: no Python module (install pybind11-dev python3-dev)")
endif()

# --- Installation: the executable, the library layers, their headers under smctune/<layer>/,
# and the CMake package exporting smctune::smctune --------------------------------------------
include(CMakePackageConfigHelpers)
get_property(smctune_layer_targets GLOBAL PROPERTY SMCTUNE_LAYER_TARGETS)
list(REMOVE_ITEM smctune_layer_targets smctune_cli)
install(TARGETS ${smctune_layer_targets} smctune_lib EXPORT smctuneTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS smctune RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The shipped configs and plant files, in the repository's layout (a config names its plant file
# as ../problems/NAME.plant.ini), found by name from any folder (src/smctune/config/data_files.h).
install(DIRECTORY configs/ DESTINATION ${CMAKE_INSTALL_DATADIR}/smctune/configs
        FILES_MATCHING PATTERN "*.ini")
install(DIRECTORY problems/ DESTINATION ${CMAKE_INSTALL_DATADIR}/smctune/problems
        FILES_MATCHING PATTERN "*.plant.ini" PATTERN "README.md")
get_property(smctune_layer_folders GLOBAL PROPERTY SMCTUNE_LAYER_FOLDERS)
foreach(pair IN LISTS smctune_layer_folders)
  string(REPLACE "=" ";" pair "${pair}")
  list(GET pair 0 layer)
  list(GET pair 1 folder)
  if(NOT layer STREQUAL "cli")
    install(DIRECTORY ${folder}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/smctune/${layer}
            FILES_MATCHING PATTERN "*.h")
  endif()
endforeach()
set(SMCTUNE_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/smctune)
install(EXPORT smctuneTargets NAMESPACE smctune:: DESTINATION ${SMCTUNE_CMAKE_DIR})
configure_package_config_file(src/cmake/smctuneConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/smctuneConfig.cmake INSTALL_DESTINATION ${SMCTUNE_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/smctuneConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/smctuneConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/smctuneConfigVersion.cmake
        DESTINATION ${SMCTUNE_CMAKE_DIR})

if(BUILD_TESTING)
  add_subdirectory(tests)
endif()

if(SMCTUNE_BUILD_BENCHMARKS)
  find_package(benchmark CONFIG REQUIRED)
  add_executable(smctune_bench tests/bench/smctune_bench.cc)
  target_link_libraries(smctune_bench PRIVATE smctune_cli benchmark::benchmark)
  target_compile_definitions(smctune_bench PRIVATE SMCTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  smctune_set_warnings(smctune_bench)
  # The sample-efficiency study against CMA-ES and PSO: pagmo (libpagmo-dev) is a benchmark-only
  # dependency, and the study is not built without it.
  find_package(pagmo CONFIG QUIET)
  if(pagmo_FOUND)
    add_executable(smctune_sample_efficiency tests/bench/sample_efficiency.cc)
    target_link_libraries(smctune_sample_efficiency PRIVATE smctune_cli Pagmo::pagmo)
    target_compile_definitions(smctune_sample_efficiency PRIVATE
                               SMCTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    smctune_set_warnings(smctune_sample_efficiency)
  else()
    message(STATUS "pagmo not found (libpagmo-dev): smctune_sample_efficiency is not built")
  endif()
endif()
