#!/usr/bin/python3
"""Plots of `swarmcap experiment paper` (Figs 3-5 and the error per frame of every action).

Usage: scripts/plot_experiments.py DIR

DIR is an experiment folder (or its staging copy): it reads DIR/fig3_frames.csv,
fig4_frames.csv, fig5_frames.csv and frames_<action>.csv, written by the C++
side, and writes PNGs to DIR/plots/:
  fig3_<tracker>_<likelihood>.png ... one subplot per action, one curve per
      value of the figure's variable (DR, FP, noise), mean error per frame;
  frames_<action>.png ... one subplot per tracker x likelihood, one curve per
      optimizer (Table VII's setting).
Debian's python3 + python3-matplotlib; no other dependency.
"""
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

FIGS = {"fig3": "DR", "fig4": "FP %", "fig5": "noise sigma (mm)"}
TITLES = {"fig3": "Fig. 3: detection rate (FP 0, no noise)",
          "fig4": "Fig. 4: false positives (DR 0.9, noise 20 mm)",
          "fig5": "Fig. 5: noise (DR 0.9, FP 20 %)"}
ACTIONS = ["stretch", "wave", "walk", "jog", "jump", "skip"]


def read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def value(text):
    try:
        v = float(text)
    except ValueError:
        return math.nan
    return v


def ordered(items, order):
    known = [x for x in order if x in items]
    return known + sorted(x for x in items if x not in order)


def grid(n):
    cols = 2 if n == 4 else min(3, n)
    rows = (n + cols - 1) // cols
    return rows, cols


def plot_figure(d, fig, out):
    path = os.path.join(d, fig + "_frames.csv")
    if not os.path.exists(path):
        return []
    rows = read(path)
    written = []
    keys = sorted({(r["tracker"], r["likelihood"]) for r in rows})
    for tracker, lik in keys:
        sel = [r for r in rows if r["tracker"] == tracker and r["likelihood"] == lik]
        actions = ordered({r["action"] for r in sel}, ACTIONS)
        if not actions:
            continue
        nr, nc = grid(len(actions))
        f, axes = plt.subplots(nr, nc, figsize=(4.2 * nc, 3.0 * nr), squeeze=False)
        values = sorted({float(r["value"]) for r in sel}, reverse=(fig == "fig3"))
        for i, a in enumerate(actions):
            ax = axes[i // nc][i % nc]
            for v in values:
                pts = sorted((int(r["frame"]), value(r["mean_mm"])) for r in sel
                             if r["action"] == a and float(r["value"]) == v)
                ax.plot([p[0] for p in pts], [p[1] for p in pts], label="%s %g" % (FIGS[fig], v), lw=1.2)
            ax.set_title(a)
            ax.set_xlabel("frame")
            ax.set_ylabel("mean error (mm)")
            ax.grid(alpha=0.3)
        for j in range(len(actions), nr * nc):
            axes[j // nc][j % nc].axis("off")
        axes[0][0].legend(fontsize=7)
        f.suptitle("%s: %s tracker, %s likelihood" % (TITLES[fig], tracker, lik))
        f.tight_layout()
        name = "%s_%s_%s.png" % (fig, tracker, lik)
        f.savefig(os.path.join(out, name), dpi=80)
        plt.close(f)
        written.append(name)
    return written


def plot_action(d, name, out):
    rows = read(os.path.join(d, name))
    action = name[len("frames_"):-len(".csv")]
    keys = sorted({(r["tracker"], r["likelihood"]) for r in rows})
    if not keys:
        return []
    nr, nc = grid(len(keys))
    f, axes = plt.subplots(nr, nc, figsize=(4.2 * nc, 3.0 * nr), squeeze=False)
    algs = []
    for r in rows:
        if r["algorithm"] not in algs:
            algs.append(r["algorithm"])
    for i, (tracker, lik) in enumerate(keys):
        ax = axes[i // nc][i % nc]
        for alg in algs:
            pts = sorted((int(r["frame"]), value(r["mean_mm"])) for r in rows
                         if r["tracker"] == tracker and r["likelihood"] == lik and r["algorithm"] == alg)
            if pts:
                # Dashed: the algorithms searching all 45 parameters at once.
                unstaged = alg in ("pso", "pf", "apf", "pa") or alg.endswith("-unstaged")
                ax.plot([p[0] for p in pts], [p[1] for p in pts], label=alg, lw=1.2,
                        ls="--" if unstaged else "-")
        ax.set_title("%s tracker, %s" % (tracker, lik))
        ax.set_xlabel("frame")
        ax.set_ylabel("mean error (mm)")
        ax.set_yscale("log")
        ax.grid(alpha=0.3)
    for j in range(len(keys), nr * nc):
        axes[j // nc][j % nc].axis("off")
    axes[0][0].legend(fontsize=7)
    f.suptitle("%s: error per frame (base budget, 25 fps, clean detections)" % action)
    f.tight_layout()
    png = "frames_%s.png" % action
    f.savefig(os.path.join(out, png), dpi=80)
    plt.close(f)
    return [png]


def main():
    if len(sys.argv) != 2 or sys.argv[1] in ("-h", "--help"):
        sys.stderr.write(__doc__)
        return 2
    d = sys.argv[1]
    if not os.path.isdir(d):
        sys.stderr.write("plot_experiments.py: %s is not a folder\n" % d)
        return 2
    out = os.path.join(d, "plots")
    os.makedirs(out, exist_ok=True)
    written = []
    for fig in FIGS:
        written += plot_figure(d, fig, out)
    for name in sorted(os.listdir(d)):
        if name.startswith("frames_") and name.endswith(".csv"):
            written += plot_action(d, name, out)
    print("plot_experiments.py: %d PNG(s) in %s" % (len(written), out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
