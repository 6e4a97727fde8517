"""Tests of the Python module, run from ctest (python_tests) with
PYTHONPATH=build/python and SWARMCAP_BINARY pointing at the CLI."""
import csv
import json
import math
import os
import subprocess

import numpy as np
import pytest

import swarmcap

CLI = os.environ.get("SWARMCAP_BINARY", "build/bin/swarmcap")


@pytest.fixture(scope="module")
def take_dir(tmp_path_factory):
    out = str(tmp_path_factory.mktemp("py") / "take")
    subprocess.run([CLI, "synth", "--motion", "builtin:walk", "--frames", "0:6", "--out", out],
                   check=True, capture_output=True)
    return out


def test_read_take_arrays(take_dir):
    take = swarmcap.read_take(take_dir)
    assert take.num_frames == 6
    assert len(take.views) == 4 and len(take.cameras) == 4
    det = take.detections
    assert det.ndim == 2 and det.shape[1] == 4
    # Clean synthetic take: every marker seen in every view of every frame.
    assert det.shape[0] == 6 * 4 * 19
    assert set(np.unique(det[:, 1]).astype(int)) == {0, 1, 2, 3}
    truth = take.truth
    assert truth.shape == (6, 19, 3)
    assert take.marker_names == swarmcap.marker_names
    # The truth read from truth.csv, row for row.
    with open(os.path.join(take_dir, "truth.csv")) as f:
        rows = list(csv.DictReader(f))
    first = [r for r in rows if r["frame"] == "0" and r["marker"] == swarmcap.marker_names[0]][0]
    assert truth[0, 0, 0] == pytest.approx(float(first["x"]), abs=1e-8)


def test_read_calibration(take_dir):
    cams = swarmcap.read_calibration(os.path.join(take_dir, "cameras.json"))
    assert len(cams) == 4
    c = cams[0]
    assert c["K"].shape == (3, 3) and c["R"].shape == (3, 3)
    # center = -R^T t
    assert np.allclose(c["center"], -c["R"].T @ c["t"])


def test_read_motion_builtin_error_names_file(tmp_path):
    bad = tmp_path / "bad.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 zero 0\n")
    with pytest.raises(swarmcap.InputError) as e:
        swarmcap.read_motion(str(bad))
    assert "bad.bvh" in str(e.value)
    assert isinstance(e.value, ValueError)


def test_read_motion_bvh():
    path = "tests/data/bvh/simple.bvh"
    clip = swarmcap.read_motion(path)
    assert clip["values"].ndim == 2
    assert len(clip["joints"]) >= 1
    assert clip["values"].shape[1] == sum(len(j["channels"]) for j in clip["joints"])


def test_track_equals_cli_markers_csv(take_dir, tmp_path):
    out = str(tmp_path / "track")
    subprocess.run([CLI, "track", "--take", take_dir, "--out", out, "--seed", "3", "--init", "truth",
                    "--quiet"], check=True, capture_output=True)
    r = swarmcap.track(take_dir, seed=3, init="truth")
    assert r.markers.shape == (6, 19, 3)
    assert r.poses.shape == (6, 45)
    assert len(r.pose_names) == 45 and r.pose_names[0] == "root_tx"
    mine = str(tmp_path / "py_markers.csv")
    r.write_markers_csv(mine)
    with open(mine) as a, open(os.path.join(out, "markers.csv")) as b:
        assert a.read() == b.read()
    # The arrays are the numbers of that file.
    with open(os.path.join(out, "markers.csv")) as f:
        rows = list(csv.DictReader(f))
    names = r.marker_names
    for row in rows[:40]:
        fr, m = int(row["frame"]), names.index(row["marker"])
        assert r.markers[fr, m, 1] == pytest.approx(float(row["y"]), abs=1e-8)
    with open(os.path.join(out, "poses.csv")) as f:
        assert next(csv.reader(f)) == ["frame"] + list(r.pose_names)
    summary = json.load(open(os.path.join(out, "summary.json")))
    assert r.mean_mm == pytest.approx(summary["eval"]["mean_mm"], abs=1e-9)
    assert r.mean_mm < 20.0
    assert len(r.frames["fitness"]) == 6
    # The quality columns are frames.csv's.
    with open(os.path.join(out, "frames.csv")) as f:
        rows = list(csv.DictReader(f))
    assert [row["status"] for row in rows] == r.frames["status"]
    assert all(row["status"] == "tracked" for row in rows)
    assert [float(row["support"]) for row in rows] == pytest.approx(r.frames["support"], abs=1e-4)


def test_track_frames_equals_cli_frames(take_dir, tmp_path):
    out = str(tmp_path / "track_frames")
    subprocess.run([CLI, "track", "--take", take_dir, "--out", out, "--seed", "3", "--init", "truth",
                    "--frames", "2:5", "--quiet"], check=True, capture_output=True)
    r = swarmcap.track(take_dir, seed=3, init="truth", frames=(2, 5))
    assert list(r.frames["frame"]) == [2, 3, 4]
    mine = str(tmp_path / "py_markers.csv")
    r.write_markers_csv(mine)
    with open(mine) as a, open(os.path.join(out, "markers.csv")) as b:
        assert a.read() == b.read()
    with pytest.raises(swarmcap.UsageError):
        swarmcap.track(take_dir, frames=(4, 99))


def test_track_from_take_object_is_deterministic(take_dir):
    take = swarmcap.read_take(take_dir)
    a = swarmcap.track(take, seed=5, init="truth")
    b = swarmcap.track(take, seed=5, init="truth", threads=2)
    assert np.array_equal(a.markers, b.markers)


def test_track_bad_option_is_usage_error(take_dir):
    with pytest.raises(swarmcap.UsageError):
        swarmcap.track(take_dir, algorithm="nosuch")
    with pytest.raises(swarmcap.UsageError):
        swarmcap.track(take_dir, no_such_option=1)


def test_synth_and_eval(tmp_path):
    take = swarmcap.synth("builtin:jog", out=str(tmp_path / "t"), frame_end=4, seed=2)
    assert take.num_frames == 4
    assert os.path.exists(tmp_path / "t" / "take.json")
    truth = take.truth
    frames = take.truth_frames
    moved = truth.copy()
    moved[:, :, 0] += 0.010  # 10 mm along x
    res = swarmcap.eval(frames, truth, moved, threshold_mm=100.0)
    assert res["mean_mm"] == pytest.approx(10.0, abs=1e-6)
    assert res["mmta_pct"] == pytest.approx(100.0)
    res = swarmcap.eval(frames, truth, moved, threshold_mm=5.0)
    assert res["mmta_pct"] == pytest.approx(0.0)
    assert res["mmtp_mm"] is None or math.isnan(res["mmtp_mm"])


def test_synth_bad_option():
    with pytest.raises(swarmcap.UsageError):
        swarmcap.synth("builtin:walk", detection_rate=2.0)


def test_docstrings():
    for f in (swarmcap.read_motion, swarmcap.read_calibration, swarmcap.read_take, swarmcap.synth,
              swarmcap.track, swarmcap.eval):
        assert f.__doc__ and len(f.__doc__) > 40
