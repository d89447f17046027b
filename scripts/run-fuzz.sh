#!/usr/bin/env bash
# Runs the libFuzzer targets of fuzz/ (ctest -L fuzz in build-san/, built by
# scripts/build-san.sh with clang-14, ASan + UBSan): each replays its committed
# regressions (fuzz/regressions/<target>/), then fuzzes its seed corpus
# (fuzz/corpus/<target>/) for FUZZ_SECONDS (default 60). Limits and the known
# MRPT inputs: fuzz/README.md. Extra arguments go to ctest. Idempotent.
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
scripts/build-san.sh fuzz
built=$(date +%s)
source scripts/sanitizer-env.sh
export FUZZ_SECONDS="${FUZZ_SECONDS:-60}"
cd build-san
# One fuzzer per core (the rawlog fuzzer's fork-mode parent mostly waits).
ctest --output-on-failure --no-tests=error -j"${AMM_JOBS:-$(nproc)}" -L fuzz "$@"
echo "run-fuzz: build $((built - start)) s, fuzzing $(($(date +%s) - built)) s (${FUZZ_SECONDS} s per target)"
