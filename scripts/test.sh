#!/usr/bin/env bash
# Configures, builds and runs the whole test suite (README's test command).
#   bash scripts/test.sh              the suite in build/ (BUILD_DIR), then the sanitized subset
#                                     below in build-asan/ (SWARMCAP_SANITIZE_SUBSET=0: not)
#   bash scripts/test.sh --sanitize   the whole suite in build-asan/ (ASAN_BUILD_DIR), built with
#                                     AddressSanitizer + UndefinedBehaviorSanitizer at -O1
set -euo pipefail
cd "$(dirname "$0")/.."
MODE=normal
for arg in "$@"; do
  case "$arg" in
    --sanitize) MODE=sanitize ;;
    -h|--help) sed -n '2,6p' "$0"; exit 0 ;;
    *) echo "test.sh: unknown argument '$arg' (--sanitize)" >&2; exit 2 ;;
  esac
done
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

# The sanitized build: ASan + UBSan (any UB aborts the test), -O1 with debug info and assertions
# on, its own build folder. `sanitized all`: every test runs under it (a sanitizer report fails
# the test), but view_browser_test: Chromium is not instrumented and the page is the same bytes as
# in build/. The Python tests load the instrumented module with the ASan runtime preloaded.
# `sanitized subset`: only the code that meets hostile input (every reader: BVH, ASF/AMC, C3D,
# VSK, the take's CSV and JSON files, the live input, every calibration format, labels.csv; the
# output-folder rule; the replayed fuzzer finds), built as only those targets; the whole suite does
# not fit CI's time.
SANITIZE_SUBSET=(io_asf_amc_test io_asf_bvh_crosscheck_test io_bvh_test io_c3d_test io_marker_export_test
  io_motion_io_test io_output_folder_test io_take_files_test io_take_stream_test io_vsk_test io_live_input_test
  camera_calibration_check_test camera_calibration_io_test util_text_test util_json_test eval_label_score_test
  fuzz_regression_test)
sanitized() {
  local dir=${ASAN_BUILD_DIR:-build-asan}
  local launcher=()
  if command -v ccache >/dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
  cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" \
    -DSWARMCAP_SANITIZE=ON -DSWARMCAP_BUILD_BENCH=OFF -DSWARMCAP_WITH_OPENCV=$OPENCV \
    -DSWARMCAP_WITH_PAGMO=$PAGMO $VIEWER_ARGS "${launcher[@]}" ${CMAKE_ARGS:-}
  local exclude='^view_browser_test$'
  if [ "$1" = subset ]; then
    cmake --build "$dir" -j "$(nproc)" --target "${SANITIZE_SUBSET[@]}"
    # Targets not built show up as <target>_NOT_BUILT; the add_test() ones (package_consumer, python_tests,
    # blender_bvh_check, view_browser_test, live_stream_test) need the whole build.
    exclude='_NOT_BUILT$|^view_browser_test$|^package_consumer$|^python_tests$|^blender_bvh_check$|^live_stream_test$'
  else
    cmake --build "$dir" -j "$(nproc)"
  fi
  ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1} \
  UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1} \
    ctest --test-dir "$dir" --output-on-failure -j "$(nproc)" -E "$exclude"
}

if [ "$MODE" = sanitize ]; then
  sanitized all
  exit 0
fi
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DSWARMCAP_WITH_OPENCV=$OPENCV \
  -DSWARMCAP_WITH_PAGMO=$PAGMO $VIEWER_ARGS ${CMAKE_ARGS:-}
cmake --build "$BUILD_DIR" -j "$(nproc)"
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$(nproc)"
if [ "${SWARMCAP_SANITIZE_SUBSET:-1}" != "0" ]; then
  echo "test.sh: the sanitized subset (ASan + UBSan) in ${ASAN_BUILD_DIR:-build-asan}/"
  sanitized subset
fi
