#!/usr/bin/env bash
# Runs the unit tests (ctest -L unit: every module's GoogleTest binary) under
# AddressSanitizer + UndefinedBehaviorSanitizer in build-san/ (clang-14, -O1;
# built by scripts/build-san.sh). A sanitizer report fails the test that made
# it. Extra arguments go to ctest. Idempotent.
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
scripts/build-san.sh unit
built=$(date +%s)
source scripts/sanitizer-env.sh
cd build-san
ctest --output-on-failure --no-tests=error -j"${AMM_JOBS:-$(nproc)}" -L unit "$@"
echo "run-sanitizers: build $((built - start)) s, tests $(($(date +%s) - built)) s"
