"""Parametric study: two-ingredient mixtures (paper Table 3 and Figure 16) as heap cases.

Every configuration is a pair of ingredients A and B (material dicts) mixed 50/50 by volume. The
input restitution of an ingredient is e(zeta) of Eq. (1): LIGGGHTS's damping ratio of a
coefficientRestitution e is exactly Eq. (1)'s zeta, so a damping ratio maps to e without a drop
test. Identical configurations (Table 3's case 1 is the density ratio 2 at sliding friction 0.3)
share one ``key``, so they are simulated once.
"""

from __future__ import annotations

import hashlib
import json
from typing import Mapping

from post import heap, restitution

__all__ = ["configurations", "ingredient_materials", "heap_context"]


def _ingredient(base: Mapping, changes: Mapping) -> dict:
    return {**base, **changes}


def configurations(table: Mapping) -> list[dict]:
    """All configurations of ``decks/parametric.yaml``: id, study, A, B, key (content hash)."""
    base = table["ingredient"]
    out = []
    for case in table["table3"]:
        out.append({"id": case["id"], "study": "table3",
                    "A": _ingredient(base, case["A"]), "B": _ingredient(base, case["B"])})
    grid = table["density_friction"]
    for ratio in grid["density_ratios"]:
        for friction in grid["sliding_frictions"]:
            out.append({"id": f"rho{ratio:g}-fs{friction:g}", "study": "density_friction",
                        "density_ratio": ratio, "sliding_friction": friction,
                        "A": _ingredient(base, {"density": ratio * base["density"], "sliding_friction": friction}),
                        "B": _ingredient(base, {"sliding_friction": friction})})
    for config in out:
        blob = json.dumps([config["A"], config["B"]], sort_keys=True).encode()
        config["key"] = hashlib.sha256(blob).hexdigest()[:12]
    return out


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
    case = {"id": config["id"], "composition": {"A": 0.5, "B": 0.5}}
    rep = tables["repose"]
    return heap.heap_context(case, rep["heap"], rep["funnel"], mats, e, n_particles, seed, ranks=ranks)
