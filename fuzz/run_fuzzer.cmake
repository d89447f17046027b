# ctest driver of one fuzzer (fuzz/CMakeLists.txt, amm_add_fuzzer):
#   1. replay every committed regression input: each must pass (exit 0);
#   2. replay the inputs of known MRPT bugs (*.mrpt-oom): each must end
#      within the limits, passing or stopped by them inside MRPT's code;
#   3. fuzz for SECONDS (the environment's FUZZ_SECONDS overrides it) from a
#      scratch copy of the seed corpus;
#   4. with TOLERATE_MRPT, replay each input the fuzzer set aside (out of
#      memory, timeout, or a crash): it must be inside MRPT, else it is our bug.
# Every fuzzer process runs under coreutils timeout, which kills its whole
# process group (fork-mode children included), so no run can hang: libFuzzer's
# timeout handler allocates, and an alarm landing inside malloc can deadlock it.
#
# Variables: FUZZER CORPUS REGRESSIONS WORK SECONDS, LIMITS (libFuzzer flags
# for every run), FUZZ_ARGS (flags for the fuzzing run only), TOLERATE_MRPT.
if(DEFINED ENV{FUZZ_SECONDS} AND NOT "$ENV{FUZZ_SECONDS}" STREQUAL "")
  set(SECONDS $ENV{FUZZ_SECONDS})
endif()
separate_arguments(LIMITS)
separate_arguments(FUZZ_ARGS)
set(replay_bound 60)  # s per replayed input; -timeout in LIMITS is at most 10 s
math(EXPR fuzz_bound "${SECONDS} + 60")

# Who a libFuzzer report (the malloc's stack, the memory profile's biggest
# allocation, the stack at the alarm) blames: the first frame in MRPT's
# libraries or in ours. Header-only code (std::, Eigen) is skipped.
function(blame out text)
  string(REGEX MATCH "libmrpt-|in amm::|libamm_" first "${text}")
  if(first STREQUAL "libmrpt-")
    set(${out} mrpt PARENT_SCOPE)
  elseif(first)
    set(${out} ours PARENT_SCOPE)
  else()
    set(${out} unknown PARENT_SCOPE)
  endif()
endfunction()

# Runs the fuzzer on one input file: sets rc, log (stdout + stderr) and kind
# (pass, oom, timeout, hang or crash) in the caller.
macro(replay input)
  execute_process(COMMAND timeout -k 10 ${replay_bound} ${FUZZER} ${LIMITS} ${input}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE log ERROR_VARIABLE log)
  if(rc EQUAL 0)
    set(kind pass)
  elseif(rc EQUAL 124 OR rc EQUAL 137)
    set(kind hang)
  elseif(log MATCHES "libFuzzer: out-of-memory")
    set(kind oom)
  elseif(log MATCHES "libFuzzer: timeout")
    set(kind timeout)
  else()
    set(kind crash)
  endif()
endmacro()

# Scratch space: the fuzz targets write each input to $TMPDIR/amm-fuzz-PID.*,
# and fork mode its job directories; keep them in WORK, emptied every run.
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK}/corpus ${WORK}/artifacts ${WORK}/tmp)
set(ENV{TMPDIR} ${WORK}/tmp)

file(GLOB regressions ${REGRESSIONS}/*)
list(FILTER regressions EXCLUDE REGEX "(README[^/]*|\\.mrpt-oom)$")
foreach(input IN LISTS regressions)
  replay(${input})
  if(NOT kind STREQUAL "pass")
    message("${log}")
    message(FATAL_ERROR "${FUZZER}: committed regression input ${input} fails again (${kind}, exit ${rc})")
  endif()
endforeach()

file(GLOB known_mrpt ${REGRESSIONS}/*.mrpt-oom)
foreach(input IN LISTS known_mrpt)
  replay(${input})
  blame(who "${log}")
  if(kind STREQUAL "pass")
    message(STATUS "${input}: passes now (fixed in MRPT?)")
  elseif(kind MATCHES "^(oom|timeout)$" AND who STREQUAL "mrpt")
    message(STATUS "${input}: stopped by the limits (${kind}) inside MRPT, as expected")
  else()
    message("${log}")
    message(FATAL_ERROR "${FUZZER}: known-MRPT input ${input}: ${kind}, blamed on ${who} (exit ${rc})")
  endif()
endforeach()

file(GLOB seeds ${CORPUS}/*)
file(COPY ${seeds} DESTINATION ${WORK}/corpus)
execute_process(COMMAND timeout -k 10 ${fuzz_bound} ${FUZZER} ${LIMITS} ${FUZZ_ARGS} -max_total_time=${SECONDS}
                        -print_final_stats=1 -artifact_prefix=${WORK}/artifacts/ ${WORK}/corpus
                RESULT_VARIABLE rc)
file(GLOB found ${WORK}/artifacts/*)
if(rc EQUAL 124 OR rc EQUAL 137)
  message(FATAL_ERROR "${FUZZER}: still running ${fuzz_bound} s after a ${SECONDS} s run: killed (hang); "
                      "inputs set aside: ${found}")
elseif(TOLERATE_MRPT AND found)
  # Fork mode exits with its last job's code even when it ignored it
  # (70 timeout, 71 out-of-memory, a crash's); every input is judged below.
elseif(NOT rc EQUAL 0)
  message(FATAL_ERROR "${FUZZER}: failed (exit ${rc}); crashing input(s): ${found}")
endif()

if(TOLERATE_MRPT)
  set(ours "")
  foreach(input IN LISTS found)
    replay(${input})
    blame(who "${log}")
    if(kind MATCHES "^(oom|timeout|crash)$" AND who STREQUAL "mrpt")
      message(STATUS "${input}: ${kind} inside MRPT (known, fuzz/README.md)")
    elseif(kind STREQUAL "pass")
      message(STATUS "${input}: passes when replayed alone (was near a limit)")
    else()
      message("${log}")
      list(APPEND ours "${input} (${kind}, blamed on ${who})")
    endif()
  endforeach()
  if(ours)
    message(FATAL_ERROR "${FUZZER}: not MRPT's: ${ours}; commit each under fuzz/regressions/ once fixed")
  endif()
endif()
