#!/usr/bin/env bash
# Configures, builds and runs the whole test suite (README's test command).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build}
# SWARMCAP_WITH_OPENCV=1 (as for scripts/setup.sh) also builds and tests the viz module.
OPENCV=OFF
if [ "${SWARMCAP_WITH_OPENCV:-0}" = "1" ]; then OPENCV=ON; fi
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DSWARMCAP_WITH_OPENCV=$OPENCV ${CMAKE_ARGS:-}
cmake --build "$BUILD_DIR" -j "$(nproc)"
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$(nproc)"
