#!/usr/bin/python3
"""The tracker on every shared mocap clip (docs/RESULTS.md, issue 4).

For each clip of the mocap folder: `swarmcap synth` (4 views, 25 fps, DR 1,
FP 0, no noise), `swarmcap fit` (the oracle floor), then `swarmcap track`
with the robust and the epipolar likelihood (apso, base config, --init
truth) for seeds 1..N, and once with --init auto (robust, seed 1). Prints a
Markdown table: per likelihood the median over seeds of mu, sigma, MMTA and
MMTP with the min-max range of mu, the auto-init MMTA and mu, and the
median milliseconds per frame of the robust runs.

Usage: scripts/track_experiments.py [--mocap DIR] [--swarmcap BIN] [--seeds N]
                                    [--quick] [--frames A:B] [--jobs J] [--clips TEXT]
                                    [--track-args "ARGS"] [--out FILE]
Standard library only; runs with Debian's /usr/bin/python3.
"""
import argparse
import concurrent.futures
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

from mocap_clips import DEFAULT_MOCAP, DEFAULT_SWARMCAP, clip_action, list_clips, synth_command

def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(" ".join(cmd) + "\n" + p.stderr)
    return p.stdout


def track(args, take, out, likelihood, seed, init):
    cmd = [args.swarmcap, "track", "--take", take, "--out", out, "--algorithm", "apso",
           "--likelihood", likelihood, "--config", "base", "--seed", str(seed), "--init", init,
           "--threads", "1", "--quiet", "--json"] + args.track_args.split()
    s = json.loads(run(cmd))
    e = s["eval"]
    return {"mu": e["mean_mm"], "sigma": e["std_mm"], "mmta": e["mmta_pct"], "mmtp": e["mmtp_mm"],
            "ms": s["median_ms"]}


def one_clip(args, clip, tmp):
    base = os.path.join(tmp, re.sub(r"[^A-Za-z0-9_.-]", "_", clip))
    take = base + ".take"
    run(synth_command(args.swarmcap, args.mocap, clip, take, args.frames))
    floor = json.loads(run([args.swarmcap, "fit", "--take", take, "--out", base + ".fit", "--json"]))
    res = {"clip": clip, "action": clip_action(clip), "frames": floor["frames"], "floor": floor["mean_mm"]}
    for lik in ("robust", "epipolar"):
        res[lik] = [track(args, take, base + ".%s.%d" % (lik, s), lik, s, "truth")
                    for s in range(1, args.seeds + 1)] if lik in args.likelihoods else []
    res["auto"] = track(args, take, base + ".auto", "robust", 1, "auto") if not args.no_auto else None
    return res


def med(runs, key):
    v = [r[key] for r in runs if r[key] is not None]
    return statistics.median(v) if v else float("nan")


def rng(runs, key):
    v = [r[key] for r in runs if r[key] is not None]
    return (min(v), max(v)) if v else (float("nan"), float("nan"))


def cells(runs):
    if not runs:
        return ["-"] * 4
    lo, hi = rng(runs, "mu")
    mu = "%.1f" % med(runs, "mu") if len(runs) == 1 else "%.1f (%.1f-%.1f)" % (med(runs, "mu"), lo, hi)
    lo, hi = rng(runs, "mmta")
    mmta = "%.1f" % med(runs, "mmta") if len(runs) == 1 else "%.1f (%.1f-%.1f)" % (med(runs, "mmta"), lo, hi)
    return [mu, "%.1f" % med(runs, "sigma"), mmta, "%.1f" % med(runs, "mmtp")]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--mocap", default=DEFAULT_MOCAP)
    ap.add_argument("--swarmcap", default=DEFAULT_SWARMCAP)
    ap.add_argument("--seeds", type=int, default=5, help="seeds 1..N per likelihood (default 5)")
    ap.add_argument("--quick", action="store_true", help="first 25 frames of every clip, 2 seeds")
    ap.add_argument("--frames", help="synth --frames A:B (frames at 25 fps)")
    ap.add_argument("--jobs", type=int, default=1, help="clips processed at once (default 1)")
    ap.add_argument("--clips", help="only the clips whose name contains one of these (comma-separated)")
    ap.add_argument("--track-args", default="", help="extra arguments for every `swarmcap track`")
    ap.add_argument("--out", help="also write the table to this file")
    ap.add_argument("--likelihoods", default="robust,epipolar", help="comma-separated (default both)")
    ap.add_argument("--no-auto", action="store_true", help="skip the --init auto runs")
    args = ap.parse_args()
    args.likelihoods = args.likelihoods.split(",")
    args.clips = args.clips.split(",") if args.clips else None
    if args.quick:
        args.frames = args.frames or "0:25"
        args.seeds = min(args.seeds, 2)
    clips = list_clips(args.mocap)
    if args.clips:
        clips = [c for c in clips if any(t in c for t in args.clips)]
    t0 = time.time()
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
            futures = {pool.submit(one_clip, args, c, tmp): c for c in clips}
            for f in concurrent.futures.as_completed(futures):
                c = futures[f]
                try:
                    rows[c] = f.result()
                    sys.stderr.write("done %s (%.0f s)\n" % (c, time.time() - t0))
                except (RuntimeError, OSError, ValueError, KeyError) as e:
                    sys.stderr.write("FAILED %s: %s\n" % (c, e))
    n = args.seeds
    lines = ["Tracker on the shared clips: 4 views, 25 fps, DR 1, FP 0, no noise; apso, base config, "
             "--init truth, seeds 1..%d (median over seeds, min-max in brackets); auto: --init auto, "
             "robust, seed 1.%s%s All errors in mm, MMTA in %%." %
             (n, " Frames " + args.frames + "." if args.frames else "",
              " Track arguments: `" + args.track_args + "`." if args.track_args else ""),
             "",
             "| clip | action | frames | floor mu | robust mu | robust sigma | robust MMTA | robust MMTP | "
             "epipolar mu | epipolar sigma | epipolar MMTA | epipolar MMTP | auto MMTA | auto mu | ms/frame |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for c in clips:
        if c not in rows:
            lines.append("| %s | %s | failed |" % (c, clip_action(c)))
            continue
        r = rows[c]
        auto = ["%.1f" % r["auto"]["mmta"], "%.1f" % r["auto"]["mu"]] if r["auto"] else ["-", "-"]
        timed = r["robust"] or r["epipolar"]
        cols = [c, r["action"], str(r["frames"]), "%.1f" % r["floor"]] + cells(r["robust"]) + \
            cells(r["epipolar"]) + auto + ["%.1f" % med(timed, "ms")]
        lines.append("| " + " | ".join(cols) + " |")
    text = "\n".join(lines) + "\n"
    sys.stdout.write(text)
    if args.out:
        with open(args.out, "w") as f:
            f.write(text)


if __name__ == "__main__":
    main()
