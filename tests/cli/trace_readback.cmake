# Run the default scenario briefly, then read the trace back with h5py (scripts/check_trace.py)
# and h5dump: the file a user gets is complete and self-describing.
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})
execute_process(COMMAND ${BIN} run -q --set duration=4 --set metrics.window_start=2
                        --set output.reference_derivatives=true -o ${OUT}/run.h5
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "dobibs-sim run failed: ${rc}")
endif()
execute_process(COMMAND ${PY} ${SRC}/scripts/check_trace.py ${OUT}/run.h5 RESULT_VARIABLE rc OUTPUT_VARIABLE out)
message(STATUS "${out}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "check_trace.py failed: ${rc}")
endif()
execute_process(COMMAND h5dump -H ${OUT}/run.h5 RESULT_VARIABLE rc OUTPUT_VARIABLE hdr)
if(NOT rc EQUAL 0 OR NOT hdr MATCHES "config_yaml" OR NOT hdr MATCHES "/controller/delta5|delta5")
  message(FATAL_ERROR "h5dump -H failed or lacks expected members: ${rc}")
endif()
