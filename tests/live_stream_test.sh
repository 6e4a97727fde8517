#!/bin/bash
# swarmcap live end to end (tests/CMakeLists.txt): a 1,000-frame take at
# 120 Hz streamed over TCP at 120 Hz, every pose must arrive, in order; its
# first 100 poses must be those of `track --smooth off` (the same tracker);
# the same over stdin for 100 frames. Usage: live_stream_test.sh SWARMCAP WORKDIR
set -euo pipefail
swarmcap=$1
work=$2
here=$(cd "$(dirname "$0")/.." && pwd)
rm -rf "$work"
mkdir -p "$work"
"$swarmcap" synth --motion builtin:walk --fps 120 --duration-s 9 --frames 0:1000 --out "$work/take" > /dev/null
"$swarmcap" track --take "$work/take" --frames 0:100 --smooth off --quiet --out "$work/track" > /dev/null
/usr/bin/python3 "$here/scripts/live_stream.py" "$swarmcap" "$work/take" --rate 120 --mode tcp \
  --compare "$work/track/poses.csv" --json "$work/tcp.json"
/usr/bin/python3 "$here/scripts/live_stream.py" "$swarmcap" "$work/take" --rate 120 --mode stdin --frames 100 \
  --compare "$work/track/poses.csv" --json "$work/stdin.json"
