find_package(benchmark REQUIRED)
add_executable(dobibs_bench bench_micro.cpp)
target_link_libraries(dobibs_bench PRIVATE dobibs_sim benchmark::benchmark)
add_executable(dobibs_throughput bench_throughput.cpp)
target_link_libraries(dobibs_throughput PRIVATE dobibs_cli)
add_executable(dobibs_tolerance_study tolerance_study.cpp)
target_link_libraries(dobibs_tolerance_study PRIVATE dobibs_cli)
add_executable(dobibs_bench_wind bench_wind.cpp)
target_link_libraries(dobibs_bench_wind PRIVATE dobibs_core benchmark::benchmark)
add_executable(dobibs_bench_vehicles bench_vehicles.cpp)
target_link_libraries(dobibs_bench_vehicles PRIVATE dobibs_core benchmark::benchmark)
# Synthesised sweep records for the summary and scan scaling benchmark (bench/sweep_scale.py).
add_executable(dobibs_sweep_synth sweep_synth.cpp)
target_link_libraries(dobibs_sweep_synth PRIVATE dobibs_cli)
# The work estimate (limits.max_work) against the measured CPU cost of runs of each kind.
add_executable(dobibs_work_estimate work_estimate.cpp)
target_link_libraries(dobibs_work_estimate PRIVATE dobibs_cli)
# CPU time per simulated second of each controller and execution mode, as a ratio to a bare
# fixed-step RK4 loop of the same model (bench/loop_ratios.py computes the ratios).
add_executable(dobibs_bench_loops bench_loops.cpp)
target_link_libraries(dobibs_bench_loops PRIVATE dobibs_cli benchmark::benchmark_main)
target_compile_definitions(dobibs_bench_loops PRIVATE DOBIBS_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# The plug-in boundary's cost: the example PD law loaded as a plug-in against the same source
# built in (dobibs_bench_plugin tests/plugins/libplugin_pd.so [rounds]).
add_executable(dobibs_bench_plugin bench_plugin.cpp ${CMAKE_SOURCE_DIR}/examples/plugins/pd/pd.c)
set_source_files_properties(${CMAKE_SOURCE_DIR}/examples/plugins/pd/pd.c PROPERTIES
  COMPILE_DEFINITIONS "dobibs_plugin_entry=pd_builtin_entry")
target_link_libraries(dobibs_bench_plugin PRIVATE dobibs_cli m)
