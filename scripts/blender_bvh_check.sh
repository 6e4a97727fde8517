#!/usr/bin/env bash
# Every kind of motion.bvh swarmcap writes, imported in headless Blender and
# compared joint by joint with the markers.csv beside it
# (scripts/blender_bvh_check.py; 0.02 mm tolerance):
#
#   bash scripts/blender_bvh_check.sh [SWARMCAP] [WORKDIR]
#
# Takes are synthesised (8 frames each) from: the built-in walk; a BVH clip
# (the built-in walk's tracked motion.bvh, read back as a clip); and, when
# ../shared/data/mocap (or $SWARMCAP_MOCAP_DIR) is there, real clips: CMU,
# CMU-MRL and ACCAD BVH files and a CMU ASF/AMC pair. Each take is tracked
# (a small budget: only the BVH writer is under test) and its motion.bvh
# checked ($SWARMCAP_BLENDER_CLIPS: other clips of the shared folder, by
# file name). Prints one line per case and a table; exit 0 when every case is
# within the tolerance, 1 otherwise, 3 when Blender is not installed.
set -u
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
swarmcap=${1:-"$here/../build/bin/swarmcap"}
work=${2:-"$(mktemp -d /tmp/swarmcap_blender.XXXXXX)"}
mocap=${SWARMCAP_MOCAP_DIR:-"$here/../../shared/data/mocap"}
blender=${BLENDER:-blender}
if ! command -v "$blender" >/dev/null 2>&1; then
  echo "blender_bvh_check: Blender is not installed (SWARMCAP_WITH_BLENDER=1 bash scripts/setup.sh)" >&2
  exit 3
fi
[ -x "$swarmcap" ] || { echo "blender_bvh_check: no swarmcap binary at $swarmcap" >&2; exit 2; }
mkdir -p "$work"
track_args=(--quiet --particles 10 --iterations 3 --head-particles 5 --head-iterations 3 --init truth
            --smooth off --force)
failed=0
table=""

# check NAME MOTION [synth options...]: synth -> track -> Blender.
check() {
  local name=$1 motion=$2
  shift 2
  local d="$work/$name"
  rm -rf "$d"
  if ! "$swarmcap" synth --motion "$motion" --frames 0:8 --out "$d/take" "$@" >"$d.log" 2>&1; then
    echo "$name: synth failed: $(tail -n 1 "$d.log")"
    failed=1
    return
  fi
  if ! "$swarmcap" track --take "$d/take" --out "$d/track" "${track_args[@]}" >>"$d.log" 2>&1; then
    echo "$name: track failed: $(tail -n 1 "$d.log")"
    failed=1
    return
  fi
  "$swarmcap" info --json "$d/take/subject.bvh" 2>/dev/null |
    python3 -c 'import json,sys; json.dump(json.load(sys.stdin)["body_model"]["joints"], open(sys.argv[1], "w"))' \
      "$d/joints.json"
  "$blender" -b --factory-startup --python "$here/blender_bvh_check.py" -- "$d/track/motion.bvh" \
    "$d/track/markers.csv" --joints "$d/joints.json" --json "$d/blender.json" >"$d/blender.log" 2>&1
  local rc=$?
  local line
  line=$(grep '^blender_bvh_check:' "$d/blender.log" | tail -n 1)
  echo "$name: ${line:-no result (see $d/blender.log)}"
  if [ $rc -ne 0 ]; then
    failed=1
    tail -n 5 "$d/blender.log"
  fi
  table+=$(python3 -c 'import json,sys
try:
    j = json.load(open(sys.argv[1]))
    print("| %s | %s | %d | %d | %.6f | %.6f |" % (sys.argv[2], sys.argv[3], j["frames"], j["markers_compared"], j["max_mm"], j["mean_mm"]))
except Exception:
    print("| %s | %s | - | - | failed | failed |" % (sys.argv[2], sys.argv[3]))' "$d/blender.json" "$name" "$(basename "$motion")")$'\n'
}

check builtin_walk builtin:walk
# A take made from a BVH clip: the built-in walk's tracked motion.bvh, read back.
if [ -f "$work/builtin_walk/track/motion.bvh" ]; then
  cp "$work/builtin_walk/track/motion.bvh" "$work/walk_clip.bvh"
  check bvh_clip "$work/walk_clip.bvh"
fi
if [ -d "$mocap" ]; then
  clips=${SWARMCAP_BLENDER_CLIPS:-"cmu_s02_walk_t01.bvh cmumrl_s16_jump_t01.bvh accad_female1_walk_B03.bvh
                                   cmu_s02_walk_t01.amc cmu_s127_run_t03.amc"}
  for clip in $clips; do
    [ -f "$mocap/$clip" ] && check "${clip%.*}_${clip##*.}" "$mocap/$clip"
  done
else
  echo "blender_bvh_check: $mocap not found: the real clips are skipped"
fi
echo
echo "| case | motion | frames | markers | max mm | mean mm |"
echo "|---|---|---|---|---|---|"
printf '%s' "$table"
exit $failed
