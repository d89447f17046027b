# libFuzzer targets for the readers of untrusted input (scripts/run-fuzz.sh).
#
# Built only with -DAMM_FUZZ=ON and clang (libFuzzer is clang's). Our libraries
# get coverage instrumentation (-fsanitize=fuzzer-no-link) on top of
# AMM_SANITIZE's ASan/UBSan; MRPT, OpenCV and the standard library stay
# uninstrumented (Debian's gcc builds), which is fine for finding our bugs.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "AMM_FUZZ needs clang (e.g. -DCMAKE_CXX_COMPILER=clang++-14)")
endif()
if(NOT AMM_SANITIZE)
  message(WARNING "AMM_FUZZ without AMM_SANITIZE: only crashes and escaping exceptions are found")
endif()

# Coverage feedback from our own code.
foreach(lib amm_io amm_motion amm_data amm_sim amm_filter amm_em amm_sonar amm_app)
  if(TARGET ${lib})
    target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link)
  endif()
endforeach()

set(AMM_FUZZ_SECONDS 20 CACHE STRING "Seconds each ctest 'fuzz' test runs its fuzzer (the environment's FUZZ_SECONDS overrides)")

# amm_add_fuzzer(NAME SOURCE DEPS ... [LIMITS ...] [FUZZ_ARGS ...] [TOLERATE_MRPT]):
# fuzz_NAME in bin/, seeded from fuzz/corpus/NAME, with a ctest "fuzz_NAME"
# (label fuzz) that replays the committed regressions and then fuzzes for
# AMM_FUZZ_SECONDS (run_fuzzer.cmake). LIMITS are libFuzzer flags for every
# run, after the defaults (-timeout=10 -rss_limit_mb=2048); FUZZ_ARGS only
# for the fuzzing run.
function(amm_add_fuzzer name source)
  cmake_parse_arguments(F "TOLERATE_MRPT" "" "DEPS;LIMITS;FUZZ_ARGS" ${ARGN})
  add_executable(fuzz_${name} ${source})
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${name} PRIVATE ${F_DEPS})
  set(corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  set(regressions ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
  # Fuzzing writes new inputs into a scratch copy of the seeds, never into the tree.
  set(work ${CMAKE_CURRENT_BINARY_DIR}/work_${name})
  list(JOIN F_LIMITS " " limits)
  list(JOIN F_FUZZ_ARGS " " fuzz_args)
  add_test(NAME fuzz_${name}
    COMMAND ${CMAKE_COMMAND} -DFUZZER=$<TARGET_FILE:fuzz_${name}> -DCORPUS=${corpus}
            -DREGRESSIONS=${regressions} -DWORK=${work} -DSECONDS=${AMM_FUZZ_SECONDS}
            "-DLIMITS=-timeout=10 -rss_limit_mb=2048 ${limits}" "-DFUZZ_ARGS=${fuzz_args}"
            -DTOLERATE_MRPT=${F_TOLERATE_MRPT}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.cmake)
  # The driver bounds every fuzzer process itself (FUZZ_SECONDS + 60 s); this
  # only backs it up.
  set_tests_properties(fuzz_${name} PROPERTIES LABELS "fuzz" TIMEOUT 3600
    ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0:detect_container_overflow=0;UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1")
endfunction()

# MRPT's own deserialisers size containers from counts in the file before
# reading them (CActionCollection: a uint32 count, then std::deque::resize),
# so a corrupt count costs gigabytes and seconds inside MRPT: not our code,
# not fixable here (fuzz/README.md). The rawlog fuzzer therefore runs in fork
# mode and keeps going past out-of-memory and timeouts; its limits stop such
# inputs early: -malloc_limit_mb=8 at the deque's map (1/64 of the elements'
# size, one allocation), -rss_limit_mb=1024 what grows in small pieces. After
# the run every input set aside is replayed, and one that is not inside MRPT
# fails the test: a crash or sanitizer report in our code fails it, one whose
# stack starts in MRPT's libraries is reported and tolerated (fuzz/README.md).
amm_add_fuzzer(rawlog fuzz_rawlog.cpp DEPS amm_app amm_data amm_io
               LIMITS -rss_limit_mb=1024 -malloc_limit_mb=8
               FUZZ_ARGS -fork=1 -ignore_timeouts=1 -ignore_ooms=1 -ignore_crashes=1
               TOLERATE_MRPT)
amm_add_fuzzer(xtf fuzz_xtf.cpp DEPS amm_sonar amm_io)
amm_add_fuzzer(ini fuzz_ini.cpp DEPS amm_app amm_io)
