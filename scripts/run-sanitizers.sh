#!/usr/bin/env bash
# Builds the project with AddressSanitizer + UndefinedBehaviorSanitizer (gcc,
# -DAMM_SANITIZE=ON; MRPT, OpenCV and the standard library stay uninstrumented)
# in build-asan/ and runs the unit tests there (ctest -L unit). Extra
# arguments go to ctest. Idempotent.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
# Leak checking is off: MRPT's class registry and OpenCV's globals live until exit.
# (Set before the build: test discovery runs the instrumented binaries.)
# Container-overflow checks need the whole program instrumented; MRPT is not.
export ASAN_OPTIONS="detect_leaks=0:detect_container_overflow=0:abort_on_error=1:${ASAN_OPTIONS:-}"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:${UBSAN_OPTIONS:-}"
start=$(date +%s)
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DAMM_SANITIZE=ON ${AMM_CMAKE_ARGS:-} >/dev/null
cmake --build build-asan -j"$(nproc)"
built=$(date +%s)
cd build-asan
ctest --output-on-failure -j"$(nproc)" -L unit "$@"
echo "run-sanitizers: build $((built - start)) s, tests $(($(date +%s) - built)) s"
