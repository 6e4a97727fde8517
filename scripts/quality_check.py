#!/usr/bin/python3
"""Floors and failure flags of swarmcap track on noisy takes (docs/RESULTS.md).

Two measurements, each on one clip (or a built-in motion):
  floors: for clean (DR 1, FP 0, no noise) and DR 0.9 / FP 20 % with each
          --noise-mm given: `fit --from-detections` (the floor at that noise),
          `fit` (the oracle floor), `track` (mean error, and the frames it
          flags per status: the calibration of the quality thresholds).
  gap:    a clean take with every detection removed for frames --gap A:B:
          frames flagged inside / outside the gap, and how many frames after
          the detections' return the error is back under 2 x the floor.

Usage: scripts/quality_check.py --motion CLIP [--frames 0:80] [--noise 10,20]
       [--gap 40:60] [--seed 1] [--swarmcap BIN] [--track-args "..."]
Standard library only; runs with Debian's /usr/bin/python3.
"""
import argparse
import csv
import json
import os
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_SWARMCAP = os.path.join(HERE, "..", "build", "bin", "swarmcap")


def run(cmd, ok=(0,)):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode not in ok:
        sys.stderr.write(" ".join(cmd) + "\n" + p.stdout + p.stderr)
        raise SystemExit(p.returncode)
    return p


def per_frame_errors(bin_, truth, markers, tmp):
    path = os.path.join(tmp, "per_frame.csv")
    run([bin_, "eval", "--allow-missing", "--truth", truth, "--estimate", markers, "--per-frame", path])
    with open(path) as f:
        return {int(r["frame"]): float(r["mean_mm"]) for r in csv.DictReader(f)}


def statuses(out):
    with open(os.path.join(out, "frames.csv")) as f:
        return {int(r["frame"]): r["status"] for r in csv.DictReader(f)}


def mean(v):
    return sum(v) / len(v) if v else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--motion", required=True)
    ap.add_argument("--frames", default="0:80")
    ap.add_argument("--noise", default="10,20")
    ap.add_argument("--gap", default="40:60")
    ap.add_argument("--seed", default="1")
    ap.add_argument("--swarmcap", default=DEFAULT_SWARMCAP)
    # The settings RESULTS was measured with (init at the truth, no smoothing:
    # the track defaults of the day); pass --track-args "" for today's defaults.
    ap.add_argument("--track-args", default="--init truth --smooth off")
    ap.add_argument("--skip-floors", action="store_true")
    args = ap.parse_args()
    b = args.swarmcap
    tmp = tempfile.mkdtemp(prefix="swarmcap_quality_")
    try:
        settings = [("clean", [])]
        for n in [x for x in args.noise.split(",") if x]:
            settings.append((f"DR 0.9, FP 20 %, {n} mm",
                             ["--detection-rate", "0.9", "--false-positives", "20", "--noise-mm", n]))
        if args.skip_floors:
            settings = settings[:1]
        print(f"clip {args.motion}, frames {args.frames}, seed {args.seed}")
        print("| detections | oracle floor | detection floor | track mu | track MMTA | tracked / uncertain / lost / recovered |")
        print("|---|---|---|---|---|---|")
        clean_floor = None
        for name, extra in settings:
            take = os.path.join(tmp, "take")
            run([b, "synth", "--motion", args.motion, "--frames", args.frames, "--seed", args.seed,
                 "--out", take] + extra)
            fo, fd, tr = (os.path.join(tmp, x) for x in ("fo", "fd", "tr"))
            oracle = json.loads(run([b, "fit", "--json", "--take", take, "--out", fo]).stdout)
            det = json.loads(run([b, "fit", "--json", "--from-detections", "--take", take, "--out", fd]).stdout)
            if clean_floor is None:
                clean_floor = (det["mean_mm"], take + ".clean")
                shutil.copytree(take, take + ".clean")
            s = json.loads(run([b, "track", "--json", "--quiet", "--seed", args.seed, "--take", take, "--out", tr]
                               + args.track_args.split()).stdout)
            c = s["quality"]["counts"]
            print(f"| {name} | {oracle['mean_mm']:.1f} | {det['mean_mm']:.1f} | {s['eval']['mean_mm']:.1f} | "
                  f"{s['eval']['mmta_pct']:.1f} | {c['tracked']} / {c['uncertain']} / {c['lost']} / {c['recovered']} |")
        # The gap.
        floor, clean = clean_floor
        a, z = (int(x) for x in args.gap.split(":"))
        gap = os.path.join(tmp, "gap")
        shutil.copytree(clean, gap)
        os.remove(os.path.join(gap, "detection_labels.csv"))
        with open(os.path.join(clean, "detections.csv")) as f:
            lines = f.readlines()
        with open(os.path.join(gap, "detections.csv"), "w") as f:
            f.write(lines[0])
            for line in lines[1:]:
                if line.strip() and not a <= int(line.split(",")[0]) < z:
                    f.write(line)
        out = os.path.join(tmp, "gap_out")
        p = run([b, "track", "--quiet", "--seed", args.seed, "--take", gap, "--out", out] + args.track_args.split())
        st = statuses(out)
        err = per_frame_errors(b, os.path.join(gap, "truth.csv"), os.path.join(out, "markers.csv"), tmp)
        inside = sum(1 for f, s in st.items() if a <= f < z and s != "tracked")
        outside = [f for f, s in st.items() if not a <= f < z and s != "tracked"]
        back = next((f for f in sorted(err) if f >= z and err[f] < 2 * floor), None)
        print(f"\ngap {a}-{z - 1}: flagged {inside} of {z - a} inside, {len(outside)} outside {outside}; "
              f"floor {floor:.2f} mm; error < 2 x floor again at frame {back} "
              f"({'n/a' if back is None else back - z} frames after the return); "
              f"error on frames {z}-{z + 5}: " + ", ".join(f"{err[f]:.1f}" for f in range(z, min(z + 6, max(err) + 1))))
        print("stderr: " + p.stderr.strip())
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
