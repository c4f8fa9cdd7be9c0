"""What to measure next: the proposed conditions of a diagnosis (drops at further release heights,
heaps of further compositions where the scale allows) and the one that would best separate the two
leading candidates (`post.diagnosis.next_measurement`), or the leading one from the baseline when
it is not testable with the data at hand."""

from __future__ import annotations

import numpy as np

from post import diagnosis
from post.diagnosis_runs import RunFailure, Setting, observables_of

__all__ = ["PROPOSED_OBSERVABLES", "proposal_failures", "proposal_items", "proposal_verdict",
           "choose_next_measurement", "compared_candidates"]


def proposal_failures(design: diagnosis.Design, point_samples: list[dict], proposals: list[Setting]) -> dict:
    """The proposed conditions whose runs failed somewhere in a candidate's design: per setting, the
    design values where runs failed (``values``), how many of how many runs (``runs_failed``,
    ``runs``) and the first failure's ``reason``. Such a proposal has no surrogate over the range,
    so it is dropped from the ranking for that candidate (the diagnosis itself goes on)."""
    out = {}
    for s in proposals:
        per_point = [[r for r in ps[s] if isinstance(r, RunFailure)] for ps in point_samples]
        bad = [(float(x), f) for x, f in zip(design.points, per_point) if f]
        if bad:
            out[s] = {"values": [x for x, _ in bad], "runs_failed": sum(len(f) for _, f in bad),
                      "runs": sum(len(ps[s]) for ps in point_samples), "reason": bad[0][1][0].reason}
    return out


def _proposal_settings(tables: dict, table: dict, measured_settings: set[Setting]) -> list[Setting]:
    mats = [m for m, v in tables["materials"]["materials"].items() if "density" in v]
    heaps = tables["scale"]["diagnosis"]["heap_proposals"]
    out = [Setting("drop", material=m, drop_height_mm=float(h)) for m in sorted(mats)
           for h in table["proposals"]["drop_height"]]
    if heaps:
        out += [Setting("heap", rubber_fraction=float(f)) for f in table["proposals"]["rubber_fraction"]]
    return [s for s in out if s not in measured_settings]


#: What a proposed measurement would read: the laboratory's observables, as a dataset has them.
PROPOSED_OBSERVABLES = ("rebound_height", "angle_lab", "sand_fraction_inner", "sand_fraction_outer")


def proposal_items(tables: dict, table: dict, settings: list[Setting]) -> tuple[list[Setting], list[tuple]]:
    """The proposed settings (`_proposal_settings`) and their (setting, observable) items that have a
    stated measurement noise (decks/diagnosis.yaml), in order."""
    proposals = _proposal_settings(tables, table, set(settings))
    sand = tables["segregation"]["sand_material"]
    items = [(s, o) for s in proposals for o in observables_of(s, sand)
             if o in table["measurement_noise"] and o in PROPOSED_OBSERVABLES]
    return proposals, items


def proposal_verdict(separation: float, heaps_proposed: bool, min_noise_units: float) -> tuple[bool, str | None]:
    """Whether the best proposed measurement separates the two leading candidates by at least
    ``min_noise_units`` units of its noise (decks/diagnosis.yaml; a proposal below that would not
    decide between them), and why not."""
    if separation >= min_noise_units:
        return True, None
    why = f"no simulated proposal separates the leading candidates by {min_noise_units:g} unit(s) of noise"
    if not heaps_proposed:
        why += " (only drops are proposed at this scale: diagnosis.heap_proposals is off)"
    return False, why


def compared_candidates(decision) -> list[str]:
    """The candidates a proposed measurement is to separate: the two leading ones, or the leading
    one alone (against the baseline) when it is not testable; none when no candidate was ranked."""
    ranked = [v.name for v in decision.verdicts]
    return ranked[:1] if decision.reason == diagnosis.NOT_TESTABLE else ranked[:2]


def choose_next_measurement(decision, by_name: dict, per_candidate: dict, prop_items: list[tuple],
                            dropped: list[dict], noise_table: dict, heap_proposals: bool,
                            min_noise_units: float) -> dict | None:
    """The diagnosis's ``next_measurement`` entry. ``decision``: `post.diagnosis.name_cause`'s;
    ``by_name``: candidate -> its `assess_candidate` result; ``per_candidate``: candidate -> its
    ``design`` and, for the `compared_candidates`, ``proposal_surrogates`` (one per item of
    ``prop_items``, None where the design's runs failed); ``dropped``: the failed proposals; ``noise_table``: observable -> the instrument's
    standard uncertainty (base units). The compared pair is the two leading candidates (the leading
    one and the baseline when it is not testable); a proposal is recommended only if it separates
    them by ``min_noise_units``. None when no candidate was ranked."""
    next_m = None
    ranked = [v.name for v in decision.verdicts]
    if prop_items and ranked:
        # an untestable leading candidate: the measurement that would test it, against the baseline
        compared = compared_candidates(decision)
        # only the proposals every compared candidate could simulate over its whole design
        usable = [i for i in range(len(prop_items))
                  if all(per_candidate[n]["proposal_surrogates"][i] is not None for n in compared)]
        left_out = [d for d in dropped if d["candidate"] in compared]
        if not usable:
            next_m = {"between": compared + (["baseline"] if len(compared) < 2 else []), "resolves": False,
                      "reason": "every proposed condition failed to simulate in a compared candidate's design "
                                "(dropped)", "dropped": left_out}
        else:
            preds = {}
            for name in compared:
                sur = [per_candidate[name]["proposal_surrogates"][i] for i in usable]
                preds[name] = diagnosis.predictive(sur, by_name[name].fit)
            if len(preds) < 2:   # one candidate: separate it from the baseline (its surrogates there)
                sur = [per_candidate[ranked[0]]["proposal_surrogates"][i] for i in usable]
                at = [s.predict([per_candidate[ranked[0]]["design"].baseline]) for s in sur]
                preds["baseline"] = (np.array([m[0] for m, _ in at]), np.array([se[0] for _, se in at]))
            noise = [float(noise_table[prop_items[i][1]]) for i in usable]
            pair, props = diagnosis.next_measurement(preds, usable, noise)
            best = props[0]
            s, o = prop_items[best.condition]
            resolves, why = proposal_verdict(best.separation, heap_proposals, min_noise_units)
            next_m = {"between": list(pair), "setting": s.label, "observable": o,
                      "separation_in_noise": best.separation, "resolves": resolves, "reason": why,
                      "predictions": {pair[0]: best.mean_a, pair[1]: best.mean_b},
                      # every simulated proposal, best first: both predictions (base units) and the noise
                      "ranking": [{"setting": prop_items[p.condition][0].label,
                                   "observable": prop_items[p.condition][1],
                                   "separation_in_noise": p.separation, "means": [p.mean_a, p.mean_b],
                                   "sds": [p.sd_a, p.sd_b], "noise": p.noise} for p in props],
                      "dropped": left_out}
    elif not prop_items:
        next_m = {"reason": "no proposed condition is simulated at this scale (decks/diagnosis.yaml proposals)"}

    return next_m
