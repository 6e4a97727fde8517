#!/usr/bin/python3
"""Oracle floor of every clip in a mocap folder (docs/RESULTS.md table).

For each clip: `swarmcap synth` (4 views, 25 fps, DR 1, FP 0, no noise),
then `swarmcap fit` with both lock rules; prints a Markdown table of the
floor (mean and max over frames of the per-frame mean marker error, mm).

Usage: scripts/oracle_floor.py [--mocap DIR] [--swarmcap BIN] [--out FILE]
Standard library only; runs with Debian's /usr/bin/python3.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

from mocap_clips import DEFAULT_MOCAP, DEFAULT_SWARMCAP, clip_action, list_clips, synth_command

def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.stderr.write(" ".join(cmd) + "\n" + p.stderr)
        raise SystemExit(p.returncode)
    return p.stdout


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--mocap", default=DEFAULT_MOCAP)
    ap.add_argument("--swarmcap", default=DEFAULT_SWARMCAP)
    ap.add_argument("--out", help="also write the table to this file")
    args = ap.parse_args()
    clips = list_clips(args.mocap)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for clip in clips:
            run(synth_command(args.swarmcap, args.mocap, clip, os.path.join(tmp, "take")))
            res = {}
            for rule in ("clip-mean", "rest"):
                out = run([args.swarmcap, "fit", "--take", os.path.join(tmp, "take"), "--out",
                           os.path.join(tmp, "fit"), "--lock-rule", rule, "--json"])
                res[rule] = json.loads(out)
            rows.append((clip, clip_action(clip), res["clip-mean"]["frames"],
                         res["clip-mean"]["mean_mm"], res["clip-mean"]["max_frame_mean_mm"],
                         res["rest"]["mean_mm"], res["rest"]["max_frame_mean_mm"],
                         res["clip-mean"]["median_ms"]))
    lines = ["| clip | action | frames at 25 fps | floor mean (mm) | floor max (mm) | "
             "locked at rest: mean / max (mm) | fit ms/frame |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r[0]} | {r[1]} | {r[2]} | {r[3]:.1f} | {r[4]:.1f} | {r[5]:.1f} / {r[6]:.1f} | {r[7]:.2f} |")
    text = "\n".join(lines) + "\n"
    sys.stdout.write(text)
    if args.out:
        with open(args.out, "w") as f:
            f.write(text)


if __name__ == "__main__":
    main()
