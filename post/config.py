"""The study tables of ``decks/``, loaded and cross-checked together, for one scale.

``load_tables(root, scale)`` is what the Snakefile calls at parse time (so ``snakemake -n``
already fails on a bad table) and what every workflow command calls again: one loader, one
set of checks. ``python -m post.config [--scale S]`` checks the tables from the shell.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from post import cli
from post.tables import TableError, case_ids, load_table, require_known

__all__ = ["TableError", "load_tables", "measured_rebound", "sweep_zetas", "series_material"]

TABLES = {
    "materials": ("decks/materials.yaml", "materials"),
    "restitution": ("decks/restitution.yaml", "restitution"),
    "measured_restitution": ("decks/measured/restitution.yaml", "measured_restitution"),
    "repose": ("decks/repose.yaml", "repose"),
    "measured_repose": ("decks/measured/repose.yaml", "measured_repose"),
    "segregation": ("decks/segregation.yaml", "segregation"),
    "measured_segregation": ("decks/measured/segregation.yaml", "measured_segregation"),
    "parametric": ("decks/parametric.yaml", "parametric"),
    "equivalence": ("decks/equivalence.yaml", "equivalence"),
}


def _check_materials(path: Path, table: dict) -> None:
    names = table["materials"]
    for pair in table["pairs"]:
        case = "-".join(pair["between"])
        for i, name in enumerate(pair["between"]):
            require_known(path, case, f"between.{i}", name, names)


def _check_restitution(path: Path, table: dict, materials: dict, measured: dict) -> None:
    cal = table["calibration"]
    case_ids(path, cal["cases"])
    for case in cal["cases"]:
        require_known(path, case["id"], "material", case["material"], materials["materials"])
        if "density" not in materials["materials"][case["material"]]:
            raise TableError(f"{path}: case {case['id']!r}: field 'material': material "
                             f"{case['material']!r} has no density in decks/materials.yaml")
        require_known(path, case["id"], "measured", case["measured"], measured["beads"])
    case_ids(path, table["sweep"]["series"], what="series")
    sweep = table["sweep"]
    if sweep["zeta_max"] < sweep["zeta_min"]:
        raise TableError(f"{path}: field 'sweep.zeta_max': {sweep['zeta_max']} is below zeta_min {sweep['zeta_min']}")
    drop = table["drop_test"]
    if drop["drop_height"] <= drop["bead_radius"]:
        raise TableError(f"{path}: field 'drop_test.drop_height': {drop['drop_height']} m does not "
                         f"exceed the bead radius {drop['bead_radius']} m")


def load_tables(root: str | Path = ".", scale: str = "default") -> dict:
    """All study tables plus the scale, validated; raises `TableError` naming file, case, field."""
    root = Path(root)
    scale_path = root / "decks" / "scales" / f"{scale}.yaml"
    if not scale_path.exists():
        known = sorted(p.stem for p in (root / "decks" / "scales").glob("*.yaml"))
        raise TableError(f"{scale_path}: unknown scale {scale!r} (known: {', '.join(known)})")
    tables = {"scale": load_table(scale_path, "scale")}
    for key, (rel, schema) in TABLES.items():
        tables[key] = load_table(root / rel, schema)
    _check_materials(root / TABLES["materials"][0], tables["materials"])
    _check_restitution(root / TABLES["restitution"][0], tables["restitution"], tables["materials"],
                       tables["measured_restitution"])
    _check_repose(root / TABLES["repose"][0], tables["repose"], tables["materials"], tables["measured_repose"])
    # gravity is defined once (decks/materials.yaml) and handed to every study's procedure
    for block in (tables["restitution"]["drop_test"], tables["repose"]["heap"]):
        block["gravity"] = tables["materials"]["gravity"]
    _check_drop_matches_measurement(root / TABLES["restitution"][0], tables["restitution"], tables["measured_restitution"])
    _check_heap_inputs(root / TABLES["repose"][0], tables)
    seg_path, seg = root / TABLES["segregation"][0], tables["segregation"]
    require_known(seg_path, seg["case"], "case", seg["case"], [c["id"] for c in tables["repose"]["cases"]])
    seg_case = next(c for c in tables["repose"]["cases"] if c["id"] == seg["case"])
    require_known(seg_path, seg["case"], "sand_material", seg["sand_material"], seg_case["composition"])
    _check_parametric(root / TABLES["parametric"][0], tables["parametric"])
    eq_path = root / TABLES["equivalence"][0]
    for i, case in enumerate(tables["equivalence"]["cases"]):
        require_known(eq_path, case, f"cases.{i}", case, [c["id"] for c in tables["repose"]["cases"]])
    sweep_case = tables["equivalence"]["sweeps"]["case"]
    require_known(eq_path, "sweeps", "sweeps.case", sweep_case, tables["equivalence"]["cases"])
    require_known(eq_path, "pair_rules", "pair_rules.case", tables["equivalence"]["pair_rules"]["case"],
                  tables["equivalence"]["cases"])
    for i, case in enumerate(tables["equivalence"]["powered"]["cases"]):
        require_known(eq_path, "powered", f"powered.cases.{i}", case, tables["equivalence"]["cases"])
    eq_scale = tables["scale"]["equivalence"]
    if eq_scale["sweep_seeds"] > eq_scale["seeds"]:
        raise TableError(f"{scale_path}: field 'equivalence.sweep_seeds': {eq_scale['sweep_seeds']} exceeds "
                         f"equivalence.seeds {eq_scale['seeds']} (the sweeps pair with the reference seeds)")
    dg_scale = tables["scale"]["diagnosis"]
    if dg_scale["design_heap_seeds"] > dg_scale["seeds"]:
        raise TableError(f"{scale_path}: field 'diagnosis.design_heap_seeds': {dg_scale['design_heap_seeds']} exceeds "
                         f"diagnosis.seeds {dg_scale['seeds']} (a design point's heaps are the baseline's first seeds)")
    if eq_scale["powered_seeds"] < eq_scale["seeds"] + 2:
        raise TableError(f"{scale_path}: field 'equivalence.powered_seeds': {eq_scale['powered_seeds']} leaves fewer than "
                         f"2 pairs after the pilots' equivalence.seeds {eq_scale['seeds']} (the powered test pairs "
                         f"only new seeds)")
    size_case = tables["scale"]["repose"]["size_study"]["case"]
    require_known(scale_path, "size_study", "repose.size_study.case", size_case,
                  [c["id"] for c in tables["repose"]["cases"]])
    return tables


def _check_parametric(path: Path, table: dict) -> None:
    case_ids(path, table["table3"])
    ids = [c["id"] for c in table["table3"]]
    check = table.get("stiffness_check")
    if check:
        require_known(path, "stiffness_check", "stiffness_check.case", check["case"], ids)
    for case in table.get("paper", {}).get("Cs", {}):
        require_known(path, case, "paper.Cs", case, ids)


def _check_drop_matches_measurement(path: Path, table: dict, measured: dict) -> None:
    """The simulated drop must be the measured one: same drop height and bead radius."""
    drop = table["drop_test"]
    for field, key in (("drop_height", "drop_height_mm"), ("bead_radius", "bead_radius_mm")):
        m = measured[key]
        if abs(drop[field] * 1e3 - m["value"]) > m["uncertainty"]:
            raise TableError(f"{path}: field 'drop_test.{field}': {drop[field]} m differs from the measured "
                             f"{m['value']} +- {m['uncertainty']} mm (decks/measured/restitution.yaml, {key})")


def _check_heap_inputs(path: Path, tables: dict) -> None:
    """Every heap material has a wall to stand on, frictions, and a restitution calibration."""
    mats = tables["materials"]["materials"]
    if "wall" not in mats:
        raise TableError(f"{TABLES['materials'][0]}: field 'materials.wall': the walls' material is missing")
    calibrated = {c["material"] for c in tables["restitution"]["calibration"]["cases"]}
    mapping = tables["repose"]["heap"]["restitution_mapping"]
    if mapping not in tables["restitution"]["calibration"]["mappings"]:
        raise TableError(f"{path}: field 'heap.restitution_mapping': {mapping!r} is not among the restitution "
                         f"study's mappings {tables['restitution']['calibration']['mappings']} (decks/restitution.yaml)")
    for case in tables["repose"]["cases"]:
        for name in case["composition"]:
            for prop in ("sliding_friction", "rolling_friction"):
                if prop not in mats[name]:
                    raise TableError(f"{TABLES['materials'][0]}: case {name!r}: field '{prop}': required for a heap material")
            if name not in calibrated:
                raise TableError(f"{path}: case {case['id']!r}: field 'composition.{name}': no restitution "
                                 f"calibration case for material {name!r} in decks/restitution.yaml")


def _check_repose(path: Path, table: dict, materials: dict, measured: dict) -> None:
    from post.funnel import validate_funnel

    try:
        validate_funnel(table["funnel"])
    except ValueError as err:
        raise TableError(f"{path}: field 'funnel': {err}") from None
    ids = case_ids(path, table["cases"])
    for i, name in enumerate(table["calibration"]["cases"]):
        require_known(path, name, f"calibration.cases.{i}", name, ids)
    lo, hi = table["calibration"]["rolling_friction_range"]
    if not lo < hi:
        raise TableError(f"{path}: field 'calibration.rolling_friction_range': {lo} is not below {hi}")
    known = materials["materials"]
    for case in table["cases"]:
        for name in case["composition"]:
            require_known(path, case["id"], f"composition.{name}", name, known)
            if "density" not in known[name]:
                raise TableError(f"{path}: case {case['id']!r}: field 'composition.{name}': "
                                 f"material {name!r} has no density in decks/materials.yaml")
        for name in case.get("overrides", {}):
            require_known(path, case["id"], f"overrides.{name}", name, known)
        total = sum(case["composition"].values())
        if case["id"] in table["calibration"]["cases"]:
            if len(case["composition"]) != 1:
                raise TableError(f"{path}: case {case['id']!r}: field 'composition': only one-material cases can be calibrated")
            if case.get("measured") not in measured["angles_deg"]:
                raise TableError(f"{path}: case {case['id']!r}: field 'measured': no measured angle "
                                 f"{case.get('measured')!r} in decks/measured/repose.yaml to calibrate against")
        if abs(total - 1.0) > 1e-6:
            raise TableError(f"{path}: case {case['id']!r}: field 'composition': volume fractions sum to {total}, not 1")


def measured_rebound(measured: dict, bead: str) -> dict:
    """Measured mean rebound of ``bead`` with its uncertainty, and Eq. (2)'s alpha (SI units).

    Standard uncertainty of the mean: sd/sqrt(n) combined with the reading uncertainty;
    alpha's uncertainty propagates those of h, H and r to first order.
    """
    from post.restitution import alpha_from_heights

    b = measured["beads"][bead]
    n = b["n_beads"] * b["drops_per_bead"]
    h = b["rebound_mm"]["value"] * 1e-3
    u_h = math.hypot(b["rebound_mm"]["sd_per_drop"] / math.sqrt(n), b["rebound_mm"]["reading_uncertainty"]) * 1e-3
    big_h, u_big_h = measured["drop_height_mm"]["value"] * 1e-3, measured["drop_height_mm"]["uncertainty"] * 1e-3
    r, u_r = measured["bead_radius_mm"]["value"] * 1e-3, measured["bead_radius_mm"]["uncertainty"] * 1e-3
    alpha = alpha_from_heights(h, big_h, r)
    d_h, d_big_h = 1.0 / (big_h - r), -alpha / (big_h - r)
    d_r = (-(big_h - r) + (h - r)) / (big_h - r) ** 2
    u_alpha = math.sqrt((d_h * u_h) ** 2 + (d_big_h * u_big_h) ** 2 + (d_r * u_r) ** 2)
    return {"rebound_m": h, "rebound_u_m": u_h, "drop_height_m": big_h, "bead_radius_m": r,
            "alpha": alpha, "alpha_u": u_alpha, "n_drops": n}


def sweep_zetas(tables: dict) -> list[float]:
    """The damping ratios of the Figure 5 sweep at this scale (evenly spaced, both ends included)."""
    sweep, n = tables["restitution"]["sweep"], tables["scale"]["restitution"]["zeta_points"]
    return [sweep["zeta_min"] + (sweep["zeta_max"] - sweep["zeta_min"]) * i / (n - 1) for i in range(n)]


def series_material(sweep: dict, series: dict) -> dict:
    """Material dict of a Figure 5 series (Young's modulus from G and nu when G is given)."""
    from post.materials import youngs_from_shear

    youngs = series.get("youngs_modulus") or youngs_from_shear(series["shear_modulus"], series["poisson_ratio"])
    return {"density": series["density"], "youngs_modulus": youngs, "poisson_ratio": series["poisson_ratio"],
            **sweep["friction"]}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m post.config", description="Check the study tables.")
    parser.add_argument("--root", default=".")
    parser.add_argument("--scale", default="default")
    args = parser.parse_args(argv)
    try:
        load_tables(args.root, args.scale)
    except TableError as err:
        # a table error names its file and field on each line already
        return cli.refuse(str(err))
    print(f"tables OK (scale {args.scale})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
