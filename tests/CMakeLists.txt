find_package(GTest REQUIRED)
include(GoogleTest)

# Extra compile options for the test programs in this directory (the GoogleTest suite and the
# test plug-ins), not for the code under test. scripts/hardening.sh compiles them without
# libFuzzer's coverage instrumentation, which only the fuzzed code needs (ASan and UBSan stay on).
set(DOBIBS_TEST_COMPILE_OPTIONS "" CACHE STRING
    "Extra compile options for the test executable and test plug-ins (a ;-list)")
add_compile_options(${DOBIBS_TEST_COMPILE_OPTIONS})

# Every tests/test_*.cpp is a unit-test source (a new law's tests need no edit here).
file(GLOB DOBIBS_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(dobibs_tests ${DOBIBS_UNIT_TESTS})
target_link_libraries(dobibs_tests PRIVATE dobibs_cli dobibs_sitl GTest::gtest_main
                      SUNDIALS::nvecserial_shared)
target_compile_options(dobibs_tests PRIVATE ${DOBIBS_WARNINGS})
target_compile_definitions(dobibs_tests PRIVATE DOBIBS_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(dobibs_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

# Tests through the command line, as a user runs it (Python from Debian: /usr/bin/python3).
set(DOBIBS_PY /usr/bin/python3)
add_test(NAME cli_smoke COMMAND ${DOBIBS_PY} ${CMAKE_CURRENT_SOURCE_DIR}/cli/smoke.py
         $<TARGET_FILE:dobibs-sim> ${CMAKE_SOURCE_DIR})
add_test(NAME cli_malformed_corpus COMMAND ${DOBIBS_PY} ${CMAKE_CURRENT_SOURCE_DIR}/cli/run_malformed.py
         $<TARGET_FILE:dobibs-sim> ${CMAKE_CURRENT_SOURCE_DIR}/malformed)
add_test(NAME cli_verify COMMAND $<TARGET_FILE:dobibs-sim> verify --duration 10)
set_tests_properties(cli_verify PROPERTIES PASS_REGULAR_EXPRESSION "PASS: the error states obey")
add_test(NAME trace_readback COMMAND ${CMAKE_COMMAND}
         -DBIN=$<TARGET_FILE:dobibs-sim> -DPY=${DOBIBS_PY} -DSRC=${CMAKE_SOURCE_DIR}
         -DOUT=${CMAKE_CURRENT_BINARY_DIR}/trace_readback -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/trace_readback.cmake)
add_test(NAME scripts_table_figures COMMAND ${DOBIBS_PY} ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_scripts.py
         $<TARGET_FILE:dobibs-sim> ${CMAKE_SOURCE_DIR})
# A real single-node SLURM cluster on localhost (installs slurm from Debian when missing).
add_test(NAME slurm_cluster COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/run_slurm_test.sh
         $<TARGET_FILE:dobibs-sim>)
set_tests_properties(slurm_cluster PROPERTIES SKIP_RETURN_CODE 77 RUN_SERIAL TRUE LABELS slurm TIMEOUT 600)
# The scripts `sweep --plan` writes, read and run without SLURM (hostile values refused or quoted).
add_test(NAME slurm_plan_scripts COMMAND ${DOBIBS_PY} ${CMAKE_CURRENT_SOURCE_DIR}/slurm/plan_scripts.py
         $<TARGET_FILE:dobibs-sim>)
set_tests_properties(slurm_plan_scripts PROPERTIES TIMEOUT 300)
# The container recipe on a debootstrap'ed Debian 12 (runtime packages only, uid 1000), the
# installed build, a sharded sweep and the --container scripts in it. Skipped unless the root
# file system is cached: scripts/test.sh makes it while it builds (scripts/container/rootfs.sh,
# ~2 min), or DOBIBS_CONTAINER_TEST=1 makes it here.
add_test(NAME container_rootfs COMMAND bash ${CMAKE_SOURCE_DIR}/scripts/container/rootfs_test.sh
         --if-cached ${CMAKE_BINARY_DIR})
set_tests_properties(container_rootfs PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE)
add_test(NAME cli_controller_channels COMMAND ${DOBIBS_PY} ${CMAKE_CURRENT_SOURCE_DIR}/cli/controller_channels.py
         $<TARGET_FILE:dobibs-sim> ${CMAKE_SOURCE_DIR})
add_test(NAME cli_eval_controller COMMAND ${DOBIBS_PY} ${CMAKE_CURRENT_SOURCE_DIR}/cli/eval_controller.py
         $<TARGET_FILE:dobibs-sim>)
# The SITL replica's Table 1 (configs/sitl/table1.yaml): ordering with separated CIs, ratios.
add_test(NAME cli_sitl_table1 COMMAND ${DOBIBS_PY} ${CMAKE_CURRENT_SOURCE_DIR}/cli/sitl_table1.py
         $<TARGET_FILE:dobibs-sim> ${CMAKE_SOURCE_DIR})
# eval-controller --trace/--times and --columns for every registered law, against the trace.
add_test(NAME cli_eval_controller_trace COMMAND ${DOBIBS_PY} ${CMAKE_CURRENT_SOURCE_DIR}/cli/eval_controller_trace.py
         $<TARGET_FILE:dobibs-sim> ${CMAKE_SOURCE_DIR} $<TARGET_FILE:plugin_pd>)
# Faults: SIGKILL/SIGINT/SIGTERM at many points of a real sweep and run, then resume; a full and
# a read-only disk (tmpfs mounts; skipped where mounting is not permitted).
add_test(NAME cli_kill_resume COMMAND ${DOBIBS_PY} ${CMAKE_CURRENT_SOURCE_DIR}/cli/kill_resume.py
         $<TARGET_FILE:dobibs-sim> ${CMAKE_SOURCE_DIR})
set_tests_properties(cli_kill_resume PROPERTIES RUN_SERIAL TRUE TIMEOUT 300 SKIP_RETURN_CODE 77)
add_test(NAME cli_disk_faults COMMAND ${DOBIBS_PY} ${CMAKE_CURRENT_SOURCE_DIR}/cli/disk_faults.py
         $<TARGET_FILE:dobibs-sim> ${CMAKE_SOURCE_DIR})
set_tests_properties(cli_disk_faults PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
# Between two commands: concurrent sweeps and merges on one directory (locks, claims, stale
# temporaries), wind CSV edits, relative paths, big repeated scenarios.
add_test(NAME cli_sweep_races COMMAND ${DOBIBS_PY} ${CMAKE_CURRENT_SOURCE_DIR}/cli/sweep_races.py
         $<TARGET_FILE:dobibs-sim> ${CMAKE_SOURCE_DIR})
set_tests_properties(cli_sweep_races PROPERTIES RUN_SERIAL TRUE TIMEOUT 300)
# Hostile input to the sweep readers (python/dobibs/sweep.py, table1.py, grid_plot.py).
add_test(NAME cli_sweep_reader COMMAND ${DOBIBS_PY} ${CMAKE_CURRENT_SOURCE_DIR}/cli/sweep_reader.py
         $<TARGET_FILE:dobibs-sim> ${CMAKE_SOURCE_DIR})
set_tests_properties(cli_sweep_reader PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
# The dobibs Python package (python/dobibs) on a real trace and sweep; pip install offline.
add_test(NAME python_package COMMAND ${DOBIBS_PY} ${CMAKE_CURRENT_SOURCE_DIR}/cli/python_package.py
         $<TARGET_FILE:dobibs-sim> ${CMAKE_SOURCE_DIR})
# The simulator in process (dobibs.run, Python controllers, animation; docs/python.md).
if(DOBIBS_PYTHON)
  add_test(NAME python_core COMMAND ${DOBIBS_PY} ${CMAKE_CURRENT_SOURCE_DIR}/cli/python_core.py
           $<TARGET_FILE:dobibs-sim> ${CMAKE_SOURCE_DIR})
  add_test(NAME python_animate COMMAND ${DOBIBS_PY} ${CMAKE_CURRENT_SOURCE_DIR}/cli/python_animate.py
           ${CMAKE_SOURCE_DIR})
  add_test(NAME python_docs COMMAND ${DOBIBS_PY} ${CMAKE_CURRENT_SOURCE_DIR}/cli/python_docs.py
           ${CMAKE_SOURCE_DIR})
  set_tests_properties(python_core python_docs PROPERTIES TIMEOUT 900)
endif()
# Every command block of docs/guide.md marked <!-- tested -->, in a scratch copy of the checkout.
add_test(NAME guide COMMAND ${DOBIBS_PY} ${CMAKE_CURRENT_SOURCE_DIR}/cli/guide.py
         $<TARGET_FILE:dobibs-sim> ${CMAKE_SOURCE_DIR})
set_tests_properties(guide PROPERTIES TIMEOUT 900)
# Every ```console block of README.md and docs/*.md marked <!-- tested -->: the commands print
# what the page shows (the error messages of docs/configuration.md); the docs' controller lists.
add_test(NAME docs_console COMMAND ${DOBIBS_PY} ${CMAKE_CURRENT_SOURCE_DIR}/cli/doc_console.py
         $<TARGET_FILE:dobibs-sim> ${CMAKE_SOURCE_DIR})
# SITL replica: the estimator's steady-state gain against scipy's discrete Riccati solution,
# the Butterworth design against scipy.signal.butter.
add_test(NAME sitl_riccati COMMAND ${DOBIBS_PY} ${CMAKE_CURRENT_SOURCE_DIR}/cli/sitl_riccati.py
         $<TARGET_FILE:dobibs_tests>)
# Vehicles and references against independent Python solutions: the plant of any layout against a
# numpy model; thrust-priority allocation against scipy's linprog and a KKT solve; minimum snap
# against the KKT solution of the same QP in coefficient space.
add_test(NAME plant_numpy COMMAND ${DOBIBS_PY} ${CMAKE_CURRENT_SOURCE_DIR}/cli/plant_numpy.py
         $<TARGET_FILE:dobibs_tests>)
add_test(NAME allocation_lp COMMAND ${DOBIBS_PY} ${CMAKE_CURRENT_SOURCE_DIR}/cli/allocation_lp.py
         $<TARGET_FILE:dobibs_tests>)
add_test(NAME min_snap_qp COMMAND ${DOBIBS_PY} ${CMAKE_CURRENT_SOURCE_DIR}/cli/min_snap_qp.py
         $<TARGET_FILE:dobibs_tests>)
add_test(NAME sitl_butterworth COMMAND ${DOBIBS_PY} ${CMAKE_CURRENT_SOURCE_DIR}/cli/sitl_butterworth.py
         $<TARGET_FILE:dobibs_tests>)
# Hostile input and faults: resource bombs, special files, signals, clobbering,
# silent wrong results. Cases failing on today's code are XFAIL (tests/cli/hostile.py, XFAIL).
add_test(NAME cli_hostile COMMAND ${DOBIBS_PY} ${CMAKE_CURRENT_SOURCE_DIR}/cli/hostile.py
         $<TARGET_FILE:dobibs-sim> ${CMAKE_SOURCE_DIR})
set_tests_properties(cli_hostile PROPERTIES TIMEOUT 400 RUN_SERIAL TRUE)
# The C++ sources follow .clang-format (skipped unless clang-format 14, the pinned version).
add_test(NAME format COMMAND bash ${CMAKE_SOURCE_DIR}/scripts/check_format.sh)
set_tests_properties(format PROPERTIES SKIP_RETURN_CODE 77)

# Controller plug-ins built in the tree: the example PD law, and the same law with one fault
# injected per library (tests/plugins/faulty.c), for the host's checks at the ABI boundary.
# Test plug-ins are linked with --no-undefined (a missing symbol fails the build, not the load),
# except in a sanitized build, whose modules take the sanitizer runtime from the executable.
if(DOBIBS_SANITIZE OR DOBIBS_FUZZ OR CMAKE_C_FLAGS MATCHES "-fsanitize" OR
   CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  set(DOBIBS_MODULE_NO_UNDEFINED "")
else()
  set(DOBIBS_MODULE_NO_UNDEFINED -Wl,--no-undefined)
endif()
add_library(plugin_pd MODULE ${CMAKE_SOURCE_DIR}/examples/plugins/pd/pd.c)
target_link_libraries(plugin_pd PRIVATE dobibs::plugin m)
target_link_options(plugin_pd PRIVATE ${DOBIBS_MODULE_NO_UNDEFINED})
set_target_properties(plugin_pd PROPERTIES C_VISIBILITY_PRESET hidden
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/plugins)
add_dependencies(dobibs_tests plugin_pd)
# The same law written with the header-only C++ layer (dobibs/plugin.hpp): flies bit-identical.
add_library(plugin_pd_cpp MODULE ${CMAKE_SOURCE_DIR}/examples/plugins/pd_cpp/pd.cpp)
target_compile_features(plugin_pd_cpp PRIVATE cxx_std_17)
target_compile_options(plugin_pd_cpp PRIVATE ${DOBIBS_WARNINGS})
target_link_libraries(plugin_pd_cpp PRIVATE dobibs::plugin)
target_link_options(plugin_pd_cpp PRIVATE ${DOBIBS_MODULE_NO_UNDEFINED})
set_target_properties(plugin_pd_cpp PROPERTIES CXX_VISIBILITY_PRESET hidden
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/plugins)
add_dependencies(dobibs_tests plugin_pd_cpp)
set(DOBIBS_TEST_PLUGINS crash step_error nan shared_state hover_bias nan_input_ok
    refuse_version abi log_short log_overflow bad_table nosym)
foreach(fault IN LISTS DOBIBS_TEST_PLUGINS)
  add_library(plugin_${fault} MODULE plugins/faulty.c)
  string(TOUPPER ${fault} FAULT)
  set(entry dobibs_plugin_entry)
  if(fault STREQUAL "nosym")
    set(entry dobibs_plugin_entry_v0)
  endif()
  target_compile_definitions(plugin_${fault} PRIVATE FAULT_${FAULT} ENTRY_NAME=${entry})
  target_include_directories(plugin_${fault} PRIVATE ${CMAKE_SOURCE_DIR}/examples/plugins/pd)
  target_link_libraries(plugin_${fault} PRIVATE dobibs::plugin m)
  target_link_options(plugin_${fault} PRIVATE ${DOBIBS_MODULE_NO_UNDEFINED})
  set_target_properties(plugin_${fault} PROPERTIES C_VISIBILITY_PRESET hidden
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/plugins)
  add_dependencies(dobibs_tests plugin_${fault})
endforeach()
# The SE(3) law flown through the ABI (the built-in law's own source behind the C table).
add_library(plugin_se3 MODULE plugins/se3_plugin.cpp ${CMAKE_SOURCE_DIR}/src/core/controllers/se3_controller.cpp
            ${CMAKE_SOURCE_DIR}/src/core/channels.cpp ${CMAKE_SOURCE_DIR}/src/core/plant.cpp
            ${CMAKE_SOURCE_DIR}/src/core/allocation.cpp ${CMAKE_SOURCE_DIR}/src/core/small_lp.cpp
            ${CMAKE_SOURCE_DIR}/src/core/vehicle.cpp
            ${CMAKE_SOURCE_DIR}/src/core/mixer.cpp)
target_include_directories(plugin_se3 PRIVATE ${CMAKE_SOURCE_DIR}/include)
target_link_libraries(plugin_se3 PRIVATE Eigen3::Eigen)
target_link_options(plugin_se3 PRIVATE ${DOBIBS_MODULE_NO_UNDEFINED} -Wl,-Bsymbolic)
set_target_properties(plugin_se3 PROPERTIES CXX_VISIBILITY_PRESET hidden
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/plugins)
add_dependencies(dobibs_tests plugin_se3)
target_compile_definitions(dobibs_tests PRIVATE
  DOBIBS_TEST_PLUGIN_DIR="${CMAKE_CURRENT_BINARY_DIR}/plugins")
# check-controller passes on the example plug-in and fails, naming the check, on each fault.
add_test(NAME cli_check_controller COMMAND ${DOBIBS_PY} ${CMAKE_CURRENT_SOURCE_DIR}/cli/check_controller.py
         $<TARGET_FILE:dobibs-sim> ${CMAKE_CURRENT_BINARY_DIR}/plugins)
set_tests_properties(cli_check_controller PROPERTIES TIMEOUT 600)
# docs/plugins.md as a new user runs it: install to a scratch prefix, build the example out of
# tree against the installed package, check it, fly it, sweep it beside DOB-IBS (paired seeds).
add_test(NAME plugins_doc COMMAND ${DOBIBS_PY} ${CMAKE_CURRENT_SOURCE_DIR}/cli/plugins_doc.py
         ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
set_tests_properties(plugins_doc PROPERTIES TIMEOUT 900)
