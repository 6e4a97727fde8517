#!/usr/bin/python3
"""What `swarmcap track --smooth` costs and buys (docs/RESULTS.md, "Smoothing").

For each clip: `swarmcap synth` of frames A:B (4 views, 25 fps, seed 1),
clean (DR 1, FP 0, no noise) and noisy (DR 0.9, FP 20 %, noise 20 mm);
`swarmcap fit` of the clean take (the oracle floor); then `swarmcap track`
(apso, base config, --init truth, seed 1, one thread) with each --smooth
mode. The tracking is the same in every mode (the smoother does not feed
back), so the modes differ only in the smoothing. Prints a Markdown table:
mu and MMTA per mode, and the smoother's milliseconds per frame beside the
tracker's.

Usage: scripts/smoothing_table.py [--mocap DIR] [--swarmcap BIN] [--frames A:B]
                                  [--clips a.bvh,b.bvh] [--modes off,lag:5,offline]
                                  [--seed N] [--out FILE]
Standard library only; runs with Debian's /usr/bin/python3.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

from mocap_clips import DEFAULT_MOCAP, DEFAULT_SWARMCAP, clip_action, synth_command

CONDITIONS = {
    "clean": [],
    "DR 0.9, FP 20 %, 20 mm": ["--detection-rate", "0.9", "--false-positives", "20", "--noise-mm", "20"],
}


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(" ".join(cmd) + "\n" + p.stderr)
    return p.stdout


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--mocap", default=DEFAULT_MOCAP)
    ap.add_argument("--swarmcap", default=DEFAULT_SWARMCAP)
    ap.add_argument("--frames", default="0:100")
    ap.add_argument("--clips", default="cmu_s02_walk_t01.bvh,accad_female1_run_C03.bvh,cmu_s141_wave_t16.bvh")
    ap.add_argument("--modes", default="off,lag:5,offline")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default="-")
    args = ap.parse_args()
    modes = args.modes.split(",")
    rows = []
    with tempfile.TemporaryDirectory(prefix="swarmcap_smooth_") as tmp:
        for clip in args.clips.split(","):
            for ci, (cond, extra) in enumerate(CONDITIONS.items()):
                take = os.path.join(tmp, "%s.%d.take" % (clip, ci))
                run(synth_command(args.swarmcap, args.mocap, clip, take, args.frames) +
                    ["--seed", str(args.seed)] + extra)
                floor = ""
                if not extra:
                    fit = json.loads(run([args.swarmcap, "fit", "--take", take, "--out", take + ".fit", "--json"]))
                    floor = "%.1f" % fit["mean_mm"]
                res = {}
                for mode in modes:
                    s = json.loads(run([args.swarmcap, "track", "--take", take, "--out", take + "." + mode.replace(":", "_"),
                                        "--seed", str(args.seed), "--init", "truth", "--threads", "1", "--quiet",
                                        "--json", "--smooth", mode]))
                    res[mode] = s
                    print(clip, cond, mode, "%.2f mm" % s["eval"]["mean_mm"], file=sys.stderr)
                rows.append((clip, cond, floor, res))
    lines = ["| clip | detections | floor (mm) | " +
             " | ".join("mu `%s` (mm)" % m for m in modes) + " | MMTA " + " / ".join(modes) + " (%) | " +
             "tracker ms/frame (median) | " + " | ".join("+ms/frame `%s`" % m for m in modes if m != "off") + " |",
             "|" + "---|" * (5 + len(modes) + len([m for m in modes if m != "off"]))]
    for clip, cond, floor, res in rows:
        mus = " | ".join("%.2f" % res[m]["eval"]["mean_mm"] for m in modes)
        mmta = " / ".join("%.1f" % res[m]["eval"]["mmta_pct"] for m in modes)
        ms = " | ".join("%.2f" % res[m]["smooth"]["ms_per_frame"] for m in modes if m != "off")
        lines.append("| %s (%s) | %s | %s | %s | %s | %.1f | %s |" %
                     (clip, clip_action(clip), cond, floor, mus, mmta, res[modes[0]]["median_ms"], ms))
    text = "\n".join(lines) + "\n"
    if args.out == "-":
        sys.stdout.write(text)
    else:
        with open(args.out, "w") as f:
            f.write(text)


if __name__ == "__main__":
    main()
