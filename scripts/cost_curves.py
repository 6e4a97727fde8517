#!/usr/bin/python3
"""Time per tracked frame against the size of the problem (issue 13: cost curves).

For each axis, one built-in take per value (builtin:walk, clean unless the
axis says otherwise, --frames 0:F at 25 fps), tracked with one thread,
--init truth and --smooth off; the per-frame median wall time and the mean
evaluations per frame come from summary.json:

  views      2, 4, 8, 16 views of the pear16 ring (evenly spaced)
  fp         false positives 0, 25, 50, 75, 100 % of the 19 markers per view (4 views)
  particles  stages 1-5 with 20, 40, 80, 160, 320 particles (10 iterations; 4 views)

(The marker count is fixed at the 19 markers of the body model: the tracker
has no model of another marker set yet.)

Usage: scripts/cost_curves.py [--swarmcap BIN] [--frames 50] [--repeats 3]
                              [--out DIR] [--track-args "..."]
Writes DIR/cost_curves.md (the tables) and DIR/cost_curves.png (one panel
per axis: ms per frame and ms per 1,000 evaluations). Standard library and
matplotlib only; Debian's /usr/bin/python3.
"""
import argparse
import json
import os
import shlex
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))

AXES = {
    "views": [("2", ["--views", "0,8"]), ("4", ["--views", "0,4,8,12"]),
              ("8", ["--views", "0,2,4,6,8,10,12,14"]),
              ("16", ["--views", ",".join(str(v) for v in range(16))])],
    "fp": [(str(p), ["--false-positives", str(p)]) for p in (0, 25, 50, 75, 100)],
    "particles": [(str(p), None) for p in (20, 40, 80, 160, 320)],
}


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode not in (0, 4):
        sys.stderr.write(" ".join(cmd) + "\n" + p.stdout + p.stderr)
        raise SystemExit(p.returncode)
    return p.stdout


def median(v):
    v = sorted(v)
    n = len(v)
    return v[n // 2] if n % 2 else 0.5 * (v[n // 2 - 1] + v[n // 2])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--swarmcap", default=os.path.join(HERE, "..", "build", "bin", "swarmcap"))
    ap.add_argument("--frames", type=int, default=50)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", default="cost_curves")
    ap.add_argument("--track-args", default="")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    work = tempfile.mkdtemp(prefix="swarmcap_cost_")
    results = {}
    for axis, values in AXES.items():
        for label, synth_args in values:
            take = os.path.join(work, f"take_{axis}_{label}")
            run([a.swarmcap, "synth", "--motion", "builtin:walk", "--duration-s", str(a.frames / 25.0 + 1),
                 "--frames", f"0:{a.frames}", "--out", take] + (synth_args or []))
            track_args = ["--particles", label] if axis == "particles" else []
            ms, evals = [], []
            for r in range(a.repeats):
                out = os.path.join(work, f"track_{axis}_{label}_{r}")
                s = json.loads(run([a.swarmcap, "track", "--take", take, "--out", out, "--init", "truth",
                                    "--smooth", "off", "--threads", "1", "--quiet", "--json", "--force"]
                                   + track_args + shlex.split(a.track_args)))
                ms.append(s["median_ms"])
                evals.append(s["evaluations_per_frame"]["mean"])
            results.setdefault(axis, []).append((label, median(ms), median(evals)))
            print(f"{axis} {label}: {median(ms):.2f} ms/frame, {median(evals):.0f} evaluations/frame", flush=True)
    names = {"views": "views", "fp": "false positives (% of 19 per view)", "particles": "particles (stages 1-5)"}
    with open(os.path.join(a.out, "cost_curves.md"), "w") as f:
        for axis, rows in results.items():
            f.write(f"| {names[axis]} | ms per frame | evaluations per frame | us per evaluation |\n|---|---|---|---|\n")
            for label, ms, ev in rows:
                f.write(f"| {label} | {ms:.2f} | {ev:.0f} | {1000.0 * ms / ev:.2f} |\n")
            f.write("\n")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("cost_curves: no matplotlib; tables only", file=sys.stderr)
        return 0
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    for ax, (axis, rows) in zip(axes, results.items()):
        x = [float(r[0]) for r in rows]
        ax.plot(x, [r[1] for r in rows], "o-", label="ms per frame")
        ax.plot(x, [1000.0 * r[1] / r[2] for r in rows], "s--", label="us per evaluation")
        ax.set_xlabel(names[axis])
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
        ax.set_xlim(left=0)
        ax.set_xticks(x)
        ax.legend(fontsize=8)
    fig.suptitle("swarmcap track, one thread, builtin:walk, --init truth --smooth off")
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "cost_curves.png"), dpi=90)
    return 0


if __name__ == "__main__":
    sys.exit(main())
