"""Parametric study: two-ingredient mixtures (paper Table 3 and Figure 16) as heap cases.

Every configuration is a pair of ingredients A and B (material dicts) mixed 50/50 by volume. The
input restitution of an ingredient is e(zeta) of Eq. (1): LIGGGHTS's damping ratio of a
coefficientRestitution e is exactly Eq. (1)'s zeta, so a damping ratio maps to e without a drop
test. Identical configurations (Table 3's case 1 is the density ratio 2 at sliding friction 0.3)
share one ``key``, so they are simulated once.

Stiffness scaling: every ingredient's Young's modulus is multiplied by a factor (the scale's
``parametric.stiffness_scale``; 1 is the paper's moduli). The ratio between ingredients, and so
Table 3's case 3, is kept. The ``stiffness_check`` of the table repeats one case at the scale's
``parametric.stiffness_check`` factors: the paper's argument that scaling does not change the
result, tested.
"""

from __future__ import annotations

import hashlib
import json
from typing import Mapping, Sequence

from post import heap, restitution

__all__ = ["configurations", "by_key", "differing_properties", "ingredient_materials", "heap_context"]

#: Every configuration's heap: ingredients A and B in equal volume; a deck numbers the particle
#: types in this order from 1 (``post.heap.heap_context``), so A is type 1.
COMPOSITION = {"A": 0.5, "B": 0.5}


def _ingredient(base: Mapping, changes: Mapping, stiffness_scale: float) -> dict:
    # floats throughout: a density of 1300 and 1.0 * 1300 are one configuration
    out = {k: float(v) for k, v in {**base, **changes}.items()}
    # rounded to 12 digits: 1e8 * 1e-3 is the same modulus however the factor was written
    out["youngs_modulus"] = float(f"{out['youngs_modulus'] * stiffness_scale:.12g}")
    return out


def _keyed(config: dict) -> dict:
    # the key is a hash of what LIGGGHTS sees: the two ingredients after stiffness scaling
    blob = json.dumps([config["A"], config["B"]], sort_keys=True).encode()
    config["key"] = hashlib.sha256(blob).hexdigest()[:12]
    return config


def configurations(table: Mapping, stiffness_scale: float = 1.0, check_scales: Sequence[float] = ()) -> list[dict]:
    """All configurations of ``decks/parametric.yaml`` at one stiffness scale.

    ``check_scales``: the factors at which the table's ``stiffness_check`` case is repeated (the
    scale's ``parametric.stiffness_check``); ``stiffness_scale`` is always among them.

    Returns dicts with ``id``, ``study`` (``table3``, ``density_friction`` or
    ``stiffness_check``), ``A`` and ``B`` (ingredient properties, moduli in Pa after
    scaling), ``stiffness_scale`` and ``key`` (12 hex digits, equal for identical
    ingredients). Grid configurations also carry ``density_ratio`` and ``sliding_friction``.
    """
    base = table["ingredient"]
    out = []
    for case in table["table3"]:
        out.append({"id": case["id"], "study": "table3", "stiffness_scale": stiffness_scale,
                    "A": _ingredient(base, case["A"], stiffness_scale),
                    "B": _ingredient(base, case["B"], stiffness_scale)})
    grid = table["density_friction"]
    for ratio in grid["density_ratios"]:
        for friction in grid["sliding_frictions"]:
            out.append({"id": f"rho{ratio:g}-fs{friction:g}", "study": "density_friction",
                        "density_ratio": ratio, "sliding_friction": friction, "stiffness_scale": stiffness_scale,
                        "A": _ingredient(base, {"density": ratio * base["density"], "sliding_friction": friction},
                                         stiffness_scale),
                        "B": _ingredient(base, {"sliding_friction": friction}, stiffness_scale)})
    check = table.get("stiffness_check")
    if check and check_scales:
        case = next(c for c in table["table3"] if c["id"] == check["case"])
        for factor in sorted(set(check_scales) | {stiffness_scale}):
            out.append({"id": f"{case['id']}-stiffness{factor:g}", "study": "stiffness_check",
                        "case": case["id"], "stiffness_scale": factor,
                        "A": _ingredient(base, case["A"], factor), "B": _ingredient(base, case["B"], factor)})
    return [_keyed(c) for c in out]


def by_key(configs: list[Mapping]) -> dict[str, dict]:
    """One configuration per distinct key: what has to be simulated."""
    out: dict[str, dict] = {}
    for config in configs:
        out.setdefault(config["key"], {"key": config["key"], "A": config["A"], "B": config["B"], "ids": []})
        out[config["key"]]["ids"].append(config["id"])
    return out


def differing_properties(config: Mapping) -> list[str]:
    """Names of the properties in which ingredients A and B differ."""
    return sorted(k for k in config["A"] if config["A"][k] != config["B"].get(k))


def ingredient_materials(config: Mapping, materials_table: Mapping) -> tuple[dict, dict]:
    """A materials table with ingredients A, B and the study's wall, and their restitution."""
    mats = {name: {k: v for k, v in config[name].items() if k != "damping_ratio"} for name in ("A", "B")}
    mats["wall"] = materials_table["materials"]["wall"]
    table = {**materials_table, "materials": mats, "pairs": []}
    e = {name: restitution.alpha_from_zeta(config[name]["damping_ratio"]) for name in ("A", "B")}
    return table, e


def heap_context(config: Mapping, tables: Mapping, n_particles: int, seed: int, ranks: int = 1) -> dict:
    """Deck context of one configuration's heap (the repose study's funnel and procedure)."""
    mats, e = ingredient_materials(config, tables["materials"])
    case = {"id": config["id"], "composition": dict(COMPOSITION)}
    rep = tables["repose"]
    # stiffness is this study's own variable (and its stiffness_scale): the repose heaps' modulus cap does not apply
    procedure = {**rep["heap"], "youngs_modulus_cap": None}
    return heap.heap_context(case, procedure, rep["funnel"], mats, e, n_particles, seed, ranks=ranks)
