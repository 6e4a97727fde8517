"""Imports a BVH in headless Blender and compares its joints with swarmcap's markers.csv.

    blender -b --python scripts/blender_bvh_check.py -- BVH MARKERS_CSV [--joints JSON]
            [--tolerance-mm 0.02] [--json OUT]

BVH is a motion.bvh that `swarmcap track` wrote (metres, `export --bvh-units m`),
MARKERS_CSV the markers.csv beside it: the model's 19 markers, joint centres and
limb ends, in the same frames. Blender's own BVH importer (io_anim_bvh) reads the
file; for every frame the script evaluates the pose and takes each bone's head
(the joint's centre) and, for a bone that ends in an End Site, its tail (the limb
end), maps them back from Blender's Z-up world to the BVH's Y-up frame, and
compares them with the markers. --joints is a JSON object {marker: BVH joint}
(the `body_model.joints` of `swarmcap info --json subject.bvh`; a key ending in
`_end`, e.g. `l_hand_end`, names the joint whose End Site is the marker `l_hand`,
`head_end` the marker `head_top`); without it, each marker is matched to the
bone head or End-Site tail nearest to it in the first frame.

Prints the maximum and mean difference in mm per marker and over all, and exits
with 1 when the maximum exceeds --tolerance-mm (default 0.02 mm), 2 on bad
arguments or a file Blender cannot import.

Blender 3.4's importer opens the file with mode 'rU', which Python 3.11 removed:
the script gives the importer's module an open() that drops the 'U'.
"""
import builtins
import csv
import json
import math
import sys


def fail(message, code=2):
    print("blender_bvh_check: " + message, file=sys.stderr)
    sys.stdout.flush()
    sys.exit(code)


def parse_args(argv):
    args = argv[argv.index("--") + 1:] if "--" in argv else []
    opts = {"tolerance_mm": 0.02, "joints": None, "json": None}
    pos = []
    i = 0
    while i < len(args):
        a = args[i]
        if a in ("--tolerance-mm", "--joints", "--json"):
            if i + 1 >= len(args):
                fail(a + " needs a value")
            key = a[2:].replace("-", "_")
            opts[key] = float(args[i + 1]) if key == "tolerance_mm" else args[i + 1]
            i += 2
            continue
        pos.append(a)
        i += 1
    if len(pos) != 2:
        fail("usage: blender -b --python blender_bvh_check.py -- BVH MARKERS_CSV [--joints JSON] "
             "[--tolerance-mm MM] [--json OUT]")
    opts["bvh"], opts["markers"] = pos
    return opts


def read_markers(path):
    frames = {}
    try:
        with open(path, newline="") as f:
            reader = csv.DictReader(f)
            if reader.fieldnames != ["frame", "marker", "x", "y", "z"]:
                fail(f"{path}:1: expected header frame,marker,x,y,z, got {reader.fieldnames}")
            for row in reader:
                frames.setdefault(int(row["frame"]), {})[row["marker"]] = (
                    float(row["x"]), float(row["y"]), float(row["z"]))
    except OSError as e:
        fail(f"{path}: {e.strerror}")
    if not frames:
        fail(f"{path}: no marker rows")
    return [frames[k] for k in sorted(frames)]


def patch_importer_open():
    # Python 3.11 removed the 'U' mode that Blender 3.4's import_bvh passes to open().
    import io_anim_bvh.import_bvh as import_bvh

    def open_without_u(file, mode="r", *args, **kwargs):
        return builtins.open(file, mode.replace("U", ""), *args, **kwargs)

    import_bvh.open = open_without_u


def main():
    opts = parse_args(sys.argv)
    markers = read_markers(opts["markers"])
    import bpy
    from bpy_extras.io_utils import axis_conversion

    patch_importer_open()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    try:
        result = bpy.ops.import_anim.bvh(filepath=opts["bvh"], global_scale=1.0, rotate_mode="NATIVE",
                                         axis_forward="-Z", axis_up="Y", use_fps_scale=False,
                                         update_scene_fps=True, update_scene_duration=True, frame_start=1)
    except Exception as e:  # the importer's own error (a RuntimeError with its report)
        fail(f"{opts['bvh']}: Blender could not import it: {e}")
    if "FINISHED" not in result:
        fail(f"{opts['bvh']}: Blender could not import it ({result})")
    arms = [o for o in bpy.context.scene.objects if o.type == "ARMATURE"]
    if len(arms) != 1:
        fail(f"{opts['bvh']}: expected one armature after the import, got {len(arms)}")
    arm = arms[0]
    action = arm.animation_data.action if arm.animation_data else None
    first, last = (int(round(action.frame_range[0])), int(round(action.frame_range[1]))) if action else (1, 1)
    n_blender = last - first + 1
    # Blender's world from the BVH's frame (the importer's axis conversion):
    # its inverse maps the evaluated positions back to the BVH's axes.
    bvh_from_world = axis_conversion(from_forward="-Z", from_up="Y").to_4x4().inverted() @ arm.matrix_world
    bones = arm.pose.bones
    ends = {b.name for b in arm.data.bones if not b.children}

    def points():
        p = {}
        for b in bones:
            p[b.name] = bvh_from_world @ b.head
            if b.name in ends:
                p[b.name + "/end"] = bvh_from_world @ b.tail
        return p

    # The marker -> point correspondence.
    if opts["joints"]:
        with open(opts["joints"]) as f:
            mapping = json.load(f)
        corr = {}
        for key, joint in mapping.items():
            if joint not in bones:
                fail(f"{opts['joints']}: joint {joint!r} ({key}) is not in the imported armature")
            if key.endswith("_end"):
                marker = "head_top" if key == "head_end" else key[:-4]
                if joint not in ends:
                    continue  # its end is not an End Site: Blender's tail is not the marker
                corr[marker] = joint + "/end"
            else:
                corr[key] = joint
    else:
        bpy.context.scene.frame_set(first)
        p0 = points()
        corr = {}
        for m, xyz in markers[0].items():
            best = min(p0, key=lambda k: sum((p0[k][i] - xyz[i]) ** 2 for i in range(3)))
            corr[m] = best
    corr = {m: k for m, k in corr.items() if m in markers[0]}
    if not corr:
        fail("no marker of markers.csv corresponds to a joint of the BVH")
    if n_blender != len(markers):
        fail(f"{opts['bvh']} has {n_blender} frames in Blender, {opts['markers']} {len(markers)}", 1)
    per = {m: [] for m in corr}
    for i, frame in enumerate(markers):
        bpy.context.scene.frame_set(first + i)
        p = points()
        for m, k in corr.items():
            if m not in frame:
                continue
            d = math.dist(p[k], frame[m]) * 1000.0
            per[m].append(d)
    report = {}
    worst = 0.0
    total, count = 0.0, 0
    for m, ds in per.items():
        if not ds:
            continue
        report[m] = {"joint": corr[m], "max_mm": max(ds), "mean_mm": sum(ds) / len(ds)}
        worst = max(worst, max(ds))
        total += sum(ds)
        count += len(ds)
    summary = {"bvh": opts["bvh"], "markers_csv": opts["markers"], "frames": len(markers),
               "markers_compared": len(report), "max_mm": worst, "mean_mm": total / max(count, 1),
               "tolerance_mm": opts["tolerance_mm"], "blender": bpy.app.version_string, "per_marker": report}
    for m, r in report.items():
        print(f"  {m:<11} {r['joint']:<24} max {r['max_mm']:.6f} mm  mean {r['mean_mm']:.6f} mm")
    ok = worst <= opts["tolerance_mm"]
    print(f"blender_bvh_check: {opts['bvh']}: {len(markers)} frames, {len(report)} markers, max difference "
          f"{worst:.6f} mm, mean {summary['mean_mm']:.6f} mm (Blender {bpy.app.version_string}): "
          f"{'ok' if ok else 'OVER'} the {opts['tolerance_mm']} mm tolerance")
    if opts["json"]:
        with open(opts["json"], "w") as f:
            json.dump(summary, f, indent=1)
    sys.stdout.flush()
    sys.exit(0 if ok else 1)


main()
