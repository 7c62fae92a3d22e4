cmake_minimum_required(VERSION 3.20)
project(smctune VERSION 0.1.0 LANGUAGES CXX)

option(SMCTUNE_WARNINGS_AS_ERRORS "Treat compiler warnings as errors" OFF)
option(SMCTUNE_BUILD_BENCHMARKS "Build the smctune_bench target (needs libbenchmark-dev)" ON)
include(CTest)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# --- Dependencies (see README: all from Debian 12 packages) -------------------------------
find_package(Eigen3 3.3 CONFIG REQUIRED)
# SUNDIALS: no version in find_package, its version file rejects other majors.
find_package(SUNDIALS CONFIG REQUIRED COMPONENTS cvode nvecserial sunmatrixdense sunlinsoldense)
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
find_package(muparser CONFIG REQUIRED)  # plant-file expressions (src/core/expression.cc only)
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

# --- The library: everything but main --------------------------------------------------------
add_library(smctune_lib STATIC
  src/core/atomic_file.cc
  src/core/expression.cc
  src/core/param_spec.cc
  src/core/violations.cc
  src/model/controller.cc
  src/model/plant.cc
  src/model/reference.cc
  src/controllers/controller_table.cc
  src/controllers/intsmc.cc
  src/controllers/ntsmc.cc
  src/sim/closed_loop.cc
  src/sim/simulation_options.cc
  src/sim/simulate.cc
  src/objective/metrics.cc
  src/objective/robust_objective.cc
  src/optim/global_search.cc
  src/optim/local_refine.cc
  src/optim/sensitivity.cc
  src/report/gnuplot.cc
  src/report/json_io.cc
  src/report/trajectory_csv.cc
  src/report/validate.cc
  problems/declarative_plant.cc
  problems/hydraulic_axis.cc
  problems/plant_table.cc
  problems/robot_2dof.cc
)
target_include_directories(smctune_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_features(smctune_lib PUBLIC cxx_std_17)
target_link_libraries(smctune_lib
  PUBLIC Eigen3::Eigen
  PRIVATE SUNDIALS::cvode SUNDIALS::nvecserial SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense
          ${SMCTUNE_NLOPT_TARGET} Ceres::ceres nlohmann_json::nlohmann_json muparser::muparser
          Threads::Threads)
smctune_set_warnings(smctune_lib)

# --- The command-line application (Boost.Program_options lives only in src/cli) --------------
add_library(smctune_cli STATIC
  src/cli/cli.cc
  src/cli/commands.cc
  src/cli/plant_file.cc
  src/cli/report.cc
  src/cli/tune.cc
)
target_link_libraries(smctune_cli PUBLIC smctune_lib PRIVATE Boost::program_options)
smctune_set_warnings(smctune_cli)

add_executable(smctune src/cli/main.cc)
target_link_libraries(smctune PRIVATE smctune_cli)
smctune_set_warnings(smctune)

if(BUILD_TESTING)
  add_subdirectory(tests)
endif()

if(SMCTUNE_BUILD_BENCHMARKS)
  find_package(benchmark CONFIG REQUIRED)
  add_executable(smctune_bench tests/bench/smctune_bench.cc)
  target_link_libraries(smctune_bench PRIVATE smctune_cli benchmark::benchmark)
  target_compile_definitions(smctune_bench PRIVATE SMCTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  smctune_set_warnings(smctune_bench)
endif()
