#!/usr/bin/env bash
# Builds the libFuzzer harnesses (clang, ASan + UBSan) and runs each reader's
# harness for SECONDS (default 600), one at a time, at low priority, seeded
# from tests/data (the reader's samples, its broken corpus and the kept
# crashers under tests/data/fuzz/<reader>/). New crashers land in
# build-fuzz/crashers/<reader>/: fix the reader, then copy the input into
# tests/data/fuzz/<reader>/ so that the normal suite replays it
# (tests/fuzz_regression_test.cc).
#   bash scripts/fuzz.sh [SECONDS] [READER...]
# Needs clang and libFuzzer: SWARMCAP_WITH_FUZZ=1 bash scripts/setup.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_EACH=${1:-600}
shift || true
BUILD_DIR=${FUZZ_BUILD_DIR:-build-fuzz}
ALL=(bvh asf amc take_json cameras_json detections_csv truth_csv opencv_yaml toml qca c3d)
TARGETS=("$@")
if [ ${#TARGETS[@]} -eq 0 ]; then TARGETS=("${ALL[@]}"); fi
LAUNCHER=()
if command -v ccache >/dev/null; then LAUNCHER=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DSWARMCAP_FUZZ=ON -DSWARMCAP_BUILD_TESTS=OFF -DSWARMCAP_BUILD_BENCH=OFF "${LAUNCHER[@]}" >/dev/null
nice -n 19 cmake --build "$BUILD_DIR" -j "${FUZZ_JOBS:-2}" --target $(printf 'swarmcap_fuzz_%s ' "${TARGETS[@]}")

# Seeds per reader: files from tests/data matching these patterns.
seeds() {
  case "$1" in
    bvh) find tests/data/bvh tests/data/broken/bvh -name '*.bvh' ;;
    asf) find tests/data/asf tests/data/broken/asf -name '*.asf' ;;
    amc) find tests/data/asf tests/data/broken/asf -name '*.amc' ;;
    take_json) find tests/data -name 'take*.json' ;;
    cameras_json) find tests/data/calib tests/data/broken/calib -name '*.json' ;;
    detections_csv) find tests/data/take tests/data/broken/take -name 'detections*.csv' ;;
    truth_csv) find tests/data/take tests/data/broken/take -name 'markers*.csv' ;;
    opencv_yaml) find tests/data/calib tests/data/broken/calib -type f \( -name '*.yml' -o -name 'yaml_*' \) ;;
    toml) find tests/data/calib tests/data/broken/calib -name '*.toml' ;;
    qca) find tests/data/calib tests/data/broken/calib -name '*.qca*' ;;
    c3d) find tests/data/c3d -name '*.c3d' ;;
  esac
  if [ -d "tests/data/fuzz/$1" ]; then find "tests/data/fuzz/$1" -type f; fi
}

mkdir -p "$BUILD_DIR/logs"
for t in "${TARGETS[@]}"; do
  corpus="$BUILD_DIR/corpus/$t"
  crashers="$BUILD_DIR/crashers/$t"
  mkdir -p "$corpus" "$crashers"
  seeds "$t" | while read -r f; do cp -f "$f" "$corpus/seed_$(basename "$f")"; done
  echo "fuzz: $t for ${SECONDS_EACH}s"
  set +e
  nice -n 19 "$BUILD_DIR/fuzz/swarmcap_fuzz_$t" "$corpus" -max_total_time="$SECONDS_EACH" -max_len=65536 \
    -timeout=10 -rss_limit_mb=2048 -artifact_prefix="$crashers/" -print_final_stats=1 \
    >"$BUILD_DIR/logs/$t.log" 2>&1
  rc=$?
  set -e
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$BUILD_DIR/logs/$t.log" | grep -o '[0-9]*$' || echo 0)
  found=$(find "$crashers" -type f | wc -l)
  echo "fuzz: $t exit $rc, ${runs:-0} runs, $found crashers in $crashers (log $BUILD_DIR/logs/$t.log)"
done
