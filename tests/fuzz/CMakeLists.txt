# libFuzzer targets (top level: option DOBIBS_FUZZ; `if(DOBIBS_FUZZ) add_subdirectory(tests/fuzz) endif()`).
#
# Needs clang. The project's libraries must be instrumented too; configure the whole build with
#   CC=clang CXX=clang++ -DDOBIBS_FUZZ=ON
#   -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined -fsanitize=fuzzer-no-link -fno-omit-frame-pointer -O1 -g"
# as scripts/hardening.sh does. Only the fuzz targets themselves link the libFuzzer main
# (-fsanitize=fuzzer).
#   dobibs_fuzz_config  the YAML config loader and --set overrides (fuzz_config.cpp)
#   dobibs_fuzz_csv     the wind CSV (string parser against the file reader) and eval-controller's
#                       CSV of states (fuzz_csv.cpp)
#   dobibs_fuzz_trace   the trace reader behind eval-controller --trace, on valid HDF5 files of
#                       any content (fuzz_trace.cpp)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "DOBIBS_FUZZ needs clang (libFuzzer); got ${CMAKE_CXX_COMPILER_ID}. "
                      "Configure with CC=clang CXX=clang++, or use scripts/hardening.sh.")
endif()

foreach(target config csv trace)
  add_executable(dobibs_fuzz_${target} fuzz_${target}.cpp)
  target_compile_options(dobibs_fuzz_${target} PRIVATE ${DOBIBS_WARNINGS} -fsanitize=fuzzer,address,undefined)
  target_link_options(dobibs_fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
target_link_libraries(dobibs_fuzz_config PRIVATE dobibs_io)
target_link_libraries(dobibs_fuzz_csv PRIVATE dobibs_cli)
target_link_libraries(dobibs_fuzz_trace PRIVATE dobibs_io ${HDF5_C_LIBRARIES})
target_include_directories(dobibs_fuzz_trace PRIVATE ${HDF5_C_INCLUDE_DIRS})
target_compile_definitions(dobibs_fuzz_trace PRIVATE ${HDF5_C_DEFINITIONS})

# Seed corpora: every configs/**/*.yaml and tests/malformed/**/*.yaml, the CSVs (build_corpus.sh DIR).
add_custom_target(dobibs_fuzz_corpus
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/build_corpus.sh ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/corpus
  COMMENT "Building the fuzz seed corpus in ${CMAKE_CURRENT_BINARY_DIR}/corpus"
  VERBATIM)
