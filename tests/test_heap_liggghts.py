"""Real funnel heaps (LIGGGHTS, 2 MPI ranks).

A smoke heap (1000 particles, about 15 s) checks what a heap run guarantees: it stops because the
heap settled (not at the time limit), the funnel is empty, particles are accounted for, and the
dumps ParaView opens exist. A 3000-particle heap (about 45 s) checks the two angle methods agree.
"""

import json

import pytest

from post import config, heap, liggghts, repose

pytestmark = pytest.mark.liggghts

# Inputs of these tests (close to the calibrated values), not expected results.
RESTITUTION = {"sand": 0.70, "rubber": 0.29}


@pytest.fixture(scope="module")
def tables_(root):
    loaded = config.load_tables(root, "smoke")
    return loaded["repose"], loaded["materials"]


@pytest.fixture(scope="module")
def sand_heap(tmp_path_factory, tables_):
    rep, mats = tables_
    case = next(c for c in rep["cases"] if c["id"] == "sand")
    context = heap.heap_context(case, rep["heap"], rep["funnel"], mats, RESTITUTION, 1000, seed=0, ranks=2)
    workdir = tmp_path_factory.mktemp("heap")
    summary = heap.run_heap(workdir, context, rep["funnel"], rep["heap"]["min_insert_fraction"])
    return workdir, context, summary


def test_heap_stops_by_settling(sand_heap):
    workdir, context, summary = sand_heap
    max_time = summary["t_plate_removed_s"] + context["discharge"]["max_chunks"] * context["discharge"]["chunk_steps"] * context["timestep"]
    assert summary["t_settled_s"] < 0.5 * max_time
    assert json.loads((workdir / "heap.json").read_text()) == summary


def test_particles_are_conserved_and_funnel_empty(sand_heap):
    workdir, context, summary = sand_heap
    positions, radii, types = repose.read_dump(workdir / "final.vtk")
    assert summary["n_inserted"] >= 0.97 * context["n_particles"]
    assert summary["n_on_base"] == len(radii)  # LIGGGHTS's final count (screen) against the dump
    assert (positions[:, 2] < context["outlet_height"]).all()  # nothing left in the funnel
    in_heap = repose.split_heap(positions, radii)
    assert in_heap.sum() > 0.8 * summary["n_inserted"]
    assert summary["n_rolled_off"] < 0.05 * summary["n_inserted"]


def test_paraview_files(sand_heap):
    workdir, _, _ = sand_heap
    snapshots = [p for p in (workdir / "snapshots").glob("heap_*.vtk") if "boundingBox" not in p.name]
    assert len(snapshots) >= 5
    assert list((workdir / "snapshots").glob("funnel_*.stl"))
    assert (workdir / "funnel.stl").stat().st_size > 1000


def test_heap_that_never_settles_fails_loudly(tmp_path, tables_):
    rep, mats = tables_
    case = next(c for c in rep["cases"] if c["id"] == "sand")
    short = dict(rep["heap"], discharge=dict(rep["heap"]["discharge"], max_time=0.1))
    context = heap.heap_context(case, short, rep["funnel"], mats, RESTITUTION, 300, seed=1)
    with pytest.raises(liggghts.LiggghtsError, match="never settled"):
        heap.run_heap(tmp_path, context, rep["funnel"], 0.97)
    assert not (tmp_path / "heap.json").exists()


def test_slicing_and_a_flank_fit_agree_on_a_heap_with_a_slope(tmp_path, tables_):
    # 3000 particles: the smallest sand heap of the size study with a slope (angle_vs_particles.png).
    # Its toe is a large share of the slicing band: there slicing (a chord) and the band's cone fit
    # (weighted to the outer, flatter annuli) part by about 3 degrees, and the flag must say so;
    # above the toe (20-80 % of the height) the flank is straight and the two agree.
    rep, mats = tables_
    case = next(c for c in rep["cases"] if c["id"] == "sand")
    context = heap.heap_context(case, rep["heap"], rep["funnel"], mats, RESTITUTION, 3000, seed=0, ranks=2)
    heap.run_heap(tmp_path, context, rep["funnel"], rep["heap"]["min_insert_fraction"])
    positions, radii, _ = repose.read_dump(tmp_path / "final.vtk")
    result = repose.measure_repose(positions, radii)
    assert not result.no_slope
    assert 15.0 < result.angle_slicing_deg < 40.0
    gap = abs(result.angle_slicing_deg - result.angle_conefit_deg)
    assert result.methods_disagree == (gap > result.disagreement_threshold_deg)
    flank = repose.measure_repose(positions, radii, fit_range=(0.2, 0.8))
    assert abs(flank.angle_slicing_deg - flank.angle_conefit_deg) < 2.5


def test_too_few_steps_per_collision_fails(tmp_path, tables_):
    # the time step is fixed by the Rayleigh fraction; a Hertz limit no step can meet must fail the run
    rep, mats = tables_
    case = next(c for c in rep["cases"] if c["id"] == "sand")
    strict = dict(rep["heap"], timestep=dict(rep["heap"]["timestep"], hertz_limit=0.01))
    context = heap.heap_context(case, strict, rep["funnel"], mats, RESTITUTION, 300, seed=1)
    with pytest.raises(liggghts.LiggghtsError, match="Hertz collision time"):
        heap.run_heap(tmp_path, context, rep["funnel"], 0.97)
    assert not (tmp_path / "heap.json").exists()


def test_skin_crossed_in_one_step_fails(tmp_path, tables_):
    rep, mats = tables_
    case = next(c for c in rep["cases"] if c["id"] == "sand")
    # the fill's first 0.05 s suffice (free fall): the check reads every thermo line of the run
    short = dict(rep["heap"], fill=dict(rep["heap"]["fill"], max_time=0.05))
    context = heap.heap_context(case, short, rep["funnel"], mats, RESTITUTION, 300, seed=1)
    context["skin"] = 1.0e-6  # m: a falling particle crosses it in one step
    with pytest.raises(liggghts.LiggghtsError, match="neighbour skin"):
        heap.run_heap(tmp_path, context, rep["funnel"], 0.97)
    assert not (tmp_path / "heap.json").exists()


def test_time_step_checks_are_recorded(sand_heap, tables_):
    rep, _ = tables_
    _, context, summary = sand_heap
    # LIGGGHTS's own Rayleigh time of the deck's (capped) moduli gives the table's fraction back
    cap = rep["heap"]["youngs_modulus_cap"] or float("inf")
    assert context["youngs_modulus"]["sand"] == min(cap, tables_[1]["materials"]["sand"]["youngs_modulus"])
    assert summary["max_rayleigh_fraction"] == pytest.approx(rep["heap"]["timestep"]["rayleigh_fraction"], rel=1e-3)
    assert 0 < summary["max_hertz_fraction"] <= context["hertz_limit"]
    assert 0 < summary["max_skin_fraction"] < 0.5


def test_neighbour_bin_size_changes_no_physics(tmp_path, tables_):
    # the same heap with LIGGGHTS's default bins and with cutoff-sized bins: the same pairs are
    # found, so the trajectories agree until round-off (summation order) grows; the fill's first
    # 0.05 s is compared (insertion, free fall, first contacts in the funnel)
    rep, mats = tables_
    case = next(c for c in rep["cases"] if c["id"] == "mixture")
    short = dict(rep["heap"], fill=dict(rep["heap"]["fill"], max_time=0.06))
    energies = {}
    for bins in ("cutoff", "half_cutoff"):
        context = heap.heap_context(case, dict(short, neighbor_bins=bins), rep["funnel"], mats, RESTITUTION, 500, seed=2)
        with pytest.raises(liggghts.LiggghtsError, match="never settled in the funnel"):
            heap.run_heap(tmp_path / bins, context, rep["funnel"], 0.97)
        thermo = liggghts.parse_thermo((tmp_path / bins / "screen.txt").read_text())
        rows = [(t, ke) for block in thermo for t, ke in zip(block["Time"], block["KinEng"]) if 0 < t <= 0.05]
        energies[bins] = rows
    assert "binsize" in (tmp_path / "cutoff" / "heap.in").read_text()
    assert "binsize" not in (tmp_path / "half_cutoff" / "heap.in").read_text()
    assert len(energies["cutoff"]) == len(energies["half_cutoff"]) >= 5
    for (t1, ke1), (t2, ke2) in zip(energies["cutoff"], energies["half_cutoff"]):
        assert t1 == t2 and ke1 == pytest.approx(ke2, rel=1e-6)
