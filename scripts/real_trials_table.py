#!/usr/bin/python3
"""The real-trial table of docs/RESULTS.md ("Label, then solve"): every shared
recording, clean and noisy, tracked from its 2-D detections on pear16 and on
the Qualisys rig and from its 3-D points, against the subject's floors.

Per trial: `swarmcap subject` on the first 2 s, `synth --markers` of the rest
(--frames 240:END), `fit --subject` (the marker floor and the 2-D labelling
floor), `track --subject` (2-D; --init auto --threads 1) and `track --subject
--input points` (pear16 only: the points do not depend on the rig), each
labelling scored by `swarmcap eval --labels`. "noisy" = DR 0.9, FP 20 %,
10 mm on the detections and (--perturb-points) the points, seed 1.

Usage: scripts/real_trials_table.py [--swarmcap BIN] [--shared DIR] [--work DIR]
       [--track-args "..."]
Prints one Markdown row per run. Standard library only; Debian's /usr/bin/python3.
"""
import argparse
import json
import os
import shlex
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
TRIALS = [("squat", "nimble_squat.c3d", 480), ("walk", "pycgm_walk_movement_trial.c3d", 323),
          ("CMU punch", "cmu_s02_punch_t05.c3d", 480)]
NOISY = ["--detection-rate", "0.9", "--false-positives", "20", "--noise-mm", "10", "--seed", "1", "--perturb-points"]


def run_json(cmd):
    out = subprocess.run(cmd, check=True, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True).stdout
    return json.loads(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--swarmcap", default=os.path.join(HERE, "..", "build", "bin", "swarmcap"))
    ap.add_argument("--shared", default=os.path.join(HERE, "..", "..", "shared"))
    ap.add_argument("--work", default=None, help="folder for the takes and outputs (default: a temporary one)")
    ap.add_argument("--track-args", default="", help="more `track` options for every run")
    a = ap.parse_args()
    markers = os.path.join(a.shared, "data", "markers")
    qca = os.path.join(a.shared, "data", "mocap", "calib_pose2sim_4cam_qualisys.qca.txt")
    if not os.path.isdir(markers):
        sys.exit(f"real_trials_table: {markers}: no such folder (the shared recordings)")
    work = a.work or tempfile.mkdtemp(prefix="swarmcap_real_trials_")
    extra = shlex.split(a.track_args)
    s = a.swarmcap
    print("| trial | input, rig | floor mu | labelling floor F1 | mu / MMTA / labels F1 | ms per frame |")
    print("|---|---|---|---|---|---|")
    for name, c3d, end in TRIALS:
        key = name.split()[0].lower()
        path = os.path.join(markers, c3d)
        subject = os.path.join(work, f"S_{key}")
        if not os.path.isdir(subject):
            subprocess.run([s, "subject", "--c3d", path, "--quiet", "--out", subject], check=True)
        for cond in ("clean", "noisy"):
            for rig in ("pear16", "qualisys"):
                take = os.path.join(work, f"T_{key}_{cond}_{rig}")
                cmd = [s, "synth", "--markers", path, "--frames", f"240:{end}", "--out", take, "--force"]
                cmd += (NOISY if cond == "noisy" else []) + (["--rig", qca] if rig == "qualisys" else [])
                subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                fit = run_json([s, "fit", "--take", take, "--subject", subject, "--json", "--force",
                                "--out", take + "_fit"])
                runs = [("2-D " + rig, "detections", [])]
                if rig == "pear16":
                    runs.append(("3-D points", "points", ["--input", "points"]))
                for label, rows, flags in runs:
                    out = take + "_" + rows
                    t = run_json([s, "track", "--take", take, "--subject", subject, "--init", "auto", "--threads",
                                  "1", "--quiet", "--json", "--force", "--out", out] + flags + extra)
                    score = run_json([s, "eval", "--take", take, "--labels", os.path.join(out, "labels.csv"),
                                      "--labels-of", rows, "--json"])
                    floor_f1 = f"{fit['label_floor']['f1']:.4f}" if rows == "detections" else ""
                    e = t["eval"]
                    print(f"| {name} {cond} | {label} | {fit['mean_mm']:.2f} | {floor_f1} | "
                          f"{e['mean_mm']:.2f} / {e['mmta_pct']:.1f} / {score['labels']['f1']:.4f} | "
                          f"{t['ms_per_frame']['median']:.2f} |", flush=True)
    if not a.work:
        print(f"(outputs in {work})")


if __name__ == "__main__":
    main()
