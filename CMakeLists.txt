cmake_minimum_required(VERSION 3.25)
project(dobibs_sim VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DOBIBS_WERROR "Treat warnings as errors" ON)
option(DOBIBS_BUILD_TESTS "Build the test suite" ON)
option(DOBIBS_BUILD_BENCH "Build the benchmarks" ON)
option(DOBIBS_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(DOBIBS_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
# The Python extension module dobibs._core (pybind11), written into python/dobibs/ so that the
# package works in place (PYTHONPATH=python) and installs with pip. Off in sanitizer builds:
# the module would need the sanitizer runtime preloaded into Python.
if(DOBIBS_SANITIZE OR DOBIBS_FUZZ)
  set(DOBIBS_PYTHON_DEFAULT OFF)
else()
  set(DOBIBS_PYTHON_DEFAULT ON)
endif()
option(DOBIBS_PYTHON "Build the Python extension module (needs pybind11-dev, python3-dev)"
       ${DOBIBS_PYTHON_DEFAULT})
set(DOBIBS_PYTHON_OUTPUT_DIR ${CMAKE_SOURCE_DIR}/python/dobibs CACHE PATH
    "Where the Python extension module is written (the dobibs package)")
if(DOBIBS_PYTHON)
  # The libraries are linked into the module as well as into the executables. Without semantic
  # interposition, position-independent code is inlined as before (same code, same numbers).
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options(-fno-semantic-interposition)
  endif()
endif()

set(DOBIBS_WARNINGS -Wall -Wextra -Wpedantic)
if(DOBIBS_WERROR)
  list(APPEND DOBIBS_WARNINGS -Werror)
endif()
if(DOBIBS_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS 6.4 REQUIRED)
find_package(yaml-cpp 0.7 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
set(HDF5_PREFER_PARALLEL OFF)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(Threads REQUIRED)

# Code version baked into outputs.
find_package(Git QUIET)
set(DOBIBS_GIT_DESCRIBE "unknown")
if(GIT_FOUND AND EXISTS ${CMAKE_SOURCE_DIR}/.git)
  execute_process(COMMAND ${GIT_EXECUTABLE} describe --always --dirty --tags
                  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                  OUTPUT_VARIABLE DOBIBS_GIT_DESCRIBE OUTPUT_STRIP_TRAILING_WHITESPACE
                  ERROR_QUIET)
endif()
configure_file(src/version.cpp.in ${CMAKE_BINARY_DIR}/generated/version.cpp @ONLY)

# Core: model, controllers, references, wind, sensors, metrics. Eigen only.
# Every law in src/core/controllers/ and wind model in src/core/wind/ is built (adding one
# needs no edit here).
file(GLOB DOBIBS_CONTROLLER_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/core/controllers/*.cpp)
file(GLOB DOBIBS_WIND_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/core/wind/*.cpp)
add_library(dobibs_core
  src/core/trajectory.cpp
  src/core/references.cpp
  src/core/scenario_vehicle.cpp
  src/core/channels.cpp
  src/core/dobibs_controller.cpp
  src/core/controller_registry.cpp
  ${DOBIBS_CONTROLLER_SOURCES}
  ${DOBIBS_WIND_SOURCES}
  src/core/plant.cpp
  src/core/mixer.cpp
  src/core/vehicle.cpp
  src/core/allocation.cpp
  src/core/small_lp.cpp
  src/core/wind.cpp
  src/core/turbulence.cpp
  src/core/gust.cpp
  src/core/sensors.cpp
  src/core/metrics.cpp
  src/core/closed_loop.cpp
  src/core/interrupt.cpp
  ${CMAKE_BINARY_DIR}/generated/version.cpp)
target_include_directories(dobibs_core PUBLIC ${CMAKE_SOURCE_DIR}/include)
target_link_libraries(dobibs_core PUBLIC Eigen3::Eigen)
target_compile_options(dobibs_core PRIVATE ${DOBIBS_WARNINGS})

# SITL replica components (jMAVSim sensors, LPE, attitude_estimator_q, PX4 mixer, timing).
# Eigen only, like the core; flown as a control loop by src/sim/sitl_loop.cpp.
add_library(dobibs_sitl
  src/sitl/jmavsim_sensors.cpp
  src/sitl/lpe.cpp
  src/sitl/attitude_q.cpp
  src/sitl/output_path.cpp
  src/sitl/timing.cpp
  src/sitl/pipeline.cpp
  src/sitl/authors_code.cpp
  src/sitl/replica.cpp
  src/sitl/procedure.cpp)
target_link_libraries(dobibs_sitl PUBLIC dobibs_core)
target_compile_options(dobibs_sitl PRIVATE ${DOBIBS_WARNINGS})

# Simulation: CVODE and ARKODE.
add_library(dobibs_sim
  src/sim/integrator.cpp
  src/sim/cvode_solver.cpp
  src/sim/arkode_solver.cpp
  src/sim/fast_nvector.cpp
  src/sim/rk4_solver.cpp
  src/sim/simulator.cpp
  src/sim/control_loop.cpp
  src/sim/sitl_loop.cpp
  src/sim/verify.cpp)
target_link_libraries(dobibs_sim PUBLIC dobibs_core dobibs_sitl PRIVATE SUNDIALS::cvode_shared SUNDIALS::arkode_shared)
target_compile_options(dobibs_sim PRIVATE ${DOBIBS_WARNINGS})

# Controller plug-ins: the loader (dlopen) and the law over the C ABI (include/dobibs/plugin.h).
add_library(dobibs_plugin
  src/plugin/loader.cpp
  src/plugin/plugin_controller.cpp)
target_link_libraries(dobibs_plugin PUBLIC dobibs_core PRIVATE ${CMAKE_DL_LIBS})
target_compile_options(dobibs_plugin PRIVATE ${DOBIBS_WARNINGS})

# I/O: YAML configs and HDF5 outputs; the sweep engine is every file in src/io/sweep/.
file(GLOB DOBIBS_SWEEP_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/io/sweep/*.cpp)
add_library(dobibs_io
  src/io/config_tree.cpp
  src/io/yaml_parse.cpp
  src/io/input_files.cpp
  src/io/schema.cpp
  src/io/scenario_io.cpp
  src/io/scenario_checks.cpp
  src/io/plugin_schema.cpp
  src/io/wind_csv.cpp
  src/io/reference_csv.cpp
  src/io/csv.cpp
  src/io/h5_util.cpp
  src/io/h5_trace.cpp
  src/io/h5_table.cpp
  src/io/atomic_file.cpp
  src/io/json.cpp
  src/io/trace_reader.cpp
  src/io/record_schema.cpp
  ${DOBIBS_SWEEP_SOURCES})
target_link_libraries(dobibs_io PUBLIC dobibs_sim dobibs_plugin nlohmann_json::nlohmann_json PRIVATE yaml-cpp ${HDF5_C_LIBRARIES})
target_include_directories(dobibs_io PRIVATE ${HDF5_C_INCLUDE_DIRS})
target_compile_definitions(dobibs_io PRIVATE ${HDF5_C_DEFINITIONS})
target_compile_options(dobibs_io PRIVATE ${DOBIBS_WARNINGS})

# Subcommands as plain functions (no CLI11 below apps/).
add_library(dobibs_cli
  src/cli/run.cpp
  src/cli/verify.cpp
  src/cli/eval_controller.cpp
  src/cli/eval_states.cpp
  src/cli/sweep.cpp
  src/cli/sweep_dir.cpp
  src/cli/sweep_slurm.cpp
  src/cli/plan_calibration.cpp
  src/cli/slurm_script.cpp
  src/cli/merge.cpp
  src/cli/check_controller.cpp)
target_link_libraries(dobibs_cli PUBLIC dobibs_io Threads::Threads)
target_compile_definitions(dobibs_cli PRIVATE DOBIBS_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_compile_options(dobibs_cli PRIVATE ${DOBIBS_WARNINGS})

add_executable(dobibs-sim apps/dobibs-sim.cpp)
target_link_libraries(dobibs-sim PRIVATE dobibs_cli CLI11::CLI11)
target_compile_options(dobibs-sim PRIVATE ${DOBIBS_WARNINGS})
include(GNUInstallDirs)
install(TARGETS dobibs-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY configs/ DESTINATION share/dobibs-sim/configs)
install(FILES scripts/slurm/sweep.sbatch.in scripts/slurm/merge.sbatch.in scripts/slurm/submit.sh.in
        DESTINATION share/dobibs-sim/slurm)

# The plug-in SDK: the C ABI header as the interface target dobibs::plugin, and the CMake
# package find_package(dobibs) (cmake/dobibsConfig.cmake.in; docs/plugins.md).
file(STRINGS include/dobibs/plugin.h _abi REGEX "^#define DOBIBS_PLUGIN_ABI_VERSION ")
string(REGEX REPLACE ".* ([0-9]+)u$" "\\1" DOBIBS_PLUGIN_ABI_VERSION "${_abi}")
add_library(dobibs_plugin_sdk INTERFACE)
add_library(dobibs::plugin ALIAS dobibs_plugin_sdk)
target_include_directories(dobibs_plugin_sdk INTERFACE
  $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
set_target_properties(dobibs_plugin_sdk PROPERTIES EXPORT_NAME plugin)
install(TARGETS dobibs_plugin_sdk EXPORT dobibsTargets)
install(FILES include/dobibs/plugin.h include/dobibs/plugin.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/dobibs)
install(DIRECTORY examples/ DESTINATION ${CMAKE_INSTALL_DATADIR}/dobibs-sim/examples)
set(DOBIBS_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/dobibs)
install(EXPORT dobibsTargets NAMESPACE dobibs:: DESTINATION ${DOBIBS_CMAKE_DIR})
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/dobibsConfig.cmake.in
  ${CMAKE_BINARY_DIR}/dobibsConfig.cmake INSTALL_DESTINATION ${DOBIBS_CMAKE_DIR}
  PATH_VARS CMAKE_INSTALL_BINDIR)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/dobibsConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_BINARY_DIR}/dobibsConfig.cmake ${CMAKE_BINARY_DIR}/dobibsConfigVersion.cmake
  DESTINATION ${DOBIBS_CMAKE_DIR})
if(DOBIBS_PYTHON)
  set(PYBIND11_FINDPYTHON ON)
  # Debian's interpreter (numpy, h5py, matplotlib), not the first python3 on PATH.
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python 3 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 2.10 REQUIRED CONFIG)
  pybind11_add_module(dobibs_python MODULE src/python/module.cpp src/python/python_law.cpp)
  set_target_properties(dobibs_python PROPERTIES OUTPUT_NAME _core
                        LIBRARY_OUTPUT_DIRECTORY ${DOBIBS_PYTHON_OUTPUT_DIR})
  target_link_libraries(dobibs_python PRIVATE dobibs_cli)
  target_compile_options(dobibs_python PRIVATE ${DOBIBS_WARNINGS})
endif()

if(DOBIBS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DOBIBS_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(DOBIBS_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
