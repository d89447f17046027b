# ctest driver of one fuzzer: replay every committed regression input (each
# must pass), then fuzz for SECONDS from a scratch copy of the seed corpus.
file(GLOB regressions ${REGRESSIONS}/*)
list(FILTER regressions EXCLUDE REGEX "(README|\\.timeout)$")
if(regressions)
  execute_process(COMMAND ${FUZZER} ${regressions} RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${FUZZER}: a committed regression input fails again (exit ${rc})")
  endif()
endif()
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK}/corpus ${WORK}/artifacts)
file(GLOB seeds ${CORPUS}/*)
file(COPY ${seeds} DESTINATION ${WORK}/corpus)
separate_arguments(ARGS)
execute_process(COMMAND ${FUZZER} ${ARGS} -max_total_time=${SECONDS} -timeout=10 -rss_limit_mb=4096
                        -print_final_stats=1 -artifact_prefix=${WORK}/artifacts/ ${WORK}/corpus
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  file(GLOB found ${WORK}/artifacts/*)
  message(FATAL_ERROR "${FUZZER}: failed (exit ${rc}); crashing input(s): ${found}")
endif()
