#!/usr/bin/env bash
# Builds the libFuzzer targets (clang-14, ASan + UBSan, our code instrumented,
# MRPT not) in build-fuzz/ and runs each for FUZZ_SECONDS (default 60) through
# ctest -L fuzz: committed regressions (fuzz/regressions/) first, then fuzzing
# from the seed corpus (fuzz/corpus/). Idempotent.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
missing=()
for p in clang-14 libclang-rt-14-dev; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
start=$(date +%s)
cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++-14 \
      -DAMM_FUZZ=ON -DAMM_SANITIZE=ON -DAMM_FUZZ_SECONDS="${FUZZ_SECONDS:-60}" ${AMM_CMAKE_ARGS:-} >/dev/null
cmake --build build-fuzz -j"$(nproc)" --target fuzz_rawlog fuzz_xtf fuzz_ini
built=$(date +%s)
cd build-fuzz
# One fuzzer at a time: each uses one core, the rest of the machine stays free.
ctest --output-on-failure -L fuzz "$@"
echo "run-fuzz: build $((built - start)) s, fuzzing $(($(date +%s) - built)) s"
