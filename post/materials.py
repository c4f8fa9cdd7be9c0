"""Material properties turned into LIGGGHTS property tables, and the time-step limits they set.

The numbers live in ``decks/materials.yaml``; this module only combines them. LIGGGHTS has no
mixing rule: every pair entry (sand-rubber, particle-wall) of ``coefficientRestitution``,
``coefficientFriction``, ``coefficientRollingFriction`` and ``cohesionEnergyDensity`` is an
explicit choice, made here by a named rule or an explicit override in the table.
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence

__all__ = [
    "SOFT_LIMIT",
    "HARD_LIMIT",
    "WALL_STIFFNESS_READINGS",
    "wall_youngs_modulus",
    "youngs_modulus_of",
    "shear_modulus",
    "youngs_from_shear",
    "rayleigh_time",
    "effective_modulus",
    "hertz_time",
    "combine",
    "pair_matrix",
    "contact_properties",
]

#: LIGGGHTS rejects youngsModulus below this (Pa) unless ``soft_particles yes``.
SOFT_LIMIT = 5.0e6
#: ... and above this (Pa) unless ``hard_particles yes``.
HARD_LIMIT = 1.0e9

#: Readings of Table 1's unit-less particle-wall stiffness k_w (``stiffness_reading`` of a wall).
WALL_STIFFNESS_READINGS = ("youngs_modulus", "pfc_contact_stiffness")

#: Pair properties and the LIGGGHTS ``fix property/global`` names they become.
PAIR_PROPERTIES = {
    "restitution": "coefficientRestitution",
    "sliding_friction": "coefficientFriction",
    "rolling_friction": "coefficientRollingFriction",
    "cohesion_energy_density": "cohesionEnergyDensity",
}


def shear_modulus(youngs_modulus: float, poisson_ratio: float) -> float:
    """Shear modulus G = E / (2 (1 + nu)), Pa."""
    return youngs_modulus / (2.0 * (1.0 + poisson_ratio))


def youngs_from_shear(shear: float, poisson_ratio: float) -> float:
    """Young's modulus E = 2 G (1 + nu), Pa (the paper gives its Hertz stiffness as G)."""
    return 2.0 * shear * (1.0 + poisson_ratio)


def rayleigh_time(radius: float, density: float, youngs_modulus: float, poisson_ratio: float) -> float:
    """Rayleigh time dt_R = pi r sqrt(rho/G) / (0.1631 nu + 0.8766), s.

    The same formula as LIGGGHTS's ``fix check/timestep/gran``; radius in m, density in
    kg/m3, modulus in Pa.
    """
    g = shear_modulus(youngs_modulus, poisson_ratio)
    return math.pi * radius * math.sqrt(density / g) / (0.1631 * poisson_ratio + 0.8766)


def effective_modulus(e1: float, nu1: float, e2: float, nu2: float) -> float:
    """Pair modulus Y* = 1 / ((1 - nu1^2)/E1 + (1 - nu2^2)/E2), Pa, as LIGGGHTS combines it."""
    return 1.0 / ((1.0 - nu1**2) / e1 + (1.0 - nu2**2) / e2)


def hertz_time(m_eff: float, r_eff: float, y_eff: float, speed: float) -> float:
    """Duration of a Hertz impact 2.87 (m*^2 / (r* Y*^2 v))^0.2, s (kg, m, Pa, m/s)."""
    return 2.87 * (m_eff**2 / (r_eff * y_eff**2 * speed)) ** 0.2


def wall_youngs_modulus(stiffness: float, reading: str, reference_radius: float | None = None) -> float:
    """Young's modulus (Pa) that LIGGGHTS's Hertz wall contact gets from Table 1's k_w.

    ``youngs_modulus``: k_w is the wall's Young's modulus in Pa, used as it stands.
    ``pfc_contact_stiffness``: k_w is a PFC3D linear normal stiffness in N/m (the paper's
    simulations ran in PFC3D, Itasca 2009, where walls carry a normal stiffness ``kn`` and a
    ball-wall contact puts the ball's and the wall's springs in series). PFC3D relates an
    object's stiffness to a contact modulus by k_n = 4 R E_c, R the ball radius (Potyondy and
    Cundall 2004); the same relation turns the wall's spring into a modulus,
    E_w = k_w / (4 R), and LIGGGHTS combines it with the particle's modulus as it combines two
    particles (Y* = 1/((1-nu1^2)/Y1 + (1-nu2^2)/Y2)), the analogue of PFC's springs in series.
    A constant k_w means a modulus inversely proportional to R: ``reference_radius`` (m) is the
    drop-test bead's radius, or a heap's mean particle radius.
    """
    if reading == "youngs_modulus":
        return float(stiffness)
    if reading == "pfc_contact_stiffness":
        if reference_radius is None or reference_radius <= 0:
            raise ValueError("the pfc_contact_stiffness reading of the wall stiffness needs the particle radius "
                             "(reference_radius) to turn N/m into Pa")
        return float(stiffness) / (4.0 * reference_radius)
    raise ValueError(f"unknown wall stiffness reading {reading!r} (known: {', '.join(WALL_STIFFNESS_READINGS)})")


def youngs_modulus_of(material: Mapping, reference_radius: float | None = None) -> float:
    """A material's Young's modulus (Pa): its ``youngs_modulus``, or a wall's ``stiffness`` read by
    its ``stiffness_reading`` (`wall_youngs_modulus`)."""
    if "youngs_modulus" in material:
        return float(material["youngs_modulus"])
    return wall_youngs_modulus(material["stiffness"], material["stiffness_reading"], reference_radius)


def combine(a: float, b: float, rule: str) -> float:
    """Combine two per-material values into a pair value by a named rule."""
    if rule == "mean":
        return 0.5 * (a + b)
    if rule == "geometric_mean":
        return math.sqrt(a * b)
    if rule == "harmonic_mean":
        return 2.0 * a * b / (a + b) if a + b > 0 else 0.0
    if rule == "min":
        return min(a, b)
    if rule == "max":
        return max(a, b)
    raise ValueError(f"unknown pair rule {rule!r}")


def pair_matrix(
    types: Sequence[str],
    values: Mapping[str, float],
    rule: str,
    overrides: Mapping[frozenset, float] | None = None,
    wall: str | None = None,
    wall_factor: float = 1.0,
) -> list[list[float]]:
    """Symmetric matrix of a pair property over atom ``types`` (material names, type 1 first).

    Same-material pairs take the material's value; unlike pairs the ``overrides`` value if
    given (keyed by ``frozenset({a, b})``), else ``combine(values[a], values[b], rule)``.
    A particle-``wall`` pair takes the wall's value (the paper's particle-wall friction), or
    ``wall_factor`` times the particle's when the wall leaves the property open (None).
    """
    overrides = overrides or {}
    n = len(types)
    out = [[0.0] * n for _ in range(n)]
    for i, a in enumerate(types):
        for j, b in enumerate(types):
            key = frozenset((a, b))
            if key in overrides:
                out[i][j] = float(overrides[key])
            elif a == b:
                # a wall-wall entry never acts; LIGGGHTS still wants a valid number
                fallback = next(float(v) for v in values.values() if v is not None)
                out[i][j] = float(values[a]) if values.get(a) is not None else fallback
            elif wall in (a, b):
                other = b if a == wall else a
                value = values.get(wall)
                out[i][j] = float(value) if value is not None else wall_factor * float(values[other])
            else:
                out[i][j] = combine(float(values[a]), float(values[b]), rule)
    return out


def contact_properties(
    types: Sequence[str],
    materials: Mapping[str, Mapping],
    pair_rules: Mapping[str, str],
    pairs: Sequence[Mapping] = (),
    restitution: Mapping[str, float] | None = None,
    youngs_modulus: Mapping[str, float] | None = None,
    reference_radius: float | None = None,
    particle_restitution_factor: float = 1.0,
) -> dict:
    """Everything a deck's materials section needs, for atom ``types`` in order (the last is the wall).

    ``restitution`` gives each material's restitution (from the restitution mapping) and
    ``youngs_modulus`` optional per-material overrides (studies that vary stiffness);
    ``reference_radius`` (m) the particle radius at which a wall's ``stiffness`` is read as a
    PFC contact stiffness (`wall_youngs_modulus`); ``particle_restitution_factor`` multiplies the
    restitution of particle-particle pairs (not of particle-wall pairs: the drop test calibrates
    those; a model extension, post/extensions.py). The wall's ``rolling_friction_factor``
    (default 1) scales the particle's rolling friction into the particle-wall one. Returns
    ``per_type`` (LIGGGHTS name -> list), ``per_pair`` (LIGGGHTS name -> row-major flat
    list), and the ``soft_particles``/``hard_particles`` switches the moduli require.
    """
    restitution = dict(restitution or {})
    youngs = {m: (youngs_modulus or {}).get(m) or youngs_modulus_of(materials[m], reference_radius) for m in types}
    wall = materials[types[-1]]
    if wall.get("rolling_friction") is not None and "rolling_friction_factor" in wall:
        raise ValueError(f"material {types[-1]!r}: give rolling_friction or rolling_friction_factor, not both")
    wall_factors = {"rolling_friction": float(wall.get("rolling_friction_factor", 1.0))}
    per_type = {
        "youngsModulus": [float(youngs[m]) for m in types],
        "poissonsRatio": [float(materials[m]["poisson_ratio"]) for m in types],
    }
    per_pair = {}
    for prop, name in PAIR_PROPERTIES.items():
        values = {m: restitution.get(m) if prop == "restitution" else materials[m].get(prop) for m in types}
        if prop == "cohesion_energy_density" and all(v is None for v in values.values()):
            continue
        overrides = {
            frozenset(p["between"]): p[prop] for p in pairs if prop in p and set(p["between"]) <= set(types)
        }
        matrix = pair_matrix(types, values, pair_rules.get(prop, "mean"), overrides, wall=types[-1],
                             wall_factor=wall_factors.get(prop, 1.0))
        if prop == "restitution" and particle_restitution_factor != 1.0:
            last = len(types) - 1
            matrix = [[v * particle_restitution_factor if last not in (i, j) else v for j, v in enumerate(row)]
                      for i, row in enumerate(matrix)]
        per_pair[name] = [v for row in matrix for v in row]
    if not all(0.05 < e <= 1.0 for e in per_pair["coefficientRestitution"]):
        raise ValueError(f"restitution outside (0.05, 1]: {per_pair['coefficientRestitution']}")
    moduli = per_type["youngsModulus"]
    return {
        "n_types": len(types),
        "per_type": per_type,
        "per_pair": per_pair,
        "soft_particles": min(moduli) < SOFT_LIMIT,
        "hard_particles": max(moduli) > HARD_LIMIT,
    }
