#!/usr/bin/env bash
# Configures and builds build-san/: clang-14 with AddressSanitizer +
# UndefinedBehaviorSanitizer (-DAMM_SANITIZE=ON; -O1, line tables, asserts on)
# and the libFuzzer targets (-DAMM_FUZZ=ON). Our code is instrumented; MRPT,
# OpenCV and the standard library are Debian's uninstrumented builds. One tree
# serves scripts/run-sanitizers.sh and scripts/run-fuzz.sh.
# Argument: what to build: "unit" (every module's test binary and what it
# needs), "fuzz" (the fuzz targets) or "all" (both; default). Installs clang-14
# if missing. Idempotent. AMM_JOBS (default: nproc) sets the parallelism.
set -euo pipefail
cd "$(dirname "$0")/.."
what=${1:-all}
case $what in unit | fuzz | all) ;; *) echo "build-san: expected unit, fuzz or all, got '$what'" >&2; exit 2 ;; esac
scripts/install-deps.sh clang-14 libclang-rt-14-dev llvm-14
source scripts/sanitizer-env.sh
cmake -S . -B build-san -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -gline-tables-only" \
      -DCMAKE_CXX_COMPILER=clang++-14 -DAMM_SANITIZE=ON -DAMM_FUZZ=ON ${AMM_CMAKE_ARGS:-} >/dev/null
targets=()
if [[ $what != fuzz ]]; then
  # Every module's test binary modules/<m> -> <m>_tests (amm_add_tests, the
  # 'unit' label) with what it needs; not the end-to-end binaries of tests/,
  # nor apps that no unit test runs.
  available=$(cmake --build build-san --target help | sed -n 's/^\.\.\. \([A-Za-z0-9_-]*\)$/\1/p')
  for m in modules/*/; do
    m=$(basename "$m")
    if grep -qx "${m}_tests" <<<"$available"; then targets+=("${m}_tests"); fi
  done
  if [[ ${#targets[@]} -eq 0 ]]; then
    echo "build-san: no <module>_tests target found (cmake --build build-san --target help)" >&2
    exit 1
  fi
fi
[[ $what == unit ]] || targets+=(fuzz_rawlog fuzz_xtf fuzz_ini)
cmake --build build-san -j"${AMM_JOBS:-$(nproc)}" --target "${targets[@]}"
