find_package(benchmark REQUIRED)
add_executable(dobibs_bench bench_micro.cpp)
target_link_libraries(dobibs_bench PRIVATE dobibs_sim benchmark::benchmark)
add_executable(dobibs_throughput bench_throughput.cpp)
target_link_libraries(dobibs_throughput PRIVATE dobibs_cli)
add_executable(dobibs_tolerance_study tolerance_study.cpp)
target_link_libraries(dobibs_tolerance_study PRIVATE dobibs_cli)
add_executable(dobibs_bench_wind bench_wind.cpp)
target_link_libraries(dobibs_bench_wind PRIVATE dobibs_core benchmark::benchmark)
# Synthesised sweep records for the summary and scan scaling benchmark (bench/sweep_scale.py).
add_executable(dobibs_sweep_synth sweep_synth.cpp)
target_link_libraries(dobibs_sweep_synth PRIVATE dobibs_cli)
# CPU time per simulated second of each controller and execution mode, as a ratio to a bare
# fixed-step RK4 loop of the same model (bench/loop_ratios.py computes the ratios).
add_executable(dobibs_bench_loops bench_loops.cpp)
target_link_libraries(dobibs_bench_loops PRIVATE dobibs_cli benchmark::benchmark_main)
target_compile_definitions(dobibs_bench_loops PRIVATE DOBIBS_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
