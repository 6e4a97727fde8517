#!/usr/bin/env bash
# Configures, builds and runs the whole test suite (README's test command).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build}
# SWARMCAP_WITH_OPENCV=1 (as for scripts/setup.sh) also builds and tests the viz module.
OPENCV=OFF
if [ "${SWARMCAP_WITH_OPENCV:-0}" = "1" ]; then OPENCV=ON; fi
# SWARMCAP_WITH_PAGMO=1 also builds and tests the pagmo2 peers.
PAGMO=OFF
if [ "${SWARMCAP_WITH_PAGMO:-0}" = "1" ]; then PAGMO=ON; fi
# SWARMCAP_WITH_VIEWER=1 builds `swarmcap view` (three.js from viewer/node_modules) and makes its
# browser test fail, not skip, when Chromium is missing.
VIEWER_ARGS=""
if [ "${SWARMCAP_WITH_VIEWER:-0}" = "1" ]; then
  VIEWER_ARGS="-DSWARMCAP_WITH_VIEWER=ON"
  export SWARMCAP_REQUIRE_BROWSER=1
fi
# SWARMCAP_WITH_BATCH=1: the Slurm test of `swarmcap batch` fails, not skips, when no local Slurm starts.
if [ "${SWARMCAP_WITH_BATCH:-0}" = "1" ]; then export SWARMCAP_REQUIRE_SLURM=1; fi
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DSWARMCAP_WITH_OPENCV=$OPENCV \
  -DSWARMCAP_WITH_PAGMO=$PAGMO $VIEWER_ARGS ${CMAKE_ARGS:-}
cmake --build "$BUILD_DIR" -j "$(nproc)"
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$(nproc)"
