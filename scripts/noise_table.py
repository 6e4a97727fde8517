#!/usr/bin/python3
"""swarmcap track against the detection floor on noisy takes (issue 10 parts 2 and 5).

For every clip, seed and detection setting: synthesises a take, fits the
per-frame detection floor (`fit --from-detections`), tracks it with each
--smooth mode (`track --init truth`, the seed as the tracker's seed) and
prints one markdown row: floor, then mu / MMTA per mode, and the take's
noise estimate (summary.json noise.px) when the tracker reports one.

Settings (--settings, comma-separated):
  clean     DR 1, FP 0, no noise
  n10 n20 n40  DR 0.9, FP 20 %, noise 10 / 20 / 40 mm
  fp40      DR 0.9, FP 40 %, noise 20 mm
  dr06      DR 0.6, FP 0, no noise
  fps12     clean at 12 fps

Usage: scripts/noise_table.py [--clips a.bvh,b.bvh] [--seeds 1,2] [--frames 0:60]
       [--settings clean,n20] [--modes off,offline,lag:5] [--track-args "..."]
       [--swarmcap BIN] [--cache DIR]
Takes and floors are cached in --cache (they depend on the synth arguments
only), so a rerun with another binary re-tracks only. Standard library only;
runs with Debian's /usr/bin/python3.
"""
import argparse
import json
import os
import shlex
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_SWARMCAP = os.path.join(HERE, "..", "build", "bin", "swarmcap")
MOCAP = os.path.join(HERE, "..", "..", "shared", "data", "mocap")

SETTINGS = {
    "clean": [],
    "n10": ["--detection-rate", "0.9", "--false-positives", "20", "--noise-mm", "10"],
    "n20": ["--detection-rate", "0.9", "--false-positives", "20", "--noise-mm", "20"],
    "n40": ["--detection-rate", "0.9", "--false-positives", "20", "--noise-mm", "40"],
    "fp40": ["--detection-rate", "0.9", "--false-positives", "40", "--noise-mm", "20"],
    "dr06": ["--detection-rate", "0.6"],
    "fps12": ["--fps", "12"],
}


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode not in (0, 4):
        sys.stderr.write(" ".join(cmd) + "\n" + p.stdout + p.stderr)
        raise SystemExit(p.returncode)
    return p.stdout


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--clips", default="cmu_s02_walk_t01.bvh,accad_female1_run_C03.bvh,cmu_s141_wave_t16.bvh")
    ap.add_argument("--seeds", default="1,2")
    ap.add_argument("--frames", default="0:60")
    ap.add_argument("--settings", default="n20")
    ap.add_argument("--modes", default="off")
    ap.add_argument("--track-args", default="")
    ap.add_argument("--swarmcap", default=DEFAULT_SWARMCAP)
    ap.add_argument("--cache", default=os.path.join(tempfile.gettempdir(), "swarmcap_noise_table"))
    args = ap.parse_args()
    b = args.swarmcap
    os.makedirs(args.cache, exist_ok=True)
    modes = [m for m in args.modes.split(",") if m]
    head = "| clip | setting | seed | floor |" + "".join(f" {m} mu / MMTA |" for m in modes) + " noise px |"
    print(head)
    print("|" + "---|" * (head.count("|") - 1))
    sums = {}
    for setting in args.settings.split(","):
        for clip in args.clips.split(","):
            for seed in args.seeds.split(","):
                name = f"{os.path.splitext(clip)[0]}_{setting}_{args.frames.replace(':', '-')}_s{seed}"
                take = os.path.join(args.cache, name)
                if not os.path.exists(os.path.join(take, "take.json")):
                    run([b, "synth", "--motion", os.path.join(MOCAP, clip), "--frames", args.frames, "--seed", seed,
                         "--out", take, "--force"] + SETTINGS[setting])
                floor_file = take + ".floor.json"
                if not os.path.exists(floor_file):
                    with tempfile.TemporaryDirectory() as d:
                        out = run([b, "fit", "--take", take, "--out", os.path.join(d, "fit"), "--json"] +
                                  (["--from-detections"] if setting != "clean" and setting != "fps12" else []))
                    with open(floor_file, "w") as f:
                        f.write(out)
                with open(floor_file) as f:
                    floor = json.load(f)["mean_mm"]
                row = f"| {clip} | {setting} | {seed} | {floor:.1f} |"
                noise = ""
                for m in modes:
                    with tempfile.TemporaryDirectory() as d:
                        out = run([b, "track", "--take", take, "--out", os.path.join(d, "o"), "--init", "truth",
                                   "--seed", seed, "--threads", "1", "--quiet", "--json", "--smooth", m] +
                                  shlex.split(args.track_args))
                    s = json.loads(out)
                    e = s["eval"]
                    row += f" {e['mean_mm']:.1f} / {e['mmta_pct']:.1f} |"
                    sums.setdefault((setting, m), []).append((e["mean_mm"], floor))
                    if "noise" in s and not noise:
                        noise = f"{s['noise']['px']:.2f}"
                print(row + f" {noise} |", flush=True)
    for (setting, m), v in sums.items():
        mu = sum(x for x, _ in v) / len(v)
        fl = sum(y for _, y in v) / len(v)
        worst = max(x / y for x, y in v)
        print(f"mean {setting} {m}: mu {mu:.1f} mm, floor {fl:.1f} mm, worst mu/floor {worst:.2f}")


if __name__ == "__main__":
    main()
