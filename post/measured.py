"""Measured data of every study in one form, and truth files of planted effects.

A measured-data file (``decks/measured/<dataset>.yaml``; the paper's own data is
``decks/measured/paper.yaml``) is one list of measurements, whatever the study::

    dataset: paper                       # a name usable in a path
    source: Wang, Deng, Taheri, ...      # where the data come from
    measurements:
      - study: repose
        observable: angle_lab
        conditions: {rubber_fraction: 0.0}
        value: 31.1
        uncertainty: 1.0                 # or replicates: [31.0, 30.6, 31.7]
        unit: deg
        basis: paper text; uncertainty assumed   # optional: where the value comes from

``load_measured(path)`` returns a `MeasuredData`; a bad file raises
`MeasuredDataError` (a `post.tables.TableError`, hence a ``ValueError``) before any
simulation, one line per problem, each naming the file, the measurement (its
0-based index in ``measurements`` and its study/observable) and the field::

    decks/measured/lab.yaml: measurement 2 (repose/angle_lab): field 'unit': 'mm' does not
    fit angle_lab, an angle (allowed: deg)

``python -m post.measured FILE`` validates a measured-data or a truth file and prints it.

Studies, observables, units and ranges
--------------------------------------
Every observable is computed from a simulation the way the laboratory measured
it; the operator is named here (``Observable.operator``) and, where a quantity can
be read in more than one way, in the observable's name (``angle_lab`` is not
``angle_slicing``: on the same heap they differ by degrees).

=========== =================== =========== =========== ========================================
study       observable          kind        range       operator (simulation side)
=========== =================== =========== =========== ========================================
restitution rebound_height      length      (0, H]      apex of the bead centre after the first
                                                        impact (post.restitution.apex_from_trajectory)
repose      angle_lab           angle       (0, 90) deg atan(2 H / D), H apex above the base, D
                                                        the outline's diameter averaged over two
                                                        directions (post.repose.ruler_reading):
                                                        the paper's experiment
repose      angle_slicing       angle       (0, 90) deg circle slicing at the base and at 80 % of
                                                        the apex (post.repose.slicing_angle)
repose      angle_conefit       angle       (0, 90) deg least-squares cone fit of the flank
                                                        (post.repose.cone_fit_angle)
repose      heap_height         length      (0, inf)    H of post.repose.ruler_reading
repose      base_radius         length      (0, inf)    D / 2 of post.repose.ruler_reading
segregation sand_fraction_inner fraction    [0, 1]      sand area fraction of the plan view of the
                                                        truncated heap, circle r < R/2: DIP
                                                        (post.segregation.plan_view_fractions on
                                                        particles, post.dip on a photograph)
segregation sand_fraction_outer fraction    [0, 1]      the same, ring R/2 <= r < R
segregation Cs                  coefficient [-1, 1]     Eq. (5) of the two plan-view fractions
                                                        (post.segregation.segregation_coefficient)
=========== =================== =========== =========== ========================================

H in the rebound's range is the measurement's drop height: a bead does not
rebound above its release (no energy gain). Heights are heights of the bead's
CENTRE above the base, as in post.restitution (Eq. 2 subtracts r from both).

Units (``unit``, a string) are a small fixed set per kind; the loaded object keeps
the declared unit and gives ``value_si`` in the kind's base unit:

* length: ``mm`` or ``m``; base unit m.
* angle: ``deg`` only; base unit deg (the degree is accepted for use with the SI,
  and every angle of the project is in degrees; radians would invite a silent
  factor of 57).
* fraction: ``fraction`` or ``"1"`` (quoted: a unit is a string), or ``percent``
  (the paper states its fractions in percent, so a transcription can keep them;
  ``value_si`` divides by 100 and the range check applies to ``value_si``).
* coefficient (Cs): ``"1"`` or ``percent``.

Conditions
----------
Each study requires all of its conditions, and knows no others. Conditions are
written in a fixed unit (no ``unit`` of their own), given below.

* ``material`` (restitution): the bead's material, a particle material of
  decks/materials.yaml (one with a density: sand, rubber; the paper's silica
  beads are the sand's material).
* ``drop_height`` (restitution): release height of the bead's centre above the
  base, in mm, > 0 (the paper states 340 mm).
* ``rubber_fraction`` (repose, segregation): volume fraction of rubber in the
  poured mixture, in [0, 1]: 0 sand, 1 rubber, 0.5 the paper's 50/50 heap;
  segregation needs a mixture, (0, 1).

A segregation measurement of a one-material heap is rejected: its sand fraction
is 0 or 1 whatever happens, and its Cs is 0 or 0/0.

Uncertainty
-----------
``uncertainty`` is the standard uncertainty of ``value`` (one standard deviation;
for a mean, the standard deviation of the mean), in the declared unit, and must be
positive: a zero uncertainty makes any chi-square infinite. It is either

* a positive number, or
* the replicates themselves, a list of at least two values (each within the
  observable's range). Then ``value`` may be omitted (it is their mean); if it is
  given it must equal their mean within the rounding of the value as written
  (half a unit of its last digit), and the uncertainty is ``s / sqrt(n)``, s the
  sample standard deviation (n - 1). Replicates that are all equal give s = 0 and
  are rejected: state the resolution as a number instead.

Other rules: numbers must be YAML numbers (``"31.1"`` in quotes is a string and is
rejected, as in every table of decks/); a measurement appears once (same study,
observable and conditions); ``Cs`` is rejected where both sand fractions are
listed at the same conditions, because it is a function of the two (Eq. 5) and a
chi-square over the dataset would count the same data twice (Cs with one fraction,
or alone, is accepted).

Truth files of planted effects
------------------------------
A truth file says which effect a synthetic dataset was made with::

    dataset: planted-density            # the synthetic dataset's name
    extension: rubber_density           # one of CANDIDATES, or none
    value: 1100.0                       # the candidate's parameter (null for none)
    seed: 7                             # non-negative integer
    conditions:                         # optional, per condition; defaults below
      rubber_fraction: [0.0, 0.25, 0.5, 0.75, 1.0]
    observables: [rebound_height, angle_lab]   # optional; default DEFAULT_TRUTH_OBSERVABLES

``CANDIDATES`` (below) is the one list of extensions; a later table of extensions
is cross-checked against it. Their parameters: ``size_ratio`` (rubber-to-sand
diameter ratio, > 0), ``polydispersity`` (largest over smallest diameter of the size set, >= 1),
``rubber_density`` (kg/m3, > 0), ``cross_friction`` (sand-rubber sliding friction,
>= 0), ``cohesion`` (cohesion energy density, J/m3, >= 0), ``pp_restitution``
(particle-particle restitution over the drop-calibrated value, > 0) and ``speed_dependent_restitution`` (the
exponent p >= 0 of e ~ v**-p; the one that acts on the drop test, hence the second
drop height). ``value`` is null exactly when ``extension`` is none,
and otherwise a number in the candidate's range. ``conditions`` maps condition
names (those above) to lists of distinct values, each valid as above; a condition
not given takes its default (`DEFAULT_TRUTH_CONDITIONS`; the materials default to
the particle materials), so that there are always conditions to hold out: five
rubber fractions and two drop heights (the paper's 340 mm and half of it; the
second is a choice of the synthetic design, not a measured value).
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
from dataclasses import dataclass
from decimal import Decimal
from importlib import resources
from pathlib import Path
from typing import Any

import jsonschema
import yaml

from post import cli
from post.tables import _FLOAT_RE, TableError, load_yaml

__all__ = [
    "MeasuredDataError", "Interval", "Observable", "Condition", "Candidate", "UNITS", "STUDIES",
    "OBSERVABLES", "CONDITIONS", "CANDIDATES", "DEFAULT_TRUTH_CONDITIONS", "Measurement",
    "MeasuredData", "Truth", "DEFAULT_TRUTH_OBSERVABLES", "particle_materials", "load_measured", "load_truth", "main",
]


class MeasuredDataError(TableError):
    """A measured-data or truth file is malformed; each line names file, measurement and field."""


# --------------------------------------------------------------------------- catalogue


@dataclass(frozen=True)
class Interval:
    """A range of physical values, each end open or closed."""

    lo: float
    hi: float
    lo_open: bool = False
    hi_open: bool = False

    def __contains__(self, x: float) -> bool:
        above = x > self.lo if self.lo_open else x >= self.lo
        below = x < self.hi if self.hi_open else x <= self.hi
        return above and below

    def __str__(self) -> str:
        return f"{'(' if self.lo_open else '['}{self.lo:g}, {self.hi:g}{')' if self.hi_open else ']'}"


POSITIVE = Interval(0.0, math.inf, lo_open=True, hi_open=True)
NON_NEGATIVE = Interval(0.0, math.inf, hi_open=True)
UNIT_INTERVAL = Interval(0.0, 1.0)

#: Accepted units of each kind of quantity: factor to the kind's base unit (first entry = base).
UNITS: dict[str, dict[str, float]] = {
    "length": {"m": 1.0, "mm": 1e-3},
    "angle": {"deg": 1.0},
    "fraction": {"1": 1.0, "fraction": 1.0, "percent": 0.01},
    "coefficient": {"1": 1.0, "percent": 0.01},
}


def base_unit(kind: str) -> str:
    """The unit ``value_si`` is in for a kind of quantity (m, deg, 1)."""
    return next(iter(UNITS[kind]))


@dataclass(frozen=True)
class Observable:
    """What a study measures: kind of quantity, physical range (base unit) and operator."""

    name: str
    study: str
    kind: str
    range: Interval
    operator: str


@dataclass(frozen=True)
class Condition:
    """A condition of a measurement, in a fixed unit (``None`` for a material name)."""

    name: str
    unit: str | None
    range: Interval | None
    meaning: str


CONDITIONS: dict[str, Condition] = {c.name: c for c in (
    Condition("material", None, None, "the bead's material, a particle material of decks/materials.yaml"),
    Condition("drop_height", "mm", POSITIVE, "release height of the bead's centre above the base"),
    Condition("rubber_fraction", "1", UNIT_INTERVAL,
              "volume fraction of rubber in the poured mixture (0 sand, 1 rubber, 0.5 the 50/50 heap)"),
)}

_ANGLE = Interval(0.0, 90.0, lo_open=True, hi_open=True)
_PLAN_VIEW = ("sand area fraction of the plan view of the heap truncated at mid height (DIP: "
              "post.segregation.plan_view_fractions on particles, post.dip on a photograph)")

OBSERVABLES: dict[tuple[str, str], Observable] = {(o.study, o.name): o for o in (
    Observable("rebound_height", "restitution", "length", POSITIVE,
               "apex of the bead centre after the first impact (post.restitution.apex_from_trajectory)"),
    Observable("angle_lab", "repose", "angle", _ANGLE,
               "atan(2H/D) from the apex height H and the outline diameter D in two directions "
               "(post.repose.ruler_reading), as the paper's experiment read its heaps"),
    Observable("angle_slicing", "repose", "angle", _ANGLE,
               "circle slicing at the base and at 80 % of the apex (post.repose.slicing_angle)"),
    Observable("angle_conefit", "repose", "angle", _ANGLE,
               "least-squares cone fit of the flank (post.repose.cone_fit_angle)"),
    Observable("heap_height", "repose", "length", POSITIVE, "H of post.repose.ruler_reading"),
    Observable("base_radius", "repose", "length", POSITIVE, "D/2 of post.repose.ruler_reading"),
    Observable("sand_fraction_inner", "segregation", "fraction", UNIT_INTERVAL, _PLAN_VIEW + ", circle r < R/2"),
    Observable("sand_fraction_outer", "segregation", "fraction", UNIT_INTERVAL, _PLAN_VIEW + ", ring R/2 <= r < R"),
    Observable("Cs", "segregation", "coefficient", Interval(-1.0, 1.0),
               "Eq. (5) of the two plan-view fractions (post.segregation.segregation_coefficient)"),
)}

_STUDY_CONDITIONS = {
    "restitution": ("material", "drop_height"),
    "repose": ("rubber_fraction",),
    "segregation": ("rubber_fraction",),
}
#: Each study's conditions (all required) and observables.
STUDIES: dict[str, dict[str, tuple[str, ...]]] = {
    study: {"conditions": conditions,
            "observables": tuple(o.name for o in OBSERVABLES.values() if o.study == study)}
    for study, conditions in _STUDY_CONDITIONS.items()
}

#: Segregation needs a mixture: a one-material heap has nothing to segregate.
MIXTURE = Interval(0.0, 1.0, lo_open=True, hi_open=True)
#: Cs is Eq. (5) of these two: never listed together with both at the same conditions.
CS_INPUTS = ("sand_fraction_inner", "sand_fraction_outer")


@dataclass(frozen=True)
class Candidate:
    """A candidate extension of the model: its parameter's meaning, unit, range, studies it acts on."""

    name: str
    parameter: str
    unit: str
    range: Interval
    acts_on: tuple[str, ...]


HEAPS = ("repose", "segregation")

#: The one list of candidate extensions (truth files and the later table of extensions).
CANDIDATES: dict[str, Candidate] = {c.name: c for c in (
    Candidate("size_ratio", "rubber-to-sand particle diameter ratio (1: equal sizes, the paper's)",
              "1", POSITIVE, HEAPS),
    Candidate("polydispersity", "largest over smallest diameter of the size set, mean kept (1: one size)",
              "1", Interval(1.0, math.inf, hi_open=True), HEAPS),
    Candidate("rubber_density", "density of the rubber particles", "kg/m3", POSITIVE, HEAPS),
    Candidate("cross_friction", "sliding friction coefficient of sand-rubber contacts", "1", NON_NEGATIVE, HEAPS),
    Candidate("cohesion", "cohesion energy density of particle contacts", "J/m3", NON_NEGATIVE, HEAPS),
    Candidate("pp_restitution", "particle-particle restitution as a fraction of the drop-calibrated "
              "(particle-wall) value", "1", POSITIVE, HEAPS),
    Candidate("speed_dependent_restitution",
              "exponent p of e(v) = e_ref (v / v_ref)**-p, v_ref the impact speed of the calibration drop "
              "(0: constant restitution)", "1", NON_NEGATIVE, ("restitution",) + HEAPS),
)}
NO_EXTENSION = "none"

#: Observables a truth file's synthetic dataset holds by default: what the paper's experiment
#: measured (the rebound, the laboratory's angle, the plan view's two sand fractions).
DEFAULT_TRUTH_OBSERVABLES = ("rebound_height", "angle_lab", "sand_fraction_inner", "sand_fraction_outer")

#: Default conditions of a truth file (material: the particle materials, filled at load).
DEFAULT_TRUTH_CONDITIONS: dict[str, tuple] = {
    "rubber_fraction": (0.0, 0.25, 0.5, 0.75, 1.0),
    "drop_height": (340.0, 170.0),   # mm: the paper's release height, and half of it (a design choice)
}


def particle_materials(root: str | Path = ".") -> tuple[str, ...]:
    """Names of the particle materials of ``root/decks/materials.yaml`` (those with a density).

    Read without that table's schema: a material's name is all that is needed here, and the
    walls' material has no density.
    """
    path = Path(root) / "decks" / "materials.yaml"
    try:
        table = load_yaml(path)
    except TableError as err:
        raise MeasuredDataError(str(err)) from None
    mats = table.get("materials") if isinstance(table, dict) else None
    if not isinstance(mats, dict):
        raise MeasuredDataError(f"{path}: field 'materials': required to name the materials of a measurement")
    return tuple(sorted(n for n, m in mats.items() if isinstance(m, dict) and "density" in m))


# --------------------------------------------------------------------------- loaded objects


@dataclass(frozen=True)
class Measurement:
    """One measured value: ``value`` and ``uncertainty`` (standard uncertainty) in ``unit``.

    ``conditions`` as written (drop_height in mm); ``replicates`` in ``unit`` or None;
    ``index`` is the 0-based position in the file's ``measurements``.
    """

    index: int
    study: str
    observable: str
    conditions: dict
    value: float
    uncertainty: float
    replicates: tuple[float, ...] | None
    unit: str
    basis: str | None = None

    @property
    def spec(self) -> Observable:
        return OBSERVABLES[(self.study, self.observable)]

    @property
    def operator(self) -> str:
        """How a simulation is read to compare with this value."""
        return self.spec.operator

    @property
    def si_unit(self) -> str:
        return base_unit(self.spec.kind)

    @property
    def _factor(self) -> float:
        return UNITS[self.spec.kind][self.unit]

    @property
    def value_si(self) -> float:
        """``value`` in the base unit (m, deg, 1)."""
        return self.value * self._factor

    @property
    def uncertainty_si(self) -> float:
        """``uncertainty`` in the base unit (m, deg, 1)."""
        return self.uncertainty * self._factor

    @property
    def replicates_si(self) -> tuple[float, ...] | None:
        return None if self.replicates is None else tuple(r * self._factor for r in self.replicates)

    @property
    def conditions_si(self) -> dict:
        """Conditions in SI: drop_height in m."""
        return {k: _condition_si(k, v) for k, v in self.conditions.items()}

    @property
    def key(self) -> tuple:
        """What makes a measurement unique in a dataset: study, observable, conditions."""
        return self.study, self.observable, tuple(sorted(self.conditions.items()))


@dataclass(frozen=True)
class MeasuredData:
    """A validated measured-data file. ``heap_particles``: how many grains a measured heap holds
    (None: not stated, a laboratory heap taken as far larger than its grains; the diagnosis's
    finite-size series extrapolates to it, `post.finite_size`)."""

    path: Path
    dataset: str
    source: str
    measurements: tuple[Measurement, ...]
    heap_particles: int | None = None

    def of_study(self, study: str) -> tuple[Measurement, ...]:
        return tuple(m for m in self.measurements if m.study == study)


@dataclass(frozen=True)
class Truth:
    """A validated truth file: the planted extension (None for none), its value, seed, conditions."""

    path: Path
    dataset: str
    extension: str | None
    value: float | None
    seed: int
    conditions: dict[str, tuple]
    observables: tuple[str, ...] = DEFAULT_TRUTH_OBSERVABLES
    particles: int | None = None

    @property
    def candidate(self) -> Candidate | None:
        return None if self.extension is None else CANDIDATES[self.extension]


def _condition_si(name: str, value):
    unit = CONDITIONS[name].unit
    return value * UNITS["length"][unit] if unit in UNITS["length"] else value


# --------------------------------------------------------------------------- schema errors


def _schema(name: str) -> dict:
    text = resources.files("post.schemas").joinpath(f"{name}.schema.yaml").read_text()
    return yaml.safe_load(text)


def _label(item: Any) -> str:
    """``study/observable`` of a measurement as written ('?' for what is missing)."""
    if not isinstance(item, dict):
        return "?"
    return f"{item.get('study', '?')}/{item.get('observable', '?')}"


def _where(data: Any, path: list) -> tuple[str, str]:
    """(``measurement i (study/observable): `` or '', field path below it) for a schema path."""
    if len(path) >= 2 and path[0] == "measurements" and isinstance(path[1], int):
        item = data["measurements"][path[1]]
        return f"measurement {path[1]} ({_label(item)}): ", ".".join(map(str, path[2:])) or "(measurement)"
    return "", ".".join(map(str, path)) or "(top level)"


def _looks_numeric(text: str) -> bool:
    s = text.strip()
    return bool(_FLOAT_RE.match(s)) or s.lstrip("-+").isdigit()


def _quoted(text: str, expected) -> str:
    message = f"{text!r} is a string, expected {expected}"
    return message + " (a quoted number: remove the quotes)" if _looks_numeric(text) else message


def _schema_message(error: jsonschema.ValidationError, data: Any) -> str:
    path = list(error.absolute_path)
    if error.validator == "additionalProperties":
        extra = sorted(set(error.instance) - set(error.schema.get("properties", {})))
        path += extra[:1]
        message = "unknown field (a typo?); allowed: " + ", ".join(sorted(error.schema["properties"]))
    elif error.validator == "required":
        missing = [f for f in error.validator_value if f not in error.instance]
        path += missing[:1]
        message = "required field is missing"
    elif error.validator == "type" and isinstance(error.instance, str):
        message = _quoted(error.instance, error.validator_value)
    elif error.validator == "type" and path[-1:] == ["unit"]:
        message = f"{error.instance!r} is not a string: write the unit in quotes, e.g. unit: \"1\""
    elif error.validator in ("exclusiveMinimum", "minimum"):
        bound = "greater than" if error.validator == "exclusiveMinimum" else "at least"
        message = f"{error.instance!r} must be {bound} {error.validator_value}"
    elif error.validator == "minItems":
        message = f"needs at least {error.validator_value} values, got {len(error.instance)}"
    else:
        message = error.message
    where, field = _where(data, path)
    return f"{where}field {field!r}: {message}"


def _validate_schema(path: Path, data: Any, schema: str) -> None:
    validator = jsonschema.Draft202012Validator(_schema(schema))
    errors = sorted(validator.iter_errors(data), key=lambda e: list(map(str, e.absolute_path)))
    if errors:
        raise MeasuredDataError("\n".join(f"{path}: {_schema_message(e, data)}" for e in errors))


def _read(path: Path) -> Any:
    try:
        return load_yaml(path)
    except TableError as err:
        raise MeasuredDataError(str(err)) from None


# --------------------------------------------------------------------------- measurement checks


def _quantity(x: float, unit: str | None) -> str:
    """``x`` with its unit for a message ("1.5", "340 mm"): a dimensionless "1" is not written."""
    return f"{x:g}" if unit in (None, "1") else f"{x:g} {unit}"


def _scaled(interval: Interval, factor: float) -> Interval:
    """``interval`` (base unit) in a unit ``factor`` times the base unit."""
    return Interval(interval.lo / factor, interval.hi / factor, interval.lo_open, interval.hi_open)


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def condition_problem(name: str, value: Any, materials: tuple[str, ...]) -> str | None:
    """Why ``value`` is not a valid value of condition ``name`` (None when it is)."""
    spec = CONDITIONS[name]
    if spec.unit is None:
        if not isinstance(value, str):
            return f"{value!r} is not a material name"
        if value not in materials:
            return f"unknown material {value!r} (known: {', '.join(materials)}; decks/materials.yaml)"
        return None
    if isinstance(value, str):
        return _quoted(value, "a number")
    if not _is_number(value) or not math.isfinite(value):
        return f"{value!r} is not a finite number"
    if value not in spec.range:
        return f"{_quantity(value, spec.unit)} is outside {spec.range} ({spec.meaning})"
    return None


def _conditions_problems(study: str, conditions: dict, materials: tuple[str, ...]) -> list[tuple[str, str]]:
    known = STUDIES[study]["conditions"]
    problems = [(f"conditions.{name}", f"unknown condition for study {study} (known: {', '.join(known)})")
                for name in conditions if name not in known]
    problems += [(f"conditions.{name}", "required condition is missing") for name in known if name not in conditions]
    for name in (n for n in known if n in conditions):
        problem = condition_problem(name, conditions[name], materials)
        if problem:
            problems.append((f"conditions.{name}", problem))
    fraction = conditions.get("rubber_fraction")
    if study == "segregation" and _is_number(fraction) and fraction in UNIT_INTERVAL and fraction not in MIXTURE:
        problems.append(("conditions.rubber_fraction",
                         f"{fraction:g} is one material: a segregation measurement needs a mixture, {MIXTURE}"))
    return problems


def _rounding(value: float) -> float:
    """Half a unit of the last digit of ``value`` as written (170.0 -> 0.05, 31 -> 0.5).

    The shortest repr of a float is the literal it was read from (for up to 15 digits).
    """
    exponent = Decimal(repr(value)).as_tuple().exponent
    return 0.5 * 10.0 ** exponent


def _range_problem(obs: Observable, unit: str, value: float, conditions: dict) -> str | None:
    """Why ``value`` (in ``unit``) is outside ``obs``'s physical range (None when inside)."""
    if not math.isfinite(value):
        return f"{value!r} is not a finite number"
    factor = UNITS[obs.kind][unit]
    if value * factor not in obs.range:
        return (f"{_quantity(value, unit)} is outside the physical range {_scaled(obs.range, factor)} "
                f"{'' if unit == '1' else unit + ' '}of {obs.name}, {_article(obs.kind)}")
    drop = conditions.get("drop_height")
    if obs.name == "rebound_height" and _is_number(drop) and 0 < _condition_si("drop_height", drop) < value * factor:
        return f"{_quantity(value, unit)} exceeds the drop height {drop:g} mm (a bead cannot rebound above its release)"
    return None


def _value_problems(obs: Observable, item: dict) -> list[tuple[str, str]]:
    """Range, replicates and value-versus-mean problems of a measurement whose unit fits."""
    unit, conditions, unc = item["unit"], item["conditions"], item["uncertainty"]
    problems = []
    if "value" in item:
        problem = _range_problem(obs, unit, item["value"], conditions)
        if problem:
            problems.append(("value", problem))
    if isinstance(unc, list):
        for j, r in enumerate(unc):
            problem = _range_problem(obs, unit, r, conditions)
            if problem:
                problems.append((f"uncertainty.{j}", problem))
        if len(set(unc)) == 1:
            problems.append(("uncertainty", f"the replicates are all {unc[0]:g}: their standard deviation is 0; "
                                            "state a positive standard uncertainty instead"))
        mean = statistics.fmean(unc)
        if "value" in item and abs(item["value"] - mean) > _rounding(item["value"]) + 1e-12 * abs(mean):
            problems.append(("value", f"{item['value']:g} is not the mean {mean:.6g} of the replicates "
                                      f"(within its rounding {_rounding(item['value']):g}); omit it or correct it"))
    elif not math.isfinite(unc):
        problems.append(("uncertainty", f"{unc!r} is not a finite number"))
    return problems


def measurement_problems(item: dict, materials: tuple[str, ...]) -> list[tuple[str, str]]:
    """(field, problem) pairs of one schema-valid measurement, in the catalogue's terms."""
    study, name = item["study"], item["observable"]
    if study not in STUDIES:
        return [("study", f"unknown study {study!r} (known: {', '.join(STUDIES)})")]
    problems = _conditions_problems(study, item["conditions"], materials)
    obs = OBSERVABLES.get((study, name))
    if obs is None:
        known = ", ".join(STUDIES[study]["observables"])
        return [("observable", f"unknown observable {name!r} of study {study} (known: {known})")] + problems
    if item["unit"] not in UNITS[obs.kind]:
        allowed = ", ".join(UNITS[obs.kind])
        return problems + [("unit", f"{item['unit']!r} does not fit {name}, {_article(obs.kind)} (allowed: {allowed})")]
    return problems + _value_problems(obs, item)


def _article(kind: str) -> str:
    return ("an " if kind[0] in "aeiou" else "a ") + kind


def _measurement(index: int, item: dict) -> Measurement:
    """The loaded form of a valid measurement (value and uncertainty from replicates if given)."""
    unc = item["uncertainty"]
    replicates = tuple(float(r) for r in unc) if isinstance(unc, list) else None
    if replicates is None:
        value, sd = float(item["value"]), float(unc)
    else:
        value = float(item.get("value", statistics.fmean(replicates)))
        sd = statistics.stdev(replicates) / math.sqrt(len(replicates))
    return Measurement(index, item["study"], item["observable"], dict(item["conditions"]), value, sd,
                       replicates, item["unit"], item.get("basis"))


def dataset_problems(measurements: list[Measurement]) -> list[tuple[Measurement, str, str]]:
    """(measurement, field, problem): duplicates, and Cs listed with both of its fractions."""
    problems, first = [], {}
    for m in measurements:
        if m.key in first:
            problems.append((m, "conditions", f"duplicated measurement: measurement {first[m.key].index} has the "
                                              f"same study, observable and conditions {m.conditions}"))
        else:
            first[m.key] = m
    for m in (m for m in measurements if m.observable == "Cs"):
        conds = tuple(sorted(m.conditions.items()))
        inputs = [first.get((m.study, name, conds)) for name in CS_INPUTS]
        if all(inputs):
            where = f"measurements {inputs[0].index} and {inputs[1].index}"
            problems.append((m, "observable", f"Cs is Eq. (5) of {CS_INPUTS[0]} and {CS_INPUTS[1]}, listed at the "
                                              f"same conditions ({where}): list either, or a chi-square counts the "
                                              "same data twice"))
    return problems


def load_measured(path: str | Path, root: str | Path = ".") -> MeasuredData:
    """Load and validate a measured-data file; raise `MeasuredDataError` listing every problem.

    ``root`` is the project root whose ``decks/materials.yaml`` names the materials.
    """
    path = Path(path)
    data = _read(path)
    _validate_schema(path, data, "measured_data")
    materials = particle_materials(root)
    lines, loaded = [], []
    for i, item in enumerate(data["measurements"]):
        problems = measurement_problems(item, materials)
        lines += [f"{path}: measurement {i} ({_label(item)}): field {f!r}: {p}" for f, p in problems]
        if not problems:
            loaded.append(_measurement(i, item))
    lines += [f"{path}: measurement {m.index} ({m.study}/{m.observable}): field {f!r}: {p}"
              for m, f, p in dataset_problems(loaded)]
    if lines:
        raise MeasuredDataError("\n".join(lines))
    return MeasuredData(path, data["dataset"], data["source"], tuple(loaded), data.get("heap_particles"))


# --------------------------------------------------------------------------- truth files


def truth_problems(data: dict, materials: tuple[str, ...]) -> list[tuple[str, str]]:
    """(field, problem) pairs of a schema-valid truth file."""
    problems = []
    extension, value = data["extension"], data["value"]
    if extension == NO_EXTENSION:
        if value is not None:
            problems.append(("value", f"{value!r} given for extension none: must be null"))
    elif extension not in CANDIDATES:
        problems.append(("extension", f"unknown extension {extension!r} "
                                      f"(known: {', '.join(CANDIDATES)}, {NO_EXTENSION})"))
    elif value is None:
        problems.append(("value", f"extension {extension} needs its parameter ({CANDIDATES[extension].parameter})"))
    else:
        cand = CANDIDATES[extension]
        if not math.isfinite(value) or value not in cand.range:
            problems.append(("value", f"{_quantity(value, cand.unit)} is outside {cand.range} for {extension} "
                                      f"({cand.parameter})"))
    if type(data["seed"]) is not int:
        problems.append(("seed", f"{data['seed']!r} is not an integer"))
    known = {o.name for o in OBSERVABLES.values()}
    observables = data.get("observables", [])
    for j, name in enumerate(observables):
        if name not in known:
            problems.append((f"observables.{j}", f"unknown observable {name!r} (known: {', '.join(sorted(known))})"))
    if "Cs" in observables and all(name in observables for name in CS_INPUTS):
        problems.append(("observables", "Cs together with both sand fractions counts the same data twice (Eq. 5)"))
    for name, values in data.get("conditions", {}).items():
        if name not in CONDITIONS:
            problems.append((f"conditions.{name}", f"unknown condition (known: {', '.join(CONDITIONS)})"))
            continue
        for j, v in enumerate(values):
            problem = condition_problem(name, v, materials)
            if problem:
                problems.append((f"conditions.{name}.{j}", problem))
    return problems


def load_truth(path: str | Path, root: str | Path = ".") -> Truth:
    """Load and validate a truth file; raise `MeasuredDataError` naming the file and the field."""
    path = Path(path)
    data = _read(path)
    _validate_schema(path, data, "truth")
    materials = particle_materials(root)
    problems = truth_problems(data, materials)
    if problems:
        raise MeasuredDataError("\n".join(f"{path}: field {f!r}: {p}" for f, p in problems))
    conditions = {**DEFAULT_TRUTH_CONDITIONS, "material": materials}
    conditions.update({k: tuple(v) for k, v in data.get("conditions", {}).items()})
    extension = None if data["extension"] == NO_EXTENSION else data["extension"]
    value = None if data["value"] is None else float(data["value"])
    observables = tuple(data.get("observables", DEFAULT_TRUTH_OBSERVABLES))
    return Truth(path, data["dataset"], extension, value, data["seed"], conditions, observables,
                 data.get("particles"))


# --------------------------------------------------------------------------- command line


def _format_conditions(m: Measurement) -> str:
    return " ".join(f"{k}={v:g}{' ' + CONDITIONS[k].unit if CONDITIONS[k].unit == 'mm' else ''}"
                    if _is_number(v) else f"{k}={v}" for k, v in m.conditions.items())


def measured_table(data: MeasuredData) -> str:
    """The measurements as an aligned text table (value +- standard uncertainty, declared and base unit)."""
    rows = [("#", "study", "observable", "conditions", "value", "uncertainty", "unit", "n", "value_si")]
    for m in data.measurements:
        n = str(len(m.replicates)) if m.replicates else "-"
        rows.append((str(m.index), m.study, m.observable, _format_conditions(m), f"{m.value:g}",
                     f"{m.uncertainty:.5g}", m.unit, n, f"{m.value_si:.6g} {m.si_unit}"))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows]
    return "\n".join([f"{data.path}: dataset {data.dataset!r} ({data.source}), "
                      f"{len(data.measurements)} measurements"] + lines)


def truth_table(truth: Truth) -> str:
    head = f"{truth.path}: dataset {truth.dataset!r}, extension {truth.extension or NO_EXTENSION}"
    if truth.candidate:
        head += f" = {truth.value:g} {truth.candidate.unit} ({truth.candidate.parameter})"
    lines = [head + f", seed {truth.seed}"]
    lines += [f"  {k}: {', '.join(f'{v:g}' if _is_number(v) else str(v) for v in vs)}"
              for k, vs in truth.conditions.items()]
    return "\n".join(lines)


def _is_truth_file(path: Path) -> bool:
    """A truth file has an ``extension`` and no ``measurements`` (read errors surface in the loader)."""
    try:
        data = load_yaml(path)
    except TableError:
        return False
    return isinstance(data, dict) and "extension" in data and "measurements" not in data


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m post.measured",
                                     description="Validate a measured-data or truth file and print it.")
    parser.add_argument("file")
    parser.add_argument("--root", default=".", help="project root (for decks/materials.yaml)")
    args = parser.parse_args(argv)
    path = Path(args.file)
    try:
        if _is_truth_file(path):
            print(truth_table(load_truth(path, args.root)))
        else:
            print(measured_table(load_measured(path, args.root)))
    except MeasuredDataError as err:
        lines = str(err).splitlines()
        more = f" (+{len(lines) - 1} more: {'; '.join(lines[1:])})" if len(lines) > 1 else ""
        return cli.refuse(lines[0] + more)
    return 0


if __name__ == "__main__":
    sys.exit(main())
