#!/usr/bin/env bash
# The viewer in a real browser: `swarmcap view` on a small synthesised take
# (with an estimate whose frames.csv marks frames lost and uncertain), two
# frames rendered by headless Chromium with software WebGL (SwiftShader),
# checked by check_screenshots.py: not blank, different, timeline marked;
# then interact.mjs drives the controls (keys, buttons, play/pause, orbit).
#   view_browser_test.sh SWARMCAP_BINARY WORK_DIR [SCREENSHOT_COPY.png]
# Exits 77 (ctest: skipped) when Chromium or Python's PIL is missing, unless
# SWARMCAP_REQUIRE_BROWSER=1 (scripts/test.sh with SWARMCAP_WITH_VIEWER=1).
set -euo pipefail
bin=$1
work=$2
here=$(cd "$(dirname "$0")" && pwd)
skip() {
  echo "view_browser_test: $1"
  if [ "${SWARMCAP_REQUIRE_BROWSER:-0}" = "1" ]; then exit 1; fi
  exit 77
}
chromium=${SWARMCAP_CHROMIUM:-}
if [ -z "$chromium" ]; then
  for c in chromium chromium-browser google-chrome; do
    if command -v "$c" >/dev/null 2>&1; then chromium=$(command -v "$c"); break; fi
  done
fi
[ -n "$chromium" ] || skip "no chromium (apt-get install chromium; SWARMCAP_WITH_VIEWER=1 bash scripts/setup.sh)"
# Debian's python3-pil belongs to /usr/bin/python3, which may not be the first python3 on PATH.
python=""
for p in /usr/bin/python3 python3; do
  if "$p" -c "import PIL" 2>/dev/null; then python=$p; break; fi
done
[ -n "$python" ] || skip "no python3 with PIL (apt-get install python3-pil)"

rm -rf "$work"
mkdir -p "$work"
"$bin" synth --motion builtin:walk --frames 0:10 --out "$work/take" > /dev/null
"$bin" fit --take "$work/take" --out "$work/fit" > /dev/null
# An estimate: the fit's markers, and a frames.csv with the status column
# (frame 3 lost, frames 6-7 uncertain).
mkdir -p "$work/estimate"
cp "$work/fit/markers.csv" "$work/estimate/"
{
  echo "frame,fitness,evaluations,ms,support,reproj_px,status"
  for f in $(seq 0 9); do
    s=ok
    if [ "$f" = 3 ]; then s=lost; fi
    if [ "$f" = 6 ] || [ "$f" = 7 ]; then s=uncertain; fi
    echo "$f,1.0,100,1.0,19,0.5,$s"
  done
} > "$work/estimate/frames.csv"
"$bin" view --take "$work/take" --estimate "$work/estimate" --out "$work/view"

shoot() {  # frame, png
  # --virtual-time-budget lets the module scripts run before the capture;
  # the background-networking flags keep Chromium off the (closed) network.
  timeout 120 "$chromium" --headless --no-sandbox --disable-gpu --use-angle=swiftshader \
    --enable-unsafe-swiftshader --disable-quic --no-first-run --disable-background-networking \
    --disable-component-update --disable-sync --hide-scrollbars --user-data-dir="$work/profile_$1" \
    --window-size=800,600 --virtual-time-budget=5000 --screenshot="$2" \
    "file://$work/view/index.html?frame=$1" > "$work/chromium_$1.log" 2>&1 || {
    cat "$work/chromium_$1.log"
    exit 1
  }
}
shoot 0 "$work/frame0.png"
shoot 9 "$work/frame9.png"
"$python" "$here/check_screenshots.py" "$work/frame0.png" "$work/frame9.png"
if [ $# -ge 3 ]; then cp "$work/frame0.png" "$3"; fi
# The controls, driven by playwright-core (a dev dependency in viewer/, installed by npm ci).
if command -v node >/dev/null 2>&1 && [ -f "$here/../../viewer/node_modules/playwright-core/package.json" ]; then
  node "$here/interact.mjs" "$chromium" "$work/view/index.html" 10
else
  skip "screenshots ok; controls not tested: no node or viewer/node_modules/playwright-core (npm ci in viewer/)"
fi
