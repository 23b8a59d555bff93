# libFuzzer targets (top level: option DOBIBS_FUZZ; `if(DOBIBS_FUZZ) add_subdirectory(tests/fuzz) endif()`).
#
# Needs clang. The project's libraries must be instrumented too; configure the whole build with
#   CC=clang CXX=clang++ -DDOBIBS_FUZZ=ON
#   -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined -fsanitize=fuzzer-no-link -fno-omit-frame-pointer -O1 -g"
# as scripts/hardening.sh does. Only the fuzz target itself links the libFuzzer main
# (-fsanitize=fuzzer).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "DOBIBS_FUZZ needs clang (libFuzzer); got ${CMAKE_CXX_COMPILER_ID}. "
                      "Configure with CC=clang CXX=clang++, or use scripts/hardening.sh.")
endif()

add_executable(dobibs_fuzz_config fuzz_config.cpp)
target_link_libraries(dobibs_fuzz_config PRIVATE dobibs_io)
target_compile_options(dobibs_fuzz_config PRIVATE ${DOBIBS_WARNINGS} -fsanitize=fuzzer,address,undefined)
target_link_options(dobibs_fuzz_config PRIVATE -fsanitize=fuzzer,address,undefined)

# Seed corpus: every configs/**/*.yaml and tests/malformed/**/*.yaml (build_corpus.sh DIR).
add_custom_target(dobibs_fuzz_corpus
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/build_corpus.sh ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/corpus
  COMMENT "Building the fuzz seed corpus in ${CMAKE_CURRENT_BINARY_DIR}/corpus"
  VERBATIM)
