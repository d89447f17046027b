# Sourced by scripts/build-san.sh, run-sanitizers.sh and run-fuzz.sh: runtime
# options of the instrumented binaries (set before building too: test
# discovery runs them).
# Leak checking is off: MRPT's class registry and OpenCV's globals live until exit.
# Container-overflow checks need the whole program instrumented; MRPT is not.
# Any report stops the process (abort_on_error, halt_on_error), so it fails its test.
export ASAN_OPTIONS="detect_leaks=0:detect_container_overflow=0:abort_on_error=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
