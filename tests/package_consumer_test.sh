#!/usr/bin/env bash
# The installed CMake package, used as a user would: install the build tree
# into a fresh prefix, build examples/consumer/ against it with
# -DCMAKE_PREFIX_PATH, track a small take with it and check that it reports
# the same error as `swarmcap track` on the same take.
# Usage: package_consumer_test.sh BUILD_DIR SWARMCAP_BINARY GENERATOR
# SWARMCAP_CONSUMER_LDFLAGS: link flags of the consumer (the sanitizers, for a sanitized build).
set -euo pipefail
build_dir=$1
swarmcap=$2
generator=$3
src_dir=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d "${TMPDIR:-/tmp}/swarmcap_package.XXXXXX")
trap 'rm -rf "$work"' EXIT
prefix=$work/prefix

cmake --install "$build_dir" --prefix "$prefix" > "$work/install.log"
test -f "$prefix/lib/cmake/swarmcap/swarmcapConfig.cmake" || { echo "FAIL: no swarmcapConfig.cmake"; exit 1; }
test -f "$prefix/include/swarmcap/track/tracker.h" || { echo "FAIL: public header not installed"; exit 1; }
if find "$prefix/include" -name '*_internal.h' -o -name '*_test_util.h' | grep -q .; then
  echo "FAIL: private headers installed"; exit 1
fi
test -x "$prefix/bin/swarmcap" || { echo "FAIL: swarmcap not installed"; exit 1; }

cmake -S "$src_dir/examples/consumer" -B "$work/consumer" -G "$generator" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_EXE_LINKER_FLAGS="${SWARMCAP_CONSUMER_LDFLAGS:-}" > "$work/configure.log" || { cat "$work/configure.log"; exit 1; }
cmake --build "$work/consumer" > "$work/build.log" || { cat "$work/build.log"; exit 1; }

"$swarmcap" synth --motion builtin:walk --frames 0:8 --out "$work/take" > /dev/null
got=$("$work/consumer/track_take" "$work/take")
echo "$got"
mu=$(echo "$got" | sed -n 's/^mu_mm //p')
"$swarmcap" track --take "$work/take" --out "$work/track" --init truth --quiet --json > "$work/track.json"
want=$(python3 -c "import json,sys; print('%.3f' % json.load(open(sys.argv[1]))['eval']['mean_mm'])" "$work/track.json")
if [ "$mu" != "$want" ]; then
  echo "FAIL: consumer mu $mu mm, swarmcap track mu $want mm"; exit 1
fi
echo "PASS: consumer built against the installed package; mu $mu mm equals swarmcap track's"
