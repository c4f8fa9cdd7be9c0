"""Heap animations (post/animate.py): frame order, refusals, and a GIF of a real tiny heap.

The files in the first tests are real VTK / STL files written with pyvista in the layout LIGGGHTS
uses (``snapshots/heap_<step>.vtk`` with point arrays id, type, radius, mass; ``funnel_<step>.stl``;
``heap_boundingBox_<step>.vtk`` beside them). The last test runs a real 300-particle mixture heap
(LIGGGHTS, 1 rank, about 5 s) and animates it.
"""

import json

import numpy as np
import pytest
import pyvista as pv
from PIL import Image

from post import animate, config, heap

RESTITUTION = {"sand": 0.70, "rubber": 0.29}


def _write_heap(path, positions, types, radius=1.0e-3):
    cloud = pv.PolyData(np.asarray(positions, dtype=np.float64))
    n = len(positions)
    cloud.point_data["id"] = np.arange(1, n + 1)
    cloud.point_data["type"] = np.asarray(types, dtype=np.int32)
    cloud.point_data["radius"] = np.full(n, radius)
    cloud.point_data["mass"] = np.full(n, 1.0e-5)
    cloud.save(path, binary=False)


def _funnel():
    # a cone in metres, as post.funnel builds it: 15 mm outlet at 60 mm, 90 mm top at 140 mm
    return pv.Cone(center=(0, 0, 0.1), direction=(0, 0, -1), height=0.08, radius=0.045, resolution=32,
                   capping=False).triangulate()


def _synthetic_run(tmp_path, steps, funnel_steps):
    """A run directory whose particles fall from the funnel to the base over ``steps``."""
    snap = tmp_path / "snapshots"
    snap.mkdir(parents=True)
    rng = np.random.default_rng(0)
    xy = rng.uniform(-0.01, 0.01, (40, 2))
    for i, step in enumerate(steps):
        z = 0.12 - 0.11 * i / max(1, len(steps) - 1)
        _write_heap(snap / f"heap_{step}.vtk", np.column_stack([xy, np.full(40, z)]), [1] * 20 + [2] * 20)
        (snap / f"heap_boundingBox_{step}.vtk").write_text("# vtk DataFile Version 2.0\n")
    for step in funnel_steps:
        _funnel().save(snap / f"funnel_{step}.stl", binary=False)
    return tmp_path


def test_frames_are_in_numeric_step_order_and_paired_with_their_funnel(tmp_path):
    run = _synthetic_run(tmp_path, [100, 20, 3, 1000], funnel_steps=[3, 20, 1000, 5000])
    frames = animate.list_frames(run)
    assert [f.step for f in frames] == [3, 20, 100, 1000]  # lexical order would be 100, 1000, 20, 3
    assert [f.heap.name for f in frames] == ["heap_3.vtk", "heap_20.vtk", "heap_100.vtk", "heap_1000.vtk"]
    # step 100 has no funnel mesh: drawn without one; funnel_5000 has no heap dump: ignored
    assert [f.funnel.name if f.funnel else None for f in frames] == [
        "funnel_3.stl", "funnel_20.stl", None, "funnel_1000.stl"]
    # the snapshots/ directory itself works as well
    assert animate.list_frames(run / "snapshots") == frames
    assert [f.step for f in animate.subsample(frames, 3)] == [3, 1000]  # every third, and the last
    positions, radii, types = animate.read_particles(frames[0].heap)
    assert positions.shape == (40, 3) and radii.shape == (40,) and sorted(set(types)) == [1, 2]


def test_an_empty_directory_is_refused_naming_it(tmp_path, capsys):
    (tmp_path / "snapshots").mkdir()
    (tmp_path / "snapshots" / "funnel_0.stl").write_text("solid x\nendsolid x\n")
    with pytest.raises(ValueError, match=f"{tmp_path}.*no heap snapshots"):
        animate.list_frames(tmp_path)
    out = tmp_path / "heap.gif"
    assert animate.main([str(tmp_path), "--out", str(out)]) == 2
    assert str(tmp_path) in capsys.readouterr().err
    assert not out.exists() and list(tmp_path.glob("*.gif*")) == list(tmp_path.glob(".*gif*")) == []


def test_a_single_snapshot_is_refused(tmp_path):
    run = _synthetic_run(tmp_path, [0], funnel_steps=[0])
    with pytest.raises(ValueError, match="1 heap snapshot .need at least 2"):
        animate.animate_run(run, tmp_path / "a.gif")
    assert not (tmp_path / "a.gif").exists()


def test_a_failed_write_leaves_no_gif(tmp_path):
    out = tmp_path / "a.gif"
    out.write_bytes(b"old")
    images = [np.zeros((8, 8, 3), np.uint8), np.zeros((8, 9, 3), np.uint8)]  # two sizes
    with pytest.raises(ValueError, match="one size"):
        animate.write_gif(images, out)
    assert out.read_bytes() == b"old" and sorted(p.name for p in tmp_path.iterdir()) == ["a.gif"]


def test_a_synthetic_run_from_its_heap_json(tmp_path, monkeypatch):
    # the repose rule passes the heap JSON; its "workdir" is relative to the working directory
    run = _synthetic_run(tmp_path / "runs" / "mixture", [0, 10, 20], funnel_steps=[0, 20])
    (run / "heap.json").write_text(json.dumps({"timestep_s": 1.0e-3}))
    (tmp_path / "seed0.json").write_text(json.dumps({"workdir": "runs/mixture"}))
    monkeypatch.chdir(tmp_path)
    assert animate.main(["seed0.json", "--out", "out/mix.gif", "--materials", "sand", "rubber",
                         "--size", "160", "120"]) == 0
    with Image.open(tmp_path / "out" / "mix.gif") as gif:
        assert gif.n_frames == 3 and gif.size == (160, 120)
    assert [p.name for p in (tmp_path / "out").iterdir()] == ["mix.gif"]  # no temporary file left


def _frames(path):
    with Image.open(path) as gif:
        out = []
        for i in range(gif.n_frames):
            gif.seek(i)
            out.append(np.asarray(gif.convert("RGB"), dtype=np.int16))
        return out


def _coloured(image, width):
    """Pixels of particles: the materials' colours are saturated, background/funnel/base grey.
    The right 30 % (the legend, top right) is left out."""
    a = image[:, : int(0.7 * width)]
    return (a.max(axis=2) - a.min(axis=2)) > 60


@pytest.mark.liggghts
def test_gif_of_a_real_heap_has_a_frame_per_snapshot_and_the_pour_moves(tmp_path, root):
    tables = config.load_tables(root, "smoke")
    rep, mats = tables["repose"], tables["materials"]
    case = next(c for c in rep["cases"] if c["id"] == "mixture")
    context = heap.heap_context(case, rep["heap"], rep["funnel"], mats, RESTITUTION, 300, seed=0, ranks=1)
    workdir = tmp_path / "run"
    heap.run_heap(workdir, context, rep["funnel"], rep["heap"]["min_insert_fraction"])

    frames = animate.list_frames(workdir)
    n_snapshots = len([p for p in (workdir / "snapshots").glob("heap_*.vtk") if "boundingBox" not in p.name])
    assert len(frames) == n_snapshots >= 5
    assert all(f.funnel is not None for f in frames)  # LIGGGHTS dumps both at the same steps

    out = tmp_path / "gif" / "mixture.gif"
    width, height = 320, 240
    summary = animate.animate_run(workdir, out, materials=list(case["composition"]), window_size=(width, height))
    assert summary["frames"] == n_snapshots and summary["missing_funnel"] == []
    assert [p.name for p in out.parent.iterdir()] == ["mixture.gif"]

    images = _frames(out)
    assert len(images) == n_snapshots and images[0].shape == (height, width, 3)
    # the pour moves: below the label, consecutive frames differ ...
    body = [im[int(0.1 * height):] for im in images]
    changed = [np.abs(a - b).sum(axis=2).astype(bool).mean() for a, b in zip(body, body[1:])]
    assert sum(c > 1e-3 for c in changed) >= 0.8 * len(changed)
    # ... and the particles go down: from the funnel (upper part of the frame) to the base
    rows = np.arange(height)[:, None]
    mask_of = [_coloured(im, width) for im in images]
    filled = [m for m in mask_of if m.sum() > 50]
    assert len(filled) >= 3 and not mask_of[0].any()  # LIGGGHTS's step-0 dump: no particle inserted yet
    first_row, last_row = ((rows * m).sum() / m.sum() for m in (filled[0], filled[-1]))
    assert last_row - first_row > 0.25 * height
