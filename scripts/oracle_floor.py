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
import re
import subprocess
import sys
import tempfile

ACTIONS = {"run": "jog", "runjump": "jump", "stretch-rom": "stretch"}


def clip_action(name):
    m = re.match(r"^([a-z]+)_(s\d+|[a-z]+\d*)_([a-z-]+)_", name)
    if not m:
        return "?"
    a = m.group(3)
    return ACTIONS.get(a, a)


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.stderr.write(" ".join(cmd) + "\n" + p.stderr)
        raise SystemExit(p.returncode)
    return p.stdout


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--mocap", default=os.path.join(here, "..", "..", "shared", "data", "mocap"))
    ap.add_argument("--swarmcap", default=os.path.join(here, "..", "build", "bin", "swarmcap"))
    ap.add_argument("--out", help="also write the table to this file")
    args = ap.parse_args()
    clips = sorted(f for f in os.listdir(args.mocap) if f.endswith((".bvh", ".amc")))
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for clip in clips:
            path = os.path.join(args.mocap, clip)
            cmd = [args.swarmcap, "synth", "--motion", path, "--out", os.path.join(tmp, "take")]
            if clip.endswith(".amc"):
                subject = clip.split("_")[0] + "_" + clip.split("_")[1]
                cmd += ["--skeleton", os.path.join(args.mocap, subject + ".asf")]
            run(cmd)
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
