"""Candidate extensions of the model (``decks/extensions.yaml``): load, check, apply to the tables.

An extension is one named physical hypothesis (`post.measured.CANDIDATES`) with one parameter.
Applying it at a value returns a copy of the study tables in which that value has been written
(a materials value, a stretched size set) or a model feature set; the decks are then rendered from
the copy as for any study, so the change reaches LIGGGHTS only through the tables. At its baseline
value every extension leaves the tables as they are: the baseline's decks are the studies' decks
(and their cached runs are shared).

Model features (``MODEL_FEATURES``), identity at the baseline, read by the diagnosis's runner
(`post.diagnosis_study`), the one place where they act:

* ``rubber_diameter_scale``: every rubber diameter of the heap's size set times the value (the
  size set's relative width kept).
* ``particle_restitution_factor``: particle-particle restitution = the value x the drop-calibrated
  restitution (the studies use the calibrated particle-wall value for both); particle-wall pairs keep
  the calibrated value.
* ``restitution_speed_exponent``: p of e(v) = e_cal (v / v_cal)**-p, v_cal the impact speed of the
  calibration drop (decks/restitution.yaml). LIGGGHTS 3.8's Hertz model turns a restitution
  coefficient into a damping that gives the SAME e at every impact speed, and offers no
  speed-dependent form; so a deck takes e at one speed: a drop at its own impact speed
  sqrt(2 g (H - r)), a heap at the free-fall speed from the funnel outlet to the base
  sqrt(2 g h_outlet) (an approximation: impacts in a heap spread below that speed).
"""

from __future__ import annotations

import copy
import math
import re
from dataclasses import dataclass, field, replace
from pathlib import Path

import jsonschema

from post.materials import combine
from post.measured import CANDIDATES
from post.tables import TableError, load_table

__all__ = ["MODEL_FEATURES", "Extension", "load_extensions", "apply", "baseline_features", "span_of", "stretched"]

#: Model features and their identity (baseline) values.
MODEL_FEATURES = {"rubber_diameter_scale": 1.0, "particle_restitution_factor": 1.0, "restitution_speed_exponent": 0.0}

_PAIR = re.compile(r"^pairs\[([A-Za-z0-9_]+),([A-Za-z0-9_]+)\]\.([A-Za-z_]+)$")
_CHANGE_KINDS = ("materials", "heap_span", "model")


@dataclass(frozen=True)
class Extension:
    """One candidate: ``baseline`` and the searched range [``low``, ``high``] of its parameter
    (unit: `post.measured.Candidate.unit`), and ``change`` as written in the table."""

    name: str
    baseline: float
    low: float
    high: float
    change: dict = field(default_factory=dict)

    @property
    def candidate(self):
        return CANDIDATES[self.name]

    @property
    def acts_on(self) -> tuple[str, ...]:
        return self.candidate.acts_on


def baseline_features() -> dict[str, float]:
    """The model features at their identity: the studies' model."""
    return dict(MODEL_FEATURES)


def span_of(sizes) -> float:
    """Largest over smallest of a size list."""
    return max(sizes) / min(sizes)


def stretched(sizes, span: float) -> list[float]:
    """``sizes`` stretched linearly about their mean so that largest / smallest = ``span`` (mean kept).

    Raises ValueError for span < 1 or a list of one size (nothing to stretch). The smallest size,
    mean (a - b) / (a - span b) with a > 0 > b the largest's and smallest's offsets from the mean,
    stays positive at any span.
    """
    sizes = [float(s) for s in sizes]
    mean = sum(sizes) / len(sizes)
    above, below = max(sizes) - mean, min(sizes) - mean
    if span < 1:
        raise ValueError(f"a size span (largest / smallest) is at least 1, got {span:g}")
    if above == 0:
        if span == 1:
            return sizes
        raise ValueError("a size set of one size cannot be stretched to a span")
    k = mean * (span - 1.0) / (above - span * below)
    return [mean + k * (s - mean) for s in sizes]


def _material_path(path: str) -> tuple[str, ...]:
    return tuple(path.split("."))


def _read_materials(table: dict, path: str) -> float:
    """The value at ``path`` of the materials table (an absent pair value: its pair rule's; an absent
    cohesion energy density: 0, no cohesion)."""
    pair = _PAIR.match(path)
    if pair:
        a, b, prop = pair.groups()
        for p in table["pairs"]:
            if set(p["between"]) == {a, b} and prop in p:
                return float(p[prop])
        mats = table["materials"]
        va, vb = mats[a].get(prop, 0.0), mats[b].get(prop, 0.0)
        return combine(float(va), float(vb), table["pair_rules"].get(prop, "mean"))
    node = table
    keys = _material_path(path)
    for key in keys[:-1]:
        node = node[key]
    if keys[-1] not in node:
        if keys[-1] == "cohesion_energy_density":
            return 0.0
        raise KeyError(keys[-1])
    return float(node[keys[-1]])


def _write_materials(table: dict, path: str, value: float) -> None:
    pair = _PAIR.match(path)
    if pair:
        a, b, prop = pair.groups()
        for p in table["pairs"]:
            if set(p["between"]) == {a, b}:
                p[prop] = value
                return
        table["pairs"].append({"between": [a, b], prop: value})
        return
    node = table
    keys = _material_path(path)
    for key in keys[:-1]:
        node = node[key]
    node[keys[-1]] = value


def _paths(change: dict) -> list[str]:
    paths = change.get("materials", [])
    return [paths] if isinstance(paths, str) else list(paths)


def _check(path: Path, ext: Extension, tables: dict, materials_schema: dict, from_tables: bool = False) -> Extension:
    """``ext`` checked against ``tables``; with ``from_tables`` (``baseline: tables``) its baseline is
    the tables' value. Raises `TableError` naming file, candidate and field."""
    where = f"{path}: case {ext.name!r}"
    cand = CANDIDATES.get(ext.name)
    if cand is None:
        raise TableError(f"{where}: unknown candidate (known: {', '.join(CANDIDATES)}; post/measured.py CANDIDATES "
                         "is the one list of names)")
    if not ext.low < ext.high:
        raise TableError(f"{where}: field 'range': [{ext.low:g}, {ext.high:g}] is not increasing")
    kinds = [k for k in _CHANGE_KINDS if k in ext.change]
    if len(kinds) != 1:
        raise TableError(f"{where}: field 'change': exactly one of {', '.join(_CHANGE_KINDS)} is needed, "
                         f"got {', '.join(kinds) or 'none'}")
    kind = kinds[0]
    if "contact" in ext.change and kind != "materials":
        raise TableError(f"{where}: field 'change.contact': only with a materials change")
    if kind == "model":
        feature = ext.change["model"]
        if feature not in MODEL_FEATURES:
            raise TableError(f"{where}: field 'change.model': unknown model feature {feature!r} "
                             f"(known: {', '.join(MODEL_FEATURES)})")
        if from_tables:
            raise TableError(f"{where}: field 'baseline': a model feature is in no table; its baseline is its "
                             f"identity, {MODEL_FEATURES[feature]:g}: write the number")
        actual = MODEL_FEATURES[feature]
    elif kind == "heap_span":
        name = ext.change["heap_span"]
        sizes = tables["repose"]["heap"].get(name)
        if not (isinstance(sizes, list) and len(sizes) > 1):
            raise TableError(f"{where}: field 'change.heap_span': decks/repose.yaml heap has no size list {name!r}")
        actual = span_of(sizes)
    else:
        values = []
        for p in _paths(ext.change):
            try:
                values.append(_read_materials(tables["materials"], p))
            except (KeyError, TypeError):
                raise TableError(f"{where}: field 'change.materials': {p!r} names no value of decks/materials.yaml") from None
        if max(values) - min(values) > 1e-9 * max(1.0, abs(values[0])):
            raise TableError(f"{where}: field 'change.materials': the paths hold different values {values}: "
                             "one parameter cannot be the baseline of all")
        actual = values[0]
    if from_tables:
        ext = replace(ext, baseline=float(actual))
    for end, x in (("range.0", ext.low), ("range.1", ext.high), ("baseline", ext.baseline)):
        if x not in cand.range:
            raise TableError(f"{where}: field {end!r}: {x:g} is outside {cand.range} ({cand.parameter})")
    if not ext.low <= ext.baseline <= ext.high:
        raise TableError(f"{where}: field 'baseline': {ext.baseline:g} is outside the range "
                         f"[{ext.low:g}, {ext.high:g}]")
    if kind == "materials":
        trial = apply(tables, ext, ext.high)["materials"]
        try:
            jsonschema.validate(trial, materials_schema)
        except jsonschema.ValidationError as err:
            raise TableError(f"{where}: field 'change.materials': decks/materials.yaml with the change is not "
                             f"valid: {err.message}") from None
    if abs(actual - ext.baseline) > 1e-9 * max(1.0, abs(actual)):
        raise TableError(f"{where}: field 'baseline': {ext.baseline:g} is not the tables' value {actual:.10g}: "
                         "the baseline is the studies' model (write `baseline: tables` to take it from them)")
    return ext


def load_extensions(tables: dict, root: str | Path = ".") -> dict[str, Extension]:
    """The candidates of ``root/decks/extensions.yaml``, checked against ``tables`` (`config.load_tables`).

    Raises `TableError` naming the file, the candidate and the field: an unknown name, a range not
    increasing or outside the parameter's physical range, a baseline outside the range or not the
    tables' value, an unknown model feature, a path that names nothing.
    """
    from importlib import resources

    import yaml

    path = Path(root) / "decks" / "extensions.yaml"
    table = load_table(path, "extensions")
    schema = yaml.safe_load(resources.files("post.schemas").joinpath("materials.schema.yaml").read_text())
    out = {}
    for name, entry in table["candidates"].items():
        from_tables = entry["baseline"] == "tables"
        ext = Extension(name=name, baseline=math.nan if from_tables else float(entry["baseline"]),
                        low=float(entry["range"][0]), high=float(entry["range"][1]), change=dict(entry["change"]))
        out[name] = _check(path, ext, tables, schema, from_tables)
    return _scale_ranges(out, tables)


def _scale_ranges(exts: dict[str, Extension], tables: dict) -> dict[str, Extension]:
    """``exts`` with the ranges of the scale's ``diagnosis.ranges`` (decks/scales/<scale>.yaml), where
    a scale's heaps cannot take the whole of a candidate's range (1500-particle mixtures with rubber
    0.6 times the sand's size have no slope). A scale's range must lie inside the candidate's and
    hold its baseline; `TableError` naming the scale file, the candidate and the field otherwise."""
    ranges = tables["scale"].get("diagnosis", {}).get("ranges") or {}
    where = f"decks/scales/{tables['scale']['scale']}.yaml: field 'diagnosis.ranges"
    out = dict(exts)
    for name, (low, high) in ranges.items():
        if name not in exts:
            raise TableError(f"{where}.{name}': unknown candidate (decks/extensions.yaml has {', '.join(exts)})")
        ext = exts[name]
        if not (ext.low <= low < high <= ext.high):
            raise TableError(f"{where}.{name}': [{low:g}, {high:g}] is not an increasing range inside the "
                             f"candidate's [{ext.low:g}, {ext.high:g}] (decks/extensions.yaml)")
        if not low <= ext.baseline <= high:
            raise TableError(f"{where}.{name}': [{low:g}, {high:g}] does not hold the baseline {ext.baseline:g}")
        out[name] = replace(ext, low=float(low), high=float(high))
    return out


def apply(tables: dict, ext: Extension, value: float) -> dict:
    """A copy of ``tables`` with ``ext``'s parameter at ``value``; ``tables["model_features"]`` holds
    the model features (their identities unless ``ext`` sets one). At the baseline value the copy's
    decks are the originals' (a contact switch is only made away from the baseline)."""
    out = copy.deepcopy(tables)
    out["model_features"] = {**baseline_features(), **tables.get("model_features", {})}
    # the studies' size set, which defines a heap's amount of material (scale diagnosis.heap_amount)
    out.setdefault("studies_particle_diameters", list(tables["repose"]["heap"]["particle_diameters"]))
    value = float(value)
    change = ext.change
    if "model" in change:
        out["model_features"][change["model"]] = value
    elif "heap_span" in change:
        name = change["heap_span"]
        if not math.isclose(value, ext.baseline, rel_tol=1e-12):
            out["repose"]["heap"][name] = stretched(tables["repose"]["heap"][name], value)
    else:
        if math.isclose(value, ext.baseline, rel_tol=1e-12, abs_tol=0.0):
            return out
        for p in _paths(change):
            _write_materials(out["materials"], p, value)
        for key, keyword in change.get("contact", {}).items():
            out["repose"]["heap"]["contact"] = {**out["repose"]["heap"]["contact"], key: keyword}
    return out
