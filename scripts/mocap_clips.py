"""The shared mocap clips as the scripts see them: which clips a folder
holds, each clip's action, and the `swarmcap synth` command that turns one
into a take (an AMC needs its subject's ASF beside it). Imported by
oracle_floor.py and track_experiments.py; standard library only.
"""
import os
import re

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_MOCAP = os.path.join(HERE, "..", "..", "shared", "data", "mocap")
DEFAULT_SWARMCAP = os.path.join(HERE, "..", "build", "bin", "swarmcap")

# File-name actions that the paper calls otherwise.
ACTIONS = {"run": "jog", "runjump": "jump", "stretch-rom": "stretch"}


def clip_action(name):
    """The paper's action of `<source>_<subject>_<action>_<take>.<ext>`; '?' if unnamed so."""
    m = re.match(r"^([a-z]+)_(s\d+|[a-z]+\d*)_([a-z-]+)_", name)
    if not m:
        return "?"
    a = m.group(3)
    return ACTIONS.get(a, a)


def list_clips(mocap):
    """The motion clips (.bvh, .amc) of a folder, sorted by name."""
    return sorted(f for f in os.listdir(mocap) if f.endswith((".bvh", ".amc")))


def synth_command(swarmcap, mocap, clip, out, frames=None):
    """`swarmcap synth` of one clip into take folder `out` (defaults otherwise)."""
    cmd = [swarmcap, "synth", "--motion", os.path.join(mocap, clip), "--out", out]
    if clip.endswith(".amc"):
        subject = "_".join(clip.split("_")[:2])
        cmd += ["--skeleton", os.path.join(mocap, subject + ".asf")]
    if frames:
        cmd += ["--frames", frames]
    return cmd
