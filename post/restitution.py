"""Bead drop tests: the paper's Eq. (1)-(2), the correct restitution mapping, and simulated drops.

Conventions: heights H (release) and h (apex of the first rebound) are heights of the bead's
CENTRE above the base, in metres, so that Eq. (2)'s ``h - r`` and ``H - r`` are the distances
the centre travels in flight (the paper subtracts the radius from both).

The paper's error: Eq. (1) is the velocity restitution e of a linear spring-dashpot with damping
ratio zeta, and LIGGGHTS's ``coefficientRestitution`` is that same velocity ratio. A height
ratio, however, is e**2 (ballistic flight), so taking alpha = (h - r)/(H - r) as the input
restitution (the ``paper`` mapping) halves a sand bead's rebound. The ``calibrated`` mapping
finds by root-finding over simulated drops the input e whose simulated rebound matches.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Mapping

import numpy as np
from scipy.optimize import brentq

from post import liggghts, materials

__all__ = [
    "restitution_of",
    "alpha_from_zeta",
    "zeta_from_alpha",
    "alpha_from_heights",
    "rebound_from_alpha",
    "restitution_for_mapping",
    "DropResult",
    "drop_context",
    "apex_from_trajectory",
    "simulate_drop",
    "calibrate_restitution",
    "damping_consistency",
]

def alpha_from_zeta(zeta):
    """Eq. (1): alpha = exp(-zeta pi / sqrt(1 - zeta^2)); zeta in [0, 1), array or scalar.

    This is the velocity restitution of a linear spring-dashpot with damping ratio zeta
    (LIGGGHTS: beta = -ln e / sqrt(ln^2 e + pi^2)), which the paper reads as a height ratio.
    """
    zeta = np.asarray(zeta, dtype=float)
    if np.any((zeta < 0) | (zeta >= 1)):
        raise ValueError("damping ratio must lie in [0, 1)")
    out = np.exp(-zeta * np.pi / np.sqrt(1.0 - zeta**2))
    return float(out) if out.ndim == 0 else out


def zeta_from_alpha(alpha):
    """Inverse of Eq. (1): zeta = -ln alpha / sqrt(ln^2 alpha + pi^2); alpha in (0, 1]."""
    alpha = np.asarray(alpha, dtype=float)
    if np.any((alpha <= 0) | (alpha > 1)):
        raise ValueError("restitution coefficient must lie in (0, 1]")
    log = np.log(alpha)
    out = -log / np.sqrt(log**2 + np.pi**2)
    return float(out) if out.ndim == 0 else out


def alpha_from_heights(rebound: float, drop: float, radius: float) -> float:
    """Eq. (2): alpha = (h - r) / (H - r); any length unit, the same for all three."""
    if drop <= radius:
        raise ValueError("drop height must exceed the bead radius")
    return (rebound - radius) / (drop - radius)


def rebound_from_alpha(alpha: float, drop: float, radius: float) -> float:
    """Inverse of Eq. (2): h = r + alpha (H - r)."""
    return radius + alpha * (drop - radius)


def restitution_for_mapping(mapping: str, alpha_measured: float, calibrated_e: float | None = None) -> float:
    """Input restitution e of a mapping: ``paper`` takes e = alpha; ``calibrated`` the fitted e."""
    if mapping == "paper":
        return alpha_measured
    if mapping == "calibrated":
        if calibrated_e is None:
            raise ValueError("the calibrated mapping needs a calibrated restitution")
        return calibrated_e
    raise ValueError(f"unknown restitution mapping {mapping!r} (known: paper, calibrated)")


@dataclass
class DropResult:
    """One simulated drop: input restitution, rebound apex h (m, centre height) and alpha (Eq. 2)."""

    e_input: float
    rebound_height_m: float
    alpha: float
    apex_sampled_m: float
    timestep_s: float
    steps: int
    wall_time_s: float


def _timestep(bead: Mapping, base: Mapping, drop: Mapping, radius: float, speed: float) -> tuple[float, float]:
    """Time step from the materials: the smaller of the Rayleigh and Hertz-impact fractions."""
    t_rayleigh = materials.rayleigh_time(radius, bead["density"], bead["youngs_modulus"], bead["poisson_ratio"])
    mass = bead["density"] * 4.0 / 3.0 * math.pi * radius**3
    y_eff = materials.effective_modulus(
        bead["youngs_modulus"], bead["poisson_ratio"], materials.youngs_modulus_of(base, radius), base["poisson_ratio"]
    )
    t_hertz = materials.hertz_time(mass, radius, y_eff, speed)
    step = drop["timestep"]
    return min(step["rayleigh_fraction"] * t_rayleigh, step["contact_fraction"] * t_hertz), t_hertz


def drop_context(
    bead: Mapping, base: Mapping, restitution: float, drop: Mapping, contact: Mapping,
    bead_name: str = "bead", base_name: str = "base",
) -> dict:
    """Template context of ``templates/drop.in.j2`` for one drop.

    ``bead``/``base``: material dicts (density kg/m3, youngs_modulus Pa, poisson_ratio,
    sliding_friction, rolling_friction); ``drop``: the ``drop_test`` block of
    ``decks/restitution.yaml``; ``contact``: {model: hertz|hooke, rolling: epsd2, ...}.
    """
    radius, height, g = drop["bead_radius"], drop["drop_height"], drop["gravity"]
    speed = math.sqrt(2.0 * g * (height - radius))
    dt, t_contact = _timestep(bead, base, drop, radius, speed)
    sample_every = max(1, int(t_contact / drop["samples_per_contact"] / dt))
    chunk_steps = max(sample_every, int(round(drop["chunk_time"] / dt)))
    # The base is the wall type; the bead's restitution applies to the bead-base pair.
    props = materials.contact_properties(
        ["bead", "base"], {"bead": bead, "base": base}, pair_rules={},
        restitution={"bead": restitution, "base": restitution}, reference_radius=radius,
    )
    return {
        "bead_material": bead_name,
        "base_material": base_name,
        "bead_radius": radius,
        "bead_density": bead["density"],
        "drop_height": height,
        "gravity": g,
        "box_half": 4.0 * radius,
        "props": props,
        "contact": {"cohesion": None, "limit_force": False, **contact, "characteristic_velocity": speed},
        "timestep": dt,
        "rayleigh_limit": drop["rayleigh_limit"],
        "thermo_every": chunk_steps,
        "sample_every": sample_every,
        "chunk_steps": chunk_steps,
        "max_chunks": int(math.ceil(drop["max_time"] / (chunk_steps * dt))),
    }


def apex_from_trajectory(path: str | Path, radius: float, gravity: float) -> tuple[float, float]:
    """Apex of the first rebound from a trajectory file (columns time s, z m, vz m/s).

    Returns (apex, highest sampled z after the impact), m. The apex is computed from the first
    sample in free flight after the impact (centre above ``radius`` and moving up) as
    z + vz^2 / (2 g): exact for ballistic flight, whatever the sampling interval.
    """
    data = np.loadtxt(path, comments="#", ndmin=2)
    z, vz = data[:, 1], data[:, 2]
    impact = int(np.argmin(z))
    after = np.nonzero((np.arange(len(z)) > impact) & (z >= radius) & (vz > 0))[0]
    if z[impact] >= radius:
        raise liggghts.LiggghtsError(f"{path}: the bead never touched the base")
    if len(after) == 0:
        return radius, float(z[impact:].max())  # never left the base: no rebound
    i = after[0]
    return float(z[i] + vz[i] ** 2 / (2.0 * gravity)), float(z[impact:].max())


def simulate_drop(
    workdir: str | Path, bead: Mapping, base: Mapping, restitution: float, drop: Mapping, contact: Mapping,
    bead_name: str = "bead", base_name: str = "base",
) -> DropResult:
    """Render and run one drop test in ``workdir`` (created); return its rebound."""
    workdir = Path(workdir)
    context = drop_context(bead, base, restitution, drop, contact, bead_name, base_name)
    deck = liggghts.render_deck("drop.in.j2", context, workdir / "drop.in")
    run = liggghts.run_liggghts(deck, rayleigh_limit=drop["rayleigh_limit"], expected_atoms=1, progress_every_s=0)
    screen = run.screen.read_text(errors="replace")
    if "DROP_TEST_APEX_REACHED" not in screen:
        raise liggghts.LiggghtsError(
            f"{deck}: no rebound apex within max_time = {drop['max_time']} s (raise drop_test.max_time)"
        )
    apex, sampled = apex_from_trajectory(workdir / "trajectory.txt", drop["bead_radius"], drop["gravity"])
    steps = int(run.last("Step"))
    return DropResult(
        e_input=restitution,
        rebound_height_m=apex,
        alpha=alpha_from_heights(apex, drop["drop_height"], drop["bead_radius"]),
        apex_sampled_m=sampled,
        timestep_s=context["timestep"],
        steps=steps,
        wall_time_s=run.wall_time_s,
    )


def calibrate_restitution(
    simulate: Callable[[float], float], target_alpha: float, bracket: tuple[float, float] = (0.051, 1.0),
    xtol: float = 1e-5,
) -> tuple[float, list[tuple[float, float]]]:
    """Input restitution e whose simulated alpha equals ``target_alpha`` (Brent's method).

    ``simulate(e) -> alpha`` runs a drop test. Returns e and the (e, alpha) evaluations. When
    the bracket's ends do not enclose the target, the error states the reachable alpha range.
    """
    history: list[tuple[float, float]] = []

    def residual(e: float) -> float:
        alpha = simulate(e)
        history.append((e, alpha))
        return alpha - target_alpha

    lo, hi = residual(bracket[0]), residual(bracket[1])
    if lo * hi > 0:
        raise ValueError(
            f"target alpha {target_alpha:.4g} is outside the reachable range "
            f"[{history[0][1]:.4g}, {history[1][1]:.4g}] for e in {bracket}"
        )
    e = brentq(residual, *bracket, xtol=xtol)
    return e, history


def damping_consistency(stated: Mapping[str, float], measured_alpha: Mapping[str, float],
                        uncertainty: Mapping[str, float], tolerance_sigma: float = 3.0) -> list[dict]:
    """Compare stated damping ratios with those Eq. (1) gives for the measured rebounds.

    ``stated``: material -> zeta as a source states it; ``measured_alpha``: material -> alpha
    from Eq. (2); ``uncertainty``: material -> standard uncertainty of that zeta. Returns one row
    per material with ``consistent`` and a message; a swapped pair of values shows up as two
    inconsistent rows whose values match each other's measurements. This checks the paper's
    own arithmetic (its reading, Eq. 1 at the height ratio: ``zeta_paper_reading``); the damping
    ratio the simulated contact needs is the restitution study's ``zeta_from_rebound``.
    """
    rows = []
    derived = {m: zeta_from_alpha(a) for m, a in measured_alpha.items()}
    for m, z in stated.items():
        tol = tolerance_sigma * uncertainty[m]
        ok = abs(z - derived[m]) <= tol
        swapped = [o for o in derived if o != m and abs(z - derived[o]) <= tolerance_sigma * uncertainty[o]]
        msg = (
            f"{m}: stated damping ratio {z:.3g} agrees with Eq. (1) of the measured rebound ({derived[m]:.3g})"
            if ok
            else f"{m}: stated damping ratio {z:.3g} contradicts Eq. (1) of the measured rebound "
            f"({derived[m]:.3g} +- {uncertainty[m]:.2g})"
            + (f"; it matches the value of {', '.join(swapped)} (swapped?)" if swapped else "")
        )
        rows.append({"material": m, "stated_zeta": z, "zeta_paper_reading": derived[m],
                     "tolerance": tol, "consistent": ok, "message": msg})
    return rows


def restitution_of(calibration_csvs: list[str | Path], mapping: str) -> dict[str, float]:
    """Material -> input restitution e (1) under ``mapping`` ("paper" or "calibrated") from the
    restitution study's calibration rows (CSVs with ``material``, ``mapping``, ``e_input``): what
    every heap deck takes for its particles."""
    import pandas as pd

    table = pd.concat([pd.read_csv(p) for p in calibration_csvs], ignore_index=True)
    rows = table[table["mapping"] == mapping]
    if rows.empty:
        raise ValueError(f"{', '.join(map(str, calibration_csvs))}: no rows for restitution mapping {mapping!r}")
    return dict(zip(rows["material"], rows["e_input"]))
