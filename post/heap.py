"""Funnel heaps: deck context from the tables, one LIGGGHTS run, and the checks of its outcome.

A heap run fails (`LiggghtsError`) when the funnel never settles, the heap never comes to rest
within its time limit, particles are left in the funnel (it clogged), fewer particles than required were
inserted, particles are lost, or the time step exceeds the Rayleigh limit. A finished run
leaves ``final.vtk`` (particles), ``funnel.stl`` and ``snapshots/`` (for ParaView animations)
and ``heap.json`` (written last: its presence means the run is complete).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
from pathlib import Path
from typing import Mapping, Sequence

from post import funnel, liggghts, materials

__all__ = ["primes_above", "case_seeds", "template_seeds", "size_templates", "heap_context", "run_heap", "HeapFailure"]


class HeapFailure(liggghts.LiggghtsError):
    """LIGGGHTS ran and the heap did not form as a measurement needs: the funnel jammed, the particles
    never settled, or too few fitted in. An outcome of the deck (the same deck fails again), unlike a
    killed or crashed run."""


def primes_above(start: int, count: int) -> list[int]:
    """The first ``count`` primes greater than ``start`` (LIGGGHTS seeds must be primes > 10000)."""
    found, n = [], max(start + 1, 2)
    while len(found) < count:
        if n > 1 and all(n % p for p in range(2, int(math.isqrt(n)) + 1)):
            found.append(n)
        n += 1
    return found


def case_seeds(seed: int) -> dict[str, int]:
    """Distinct prime seeds for insertion, distribution and templates of replicate ``seed`` (0, 1, ...)."""
    primes = primes_above(10000 + 1000 * seed, 3)
    return {"insertion": primes[0], "distribution": primes[1], "templates": primes[2]}


def template_seeds(first: int, count: int) -> list[int]:
    """``count`` distinct primes for the particle templates, from the first prime above ``first + 97 i``.

    LIGGGHTS refuses a distribution whose templates share a seed; above 1e9 (synthetic datasets'
    seeds) a gap between primes can exceed 97, so a repeat takes the next unused prime instead.
    """
    out: list[int] = []
    for i in range(count):
        p = primes_above(first + 97 * i, 1)[0]
        while p in out:
            p = primes_above(p, 1)[0]
        out.append(p)
    return out


def size_templates(composition: Mapping[str, float], diameters: Sequence[float] | Mapping[str, Sequence[float]],
                   mats: Mapping[str, Mapping], types: Sequence[str]) -> list[dict]:
    """Particle templates with NUMBER weights for given VOLUME fractions.

    ``diameters``: one discrete size set (m) for every material, or material -> its size set;
    equal numbers per size. A material's number fraction is its volume fraction divided by its
    mean particle volume (equal volume with equal sizes means equal number). Returns dicts type,
    radius (m), density, weight.
    """
    sets = diameters if isinstance(diameters, Mapping) else {m: diameters for m in composition}
    raw = {m: f / (sum(d**3 for d in sets[m]) / len(sets[m])) for m, f in composition.items() if f > 0}
    total = sum(raw.values())
    out = []
    for m, w in raw.items():
        for d in sets[m]:
            out.append({"material": m, "type": types.index(m) + 1, "radius": d / 2.0,
                        "density": mats[m]["density"], "weight": w / total / len(sets[m])})
    return out


def mean_particle_volume(composition: Mapping[str, float], sets: Mapping[str, Sequence[float]]) -> float:
    """Number-weighted mean particle volume (m3) of a heap drawn as `size_templates` draws it.

    ``composition``: material -> volume fraction (materials at 0 are ignored); ``sets``: material ->
    its size set (diameters, m; equal numbers per size). A material's number share is its volume
    fraction over its mean particle volume, so the mean volume is the volume-fraction-weighted
    harmonic mean of the materials' mean volumes.
    """
    fractions = {m: float(f) for m, f in composition.items() if f > 0}
    if not fractions:
        raise ValueError("a composition needs a material with a positive volume fraction")
    mean_volume = {m: math.pi / 6.0 * sum(d**3 for d in sets[m]) / len(sets[m]) for m in fractions}
    return sum(fractions.values()) / sum(f / mean_volume[m] for m, f in fractions.items())


def particles_for_solid_volume(n_reference: int, composition: Mapping[str, float],
                               reference_sets: Mapping[str, Sequence[float]],
                               sets: Mapping[str, Sequence[float]]) -> int:
    """Particles of size sets ``sets`` holding the solid volume of ``n_reference`` particles of
    ``reference_sets``, at one ``composition`` (by volume): the same amount of material when a
    size changes, as a laboratory pours one funnel load whatever its grains' size. Equal sets give
    ``n_reference`` exactly."""
    ratio = mean_particle_volume(composition, reference_sets) / mean_particle_volume(composition, sets)
    return max(1, int(round(n_reference * ratio)))


def heap_context(
    case: Mapping, heap: Mapping, geometry: Mapping, mats_table: Mapping, restitution: Mapping[str, float],
    n_particles: int, seed: int, ranks: int = 1, funnel_stl: str = "funnel.stl",
    diameter_scale: Mapping[str, float] | None = None, particle_restitution_factor: float = 1.0,
    solid_volume_of: Sequence[float] | None = None,
) -> dict:
    """Template context of ``templates/heap.in.j2``.

    ``diameter_scale`` (material -> factor on the heap's size set) and ``particle_restitution_factor``
    are model extensions of the measured-data diagnosis (post/extensions.py); by default the
    studies' model. ``solid_volume_of`` (a size set, m): ``n_particles`` counts particles of that
    set, and the heap gets as many of its own sizes as hold the same solid volume
    (`particles_for_solid_volume`); None: ``n_particles`` is the count.
    ``case``: a case of ``decks/repose.yaml`` (composition by volume, optional per-material
    ``rolling_friction``/``sliding_friction``/``density``/``youngs_modulus`` overrides);
    ``heap``: its ``heap`` block; ``geometry``: its ``funnel`` block; ``mats_table``:
    ``decks/materials.yaml``; ``restitution``: material -> input restitution (the mapping).
    """
    composition = case["composition"]
    particle_types = [m for m in composition if composition[m] > 0]
    types = particle_types + ["wall"]
    mats = {m: dict(mats_table["materials"][m]) for m in types}
    for m, values in case.get("overrides", {}).items():
        mats[m].update(values)
    cap = heap.get("youngs_modulus_cap")
    if cap is not None:
        # a numerical shortcut, not a material property: the time step grows as E^-1/2
        # (decks/repose.yaml; tested by the equivalence study, not accepted at 1e6 Pa)
        for m in particle_types:
            mats[m]["youngs_modulus"] = min(mats[m]["youngs_modulus"], cap)
    diameters = heap["particle_diameters"]
    scale = diameter_scale or {}
    sets = {m: [d * scale[m] for d in diameters] if scale.get(m, 1.0) != 1.0 else list(diameters)
            for m in particle_types}
    if solid_volume_of is not None:
        n_particles = particles_for_solid_volume(n_particles, composition,
                                                 {m: list(solid_volume_of) for m in particle_types}, sets)
    # the mean radius converts a wall stiffness read as a PFC contact stiffness (N/m) into a modulus
    props = materials.contact_properties(types, mats, mats_table["pair_rules"], mats_table["pairs"],
                                         restitution={m: restitution[m] for m in particle_types},
                                         reference_radius=sum(diameters) / (2 * len(diameters)),
                                         particle_restitution_factor=particle_restitution_factor)
    templates = size_templates(composition, sets, mats, types)
    seeds = case_seeds(seed)
    for t, template_seed in zip(templates, template_seeds(seeds["templates"], len(templates))):
        t["seed"] = template_seed
    t_rayleigh = min(materials.rayleigh_time(min(sets[m]) / 2.0, mats[m]["density"], mats[m]["youngs_modulus"],
                                             mats[m]["poisson_ratio"]) for m in particle_types)
    dt = heap["timestep"]["rayleigh_fraction"] * t_rayleigh
    mean_mass = sum(t["weight"] * t["density"] * 4.0 / 3.0 * math.pi * t["radius"] ** 3 for t in templates)
    chunk = max(1, int(round(heap["chunk_time"] / dt)))

    def stage(block: Mapping) -> dict:
        # energy threshold: a mean particle moving at the rest speed, times the particle count
        return {"energy_threshold": 0.5 * mean_mass * block["rest_speed"] ** 2 * n_particles,
                "chunk_steps": chunk, "max_chunks": int(math.ceil(block["max_time"] / (chunk * dt))),
                "min_steps": int(round(block.get("min_time", 0.0) / dt))}

    funnel_top = funnel.funnel_top_height(geometry)
    all_sizes = [d for m in particle_types for d in sets[m]]
    skin = 0.5 * min(all_sizes)
    # LIGGGHTS bins at half the neighbour cutoff by default; the box is sized by the base disc and
    # mostly empty, so cutoff-sized bins (8x fewer) make each neighbour rebuild cheaper.
    bin_size = {"cutoff": max(all_sizes) + skin, "half_cutoff": None}[heap["neighbor_bins"]]
    return {
        "types": types, "wall_type": len(types), "props": props,
        "contact": {"cohesion": None, "limit_force": False, **heap["contact"]},
        "ranks": ranks, "timestep": dt, "rayleigh_limit": heap["timestep"]["rayleigh_limit"],
        "hertz_limit": heap["timestep"]["hertz_limit"],
        "gravity": heap["gravity"], "skin": skin, "bin_size": bin_size,
        "youngs_modulus": {m: mats[m]["youngs_modulus"] for m in particle_types},
        "box_half": heap["base_radius"] + 0.05, "base_radius": heap["base_radius"], "box_top": funnel_top + 0.01,
        "funnel_stl": funnel_stl, "outlet_height": geometry["outlet_height"],
        "funnel_top_radius": funnel.funnel_radius_at(geometry, funnel_top) + 0.005,
        "insertion_cones": funnel.insertion_cones(geometry, heap["insertion_clearance"]),
        "templates": templates, "distribution_seed": seeds["distribution"], "insertion_seed": seeds["insertion"],
        "n_particles": n_particles, "thermo_every": chunk,
        "snapshot_every": max(1, int(round(heap["snapshot_interval"] / dt))),
        "fill": stage(heap["fill"]), "discharge": stage(heap["discharge"]),
        "stop_on_settling": True,
    }


def progress_line(context: Mapping, values: Mapping[str, float], markers: set) -> str:
    """A running heap's state in words, from one thermo row of templates/heap.in.j2.

    ``values``: the thermo columns by their printed names (LIGGGHTS cuts ``v_in_funnel`` to
    ``in_funne``); ``markers``: the deck's printed markers so far. Stage: ``fill`` until the deck
    prints HEAP_FILLED, then ``discharge``; the simulated time (s), the particles in the run and
    in the funnel, and the translational kinetic energy over the stage's settling threshold (the
    stage ends when it falls below 1).
    """
    stage = "discharge" if "HEAP_FILLED" in markers else "fill"
    threshold = context[stage]["energy_threshold"]
    in_funnel = next(v for k, v in values.items() if "in_funne" in k)
    return (f"{stage}: t = {values['Time']:.3f} s, {int(values['Atoms'])} particles, {int(in_funnel)} in the "
            f"funnel, kinetic energy {values['KinEng'] / threshold:.3g} x the settling threshold")


def prepare_heap(workdir: str | Path, context: dict, geometry: Mapping) -> Path:
    """Write one heap's deck and funnel mesh into ``workdir`` (emptying its snapshots); the deck's path."""
    workdir = Path(workdir)
    (workdir / "snapshots").mkdir(parents=True, exist_ok=True)
    for old in (workdir / "snapshots").glob("*"):
        old.unlink()
    deck = liggghts.render_deck("heap.in.j2", context, workdir / "heap.in")
    funnel.write_funnel_stl(geometry, workdir / context["funnel_stl"])
    return deck


def trajectory_prefix(workdir: str | Path, context: dict, geometry: Mapping, until_step: int) -> list[str]:
    """The heap's thermo rows up to ``until_step`` (`post.liggghts.thermo_rows`), from a run of its
    deck stopped there: what `post.bank` compares with a banked heap's fingerprint."""
    deck = prepare_heap(workdir, context, geometry)
    return liggghts.run_until_step(deck, until_step, ranks=context["ranks"])


def run_heap(workdir: str | Path, context: dict, geometry: Mapping, min_insert_fraction: float,
             progress_every_s: float = 30.0) -> dict:
    """Render and run one heap in ``workdir``; check it; write and return ``heap.json``.

    Every ``progress_every_s`` seconds of wall time the heap's state (`progress_line`) goes to
    stderr, which the workflow's job log holds: ``tail -f`` it to follow a running heap.

    A heap that already ran to completion in ``workdir`` from the identical deck and funnel is
    not run again: its ``heap.json`` is returned (calibration and study share heaps this way).
    """
    workdir = Path(workdir)
    (workdir / "snapshots").mkdir(parents=True, exist_ok=True)
    deck = liggghts.render_deck("heap.in.j2", context, workdir / "heap.in")
    deck_hash = hashlib.sha256(deck.read_bytes() + json.dumps(dict(geometry), sort_keys=True).encode()).hexdigest()
    done = workdir / "heap.json"
    if done.exists() and (workdir / "final.vtk").exists():
        previous = json.loads(done.read_text())
        if previous.get("deck_sha256") == deck_hash:
            return previous  # the same deck already ran to completion here
    for stale in ("heap.json", "final.vtk"):
        (workdir / stale).unlink(missing_ok=True)
    prepare_heap(workdir, context, geometry)
    run = liggghts.run_liggghts(deck, ranks=context["ranks"], rayleigh_limit=context["rayleigh_limit"],
                                hertz_limit=context["hertz_limit"], label=workdir.name,
                                progress_every_s=progress_every_s, describe=lambda values, markers: progress_line(context, values, markers))
    screen = run.screen.read_text(errors="replace")

    def fail(why: str) -> None:
        raise HeapFailure(f"heap {workdir}: {why}")

    inserted = int(re.search(r"HEAP_INSERTED (\d+)", screen).group(1))
    if "HEAP_FILL_TIME_LIMIT" in screen:
        fail("the particles never settled in the funnel within fill.max_time")
    if "HEAP_TIME_LIMIT" in screen:
        fail(f"the heap never settled within discharge.max_time (energy still above "
             f"{context['discharge']['energy_threshold']:.3g} J)")
    settled = re.search(r"HEAP_SETTLED t=(\S+) t_open=(\S+) in_funnel=(\d+) atoms=(\d+)", screen)
    if settled is None:
        fail("no settling report in the screen output")
    t_settled, t_open, left = float(settled.group(1)), float(settled.group(2)), int(settled.group(3))
    on_base = int(settled.group(4))
    if left:
        # an arch over the outlet: hoppers clog when the outlet is a few particle diameters wide
        largest = 2.0 * max(t["radius"] for t in context["templates"])
        outlet = geometry["outlet_diameter"]
        fail(f"{left} particles left in the funnel: it clogged (the outlet, {outlet * 1e3:.3g} mm, is "
             f"{outlet / largest:.2g} times the largest particle's diameter, {largest * 1e3:.3g} mm)")
    if inserted < min_insert_fraction * context["n_particles"]:
        fail(f"only {inserted} of {context['n_particles']} particles fit into the funnel "
             f"(enlarge the funnel or lower the particle count)")
    summary = {
        "deck_sha256": deck_hash,
        "n_requested": context["n_particles"], "n_inserted": inserted, "n_on_base": on_base,
        "n_rolled_off": inserted - on_base,
        "t_plate_removed_s": t_open, "t_settled_s": t_settled, "timestep_s": context["timestep"],
        "steps": int(run.last("Step")), "wall_time_s": run.wall_time_s, "ranks": context["ranks"],
        "launcher": run.launcher,
        "youngs_modulus": context["youngs_modulus"],
        "max_rayleigh_fraction": max(v for b in run.thermo for v in b.get("ts[1]", [0.0])),
        "max_hertz_fraction": max(v for b in run.thermo for v in b.get("ts[2]", [0.0])),
        "max_skin_fraction": max(v for b in run.thermo for v in b.get("ts[3]", [0.0])),
        "particle_steps_per_s": inserted * int(run.last("Step")) / max(run.wall_time_s, 1e-9),
    }
    tmp = workdir / ".heap.json.tmp"
    tmp.write_text(json.dumps(summary, indent=2))
    os.replace(tmp, workdir / "heap.json")
    return summary
