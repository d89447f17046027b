#!/usr/bin/env bash
# Configures and builds the project in build/ (Release). Idempotent.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release ${AMM_CMAKE_ARGS:-} >/dev/null
cmake --build build -j"$(nproc)"
