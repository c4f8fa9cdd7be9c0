"""DIP on photographs as they come: uneven light, glints on sand, JPEG files.

Every background rule and every classification rule of :mod:`post.dip` is
measured on synthetic photographs with a per-pixel truth
(tests/synthetic_photo.py): the clean case, uneven light only, glints only and
both.  The defaults must be within 2 percentage points of the truth on all of
them; the paper's background rule (blue channel > 245) is shown to fail on
uneven light (the shaded sheet joins the heap) and to lower the sand fraction
on glints (they leave the heap) by the amount the glints predict.  That is
why the default is the hue rule.

The measured table (rule x photograph: error of the circle and ring sand
fractions, in percentage points, and of Cs) is printed by
``pytest -s tests/test_dip_photographs.py -k table`` or, with a full-size
5184 x 3456 JPEG row, by ``python -m tests.test_dip_photographs --full``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from functools import lru_cache

import cv2
import numpy as np
import pytest

from post import dip
from post.dip import DipError
from tests.synthetic_photo import SAND, synthetic_heap_photo

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TOL = 0.02  # 2 percentage points, as a fraction
GLINTS = 0.10  # saturated glints on one sand pixel in ten
FULL_SIZE = (5184, 3456)  # a 18-Mpixel camera frame, the photograph

#: Photographs of the measurement: keyword arguments of synthetic_heap_photo.
PHOTOS = {
    "clean": dict(seed=10),
    "uneven": dict(seed=11, lighting="uneven"),
    "glints": dict(seed=12, glints=GLINTS),
    "both": dict(seed=13, lighting="uneven", glints=GLINTS),
    "both-jpeg90": dict(seed=14, lighting="uneven", glints=GLINTS, jpeg_quality=90,
                        width=960, height=720),
}

#: Rules measured: (background rule, threshold, heap circle); the first is the
#: default.  "true" gives the true circle, to show what the paper's rule costs
#: when its detected circle is not the trouble.
RULES = (("hue", 0.35, "detected"), ("hue", "otsu", "detected"),
         ("paper", 0.35, "detected"), ("paper", "otsu", "detected"), ("paper", 0.35, "true"))


@lru_cache(maxsize=None)
def _photo(name: str):
    return synthetic_heap_photo(**PHOTOS[name])


def measure(photo, background: str | None = None, threshold=None, circle="detected") -> dict:
    """Errors of one rule on one photograph against its per-pixel truth.

    ``background`` / ``threshold`` None mean the :func:`post.dip.analyse_image`
    defaults; ``circle`` "detected" or "true" (the photograph's centre and
    radius given).  Returns a dict with the truth (``truth_inner``, ``truth_outer``,
    ``truth_Cs``, fractions), the errors ``d_inner``, ``d_outer``, ``d_Cs``
    (measured minus truth, fractions) and ``error`` (the DipError message, the
    errors then None).
    """
    ti, to = photo.truth_fractions()
    out = {"truth_inner": ti, "truth_outer": to, "truth_Cs": dip.segregation_coefficient(ti, to),
           "d_inner": None, "d_outer": None, "d_Cs": None, "error": None}
    kw = {}
    if background is not None:
        kw["background"] = background
    if threshold is not None:
        kw["threshold"] = threshold
    if circle == "true":
        kw.update(center=photo.center, radius=photo.radius)
    try:
        res = dip.analyse_image(photo.rgb, **kw)
    except DipError as exc:
        out["error"] = str(exc)
        return out
    out.update(d_inner=res.sand_fraction_inner - ti, d_outer=res.sand_fraction_outer - to,
               d_Cs=res.Cs - out["truth_Cs"])
    return out


def glint_prediction(photo, region: int) -> float:
    """Drop of the sand fraction of a region when saturated glints leave the heap.

    Counting on the truth: with S sand and N particle pixels in the region (1
    circle, 2 ring) and G of the sand pixels with a blue channel above 245
    (the glints, which the paper's rule takes for background), the measured
    fraction falls from S / N to (S - G) / (N - G).  Returns the drop, a
    fraction (positive).
    """
    zone = dip.region_map(photo.labels.shape, photo.center, photo.radius) == region
    part = zone & (photo.labels != 0)
    n, s = np.count_nonzero(part), np.count_nonzero(part & (photo.labels == SAND))
    g = np.count_nonzero(part & (photo.labels == SAND) & (photo.rgb[..., 2] > 245))
    return s / n - (s - g) / (n - g)


def rule_table(names=tuple(PHOTOS), extra=()) -> list[dict]:
    """Rows (photograph, rule, errors) for every rule on every named photograph.

    ``extra`` are further ``(name, SyntheticPhoto)`` pairs (the full-size one).
    """
    photos = [(n, _photo(n)) for n in names] + list(extra)
    rows = []
    for name, p in photos:
        for bg, th, circle in RULES:
            rows.append({"photo": name, "background": bg, "threshold": th, "circle": circle,
                         **measure(p, bg, th, circle)})
    return rows


def format_table(rows) -> str:
    """Plain-text table: errors in percentage points (measured - truth)."""
    lines = [f"{'photograph':<14} {'background':<10} {'threshold':<9} {'circle':<8} "
             f"{'truth W_I':>9} {'truth W_O':>9} {'dW_I':>6} {'dW_O':>6} {'dCs':>6}"]
    for r in rows:
        head = (f"{r['photo']:<14} {r['background']:<10} {str(r['threshold']):<9} "
                f"{r['circle']:<8} "
                f"{100 * r['truth_inner']:9.2f} {100 * r['truth_outer']:9.2f}")
        if r["error"] is not None:
            why = ("detected heap circle does not fit in the image"
                   if "does not fit" in r["error"] else r["error"][:60])
            lines.append(f"{head}  fails: {why}")
        else:
            lines.append(f"{head} {100 * r['d_inner']:+6.2f} {100 * r['d_outer']:+6.2f} "
                         f"{100 * r['d_Cs']:+6.2f}")
    return "\n".join(lines)


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "post.dip", *map(str, args)],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)


def write_jpeg(path, rgb, quality: int = 92) -> str:
    ok = cv2.imwrite(str(path), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR),
                     [cv2.IMWRITE_JPEG_QUALITY, quality])
    assert ok
    return str(path)


# ---------------------------------------------------------------- the defaults


@pytest.mark.parametrize("name", list(PHOTOS))
def test_defaults_within_2_points_of_the_truth(name):
    # DIP with glints and with uneven light: within 2 points of the truth with
    # the default rules (hue background, threshold 0.35)
    m = measure(_photo(name))
    assert m["error"] is None, m["error"]
    assert abs(m["d_inner"]) < TOL, m
    assert abs(m["d_outer"]) < TOL, m
    assert abs(m["d_Cs"]) < TOL, m  # Cs to 2 points of Eq. (5)'s percent


@pytest.mark.parametrize("name", list(PHOTOS))
def test_otsu_threshold_also_within_2_points(name):
    # the other classification rule is right too: 0.35 stays the default as the
    # paper's, and because it does not move with the mixture's composition
    m = measure(_photo(name), "hue", "otsu")
    assert m["error"] is None and abs(m["d_inner"]) < TOL and abs(m["d_outer"]) < TOL, m


def test_default_rules_are_the_hue_background_and_the_paper_threshold():
    res = dip.analyse_image(_photo("clean").rgb)
    assert res.background_method == "hue"
    assert res.threshold == dip.PAPER_THRESHOLD and res.threshold_method == "fixed"


# ------------------------------------------------- why the paper's rule is not


@pytest.mark.parametrize("name", ["uneven", "both"])
def test_paper_rule_fails_on_uneven_light(name):
    p = _photo(name)
    # the shaded sheet joins the heap: the detected heap circle leaves the image
    with pytest.raises(DipError, match="does not fit in the image"):
        dip.analyse_image(p.rgb, background="paper")
    # because most of the sheet is darker than the rule tolerates (blue <= 245)
    sheet = p.labels == 0
    taken_for_heap = ~dip.background_mask(p.rgb, "paper") & sheet
    assert np.count_nonzero(taken_for_heap) > 0.5 * np.count_nonzero(sheet)
    # the default rule finds the sheet, and nothing else
    hue = dip.background_mask(p.rgb)
    assert np.count_nonzero(hue & sheet) > 0.99 * np.count_nonzero(sheet)
    assert np.count_nonzero(hue & ~sheet) < 0.01 * np.count_nonzero(~sheet)


def test_paper_rule_lowers_the_sand_fraction_on_glints():
    p = _photo("glints")
    # the glints are there: about GLINTS of the sand pixels are saturated white
    sand = p.labels == SAND
    saturated = np.count_nonzero(sand & (p.rgb[..., 2] > 245)) / np.count_nonzero(sand)
    assert GLINTS <= saturated < GLINTS + 0.04
    paper, hue = measure(p, "paper", 0.35), measure(p, "hue", 0.35)
    # the paper's rule is more than 2 points low in the circle, and low in the ring
    assert paper["d_inner"] < -TOL, paper
    assert paper["d_outer"] < -0.015, paper
    # by the amount the glints predict (their pixels leave the heap) below the
    # hue rule, which without glints gives the same fractions (last assertion)
    for key, region in (("d_inner", 1), ("d_outer", 2)):
        drop = glint_prediction(p, region)
        assert drop > 0.02
        assert hue[key] - paper[key] == pytest.approx(drop, abs=0.003), (key, paper, hue, drop)
    clean = _photo("clean")
    for key in ("d_inner", "d_outer"):
        assert measure(clean, "paper", 0.35)[key] == pytest.approx(
            measure(clean, "hue", 0.35)[key], abs=1e-3)
    # the hue rule keeps the glints in the heap as sand
    hue = dip.analyse_image(p.rgb)
    assert np.all(hue.sand_map[p.glints & (p.rgb[..., 2] > 245)])


# --------------------------------------------------------- JPEG files, the CLI


def test_cli_defaults_on_a_jpeg_with_uneven_light_and_glints(tmp_path):
    p = synthetic_heap_photo(1296, 864, seed=21, lighting="uneven", glints=GLINTS)
    path = write_jpeg(tmp_path / "heap.jpg", p.rgb)
    back = dip.read_image(path)
    ti, to = p.truth_fractions()
    r = run_cli(path, "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["background_method"] == "hue" and d["threshold"] == 0.35
    assert abs(d["sand_fraction_inner"] - ti) < TOL and abs(d["sand_fraction_outer"] - to) < TOL, d
    # the paper's rule on the same file: the message, with the hint
    r = run_cli(path, "--background", "paper")
    assert r.returncode == 2
    assert "does not fit in the image" in r.stderr and "'hue' background rule" in r.stderr
    assert back.shape == p.rgb.shape


def test_cli_defaults_on_a_full_size_jpeg(tmp_path):
    # once at the camera's size: a 5184 x 3456 JPEG of a heap with uneven light
    # and glints, through `python -m post.dip PHOTO` with no option
    w, h = FULL_SIZE
    p = synthetic_heap_photo(w, h, seed=22, lighting="uneven", glints=GLINTS)
    path = write_jpeg(tmp_path / "IMG_full.jpg", p.rgb)
    ti, to = p.truth_fractions()
    r = run_cli(path, "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["image_size"] == [w, h]
    assert abs(d["sand_fraction_inner"] - ti) < TOL, (d, ti)
    assert abs(d["sand_fraction_outer"] - to) < TOL, (d, to)
    assert abs(d["Cs"] - dip.segregation_coefficient(ti, to)) < TOL
    assert np.hypot(d["center"][0] - p.center[0], d["center"][1] - p.center[1]) < 10
    assert d["radius"] == pytest.approx(p.radius, rel=0.01)


# ------------------------------------------------------------------ the table


def test_table_of_rules():
    rows = rule_table()
    print("\n" + format_table(rows))  # shown with pytest -s
    # the table is what the tests above assert, row by row
    default = [r for r in rows if (r["background"], r["threshold"], r["circle"]) == RULES[0]]
    assert all(r["error"] is None and abs(r["d_inner"]) < TOL and abs(r["d_outer"]) < TOL
               for r in default)
    paper_uneven = [r for r in rows if r["background"] == "paper" and r["circle"] == "detected"
                    and PHOTOS[r["photo"]].get("lighting") == "uneven"]
    assert paper_uneven and all("does not fit" in r["error"] for r in paper_uneven)


def main(argv=None) -> int:
    """Print the table; ``--full`` adds a 5184 x 3456 JPEG (quality 92) with both."""
    ap = argparse.ArgumentParser(prog="tests.test_dip_photographs", description=main.__doc__)
    ap.add_argument("--full", action="store_true")
    args = ap.parse_args(argv)
    extra = []
    if args.full:
        w, h = FULL_SIZE
        p = synthetic_heap_photo(w, h, seed=22, lighting="uneven", glints=GLINTS,
                                 jpeg_quality=92)
        extra.append(("both-full-jpeg", p))
    print(format_table(rule_table(extra=extra)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
