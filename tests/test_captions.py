"""Report text from a run's tables (post/captions.py): numbers, missing values, refusals."""

import math
import subprocess
import sys
from pathlib import Path

import jinja2
import pandas as pd
import pytest

from post import captions

ROOT = Path(__file__).resolve().parents[1]


def test_numbers_and_missing_values():
    assert captions.num(21.04190, 1) == "21.0"
    assert captions.num("0.1797", 3) == "0.180"
    assert captions.num(3e6, -3) == "3e+06"
    for missing in ("", "  ", None, math.nan, "text"):
        assert captions.num(missing) == "n/a"
    assert captions.pm(21.04, 2.281, 1) == "21.0 ± 2.3"
    assert captions.pm(math.nan, 2.0) == "n/a"
    assert captions.pm(0.5, math.nan, 2) == "0.50"   # a mean of one heap has no interval


def test_mean_and_largest_difference_skip_empty_cells():
    rows = [{"a": 1.0, "b": 1.5}, {"a": math.nan, "b": 9.0}, {"a": 4.0, "b": 1.0}]
    assert captions.mean_of(rows, "a") == pytest.approx(2.5)
    assert captions.max_abs_difference(rows, "a", "b") == pytest.approx(3.0)
    assert math.isnan(captions.mean_of([{"a": ""}], "a"))


def test_a_renamed_column_stops_the_caption():
    rows = [{"case": "sand", "angle_lab_deg": 30.0}]
    with pytest.raises(jinja2.UndefinedError):
        captions.render_caption("{{ tables.summary[0].angle_slicing_deg|num }}", {"summary": rows})


def test_a_caption_holds_no_jinja_for_the_second_rendering():
    # Snakemake renders every caption through Jinja again: a value that looks like a tag is refused
    with pytest.raises(ValueError, match="Jinja"):
        captions.render_caption("{{ tables.x[0].name }}", {"x": [{"name": "{{ oops }}"}]})


def test_templates_print_missing_values_as_na(tmp_path):
    # the templates are checked against tables with the real column names (an empty cell in every
    # numeric column: the "n/a" path), so a template naming a column that a study does not write fails
    summary = {"case": "sand", "rolling_friction": "sand=0.7", "n_seeds": 3, "n_no_slope": 3, "measured_deg": 31.1,
               "measured_operator": "lab", "calibration": "sand=unreachable",
               **{f"angle_{op}_{kind}": math.nan for op in ("slicing", "lab", "conefit", "slicing_c2max")
                  for kind in ("deg", "ci95")}}
    text = captions.render_caption((ROOT / "rules/captions/repose_angles.rst").read_text(), {"summary": [summary]})
    assert "slicing n/a" in text and "measured 31.1 (lab operator)" in text
    limits = {"setting": "rayleigh_fraction", "case": "mixture", "values": "0.2;0.25", "last_value_that_holds": math.nan,
              "last_value_that_holds_trend": 0.2, "trend_not_linear": math.nan}
    text = captions.render_caption((ROOT / "rules/captions/sweeps.rst").read_text(), {"limits": [limits]})
    assert "per-value tests\n  none" in text and "by the trend\n  0.2." in text


def test_table_page_and_empty_table(tmp_path):
    csv = tmp_path / "t.csv"
    pd.DataFrame({"case": ["a<b", "c"], "x": [0.123456789, None], "n": [3, 4]}).to_csv(csv, index=False)
    out = tmp_path / "t.html"
    assert captions.main(["table", "--csv", str(csv), "--out", str(out), "--title", "T", "--description", "d"]) == 0
    page = out.read_text()
    assert "a&lt;b" in page and "0.1235" in page and "n/a" in page and "<td>3</td>" in page
    assert page.count("<tr>") == 3
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    assert captions.main(["table", "--csv", str(empty), "--out", str(out), "--title", "T"]) == 0
    assert "no rows" in out.read_text()


def test_the_command_names_the_template_on_failure(tmp_path):
    template = tmp_path / "bad.rst"
    template.write_text("{{ tables.summary[0].missing }}")
    csv = tmp_path / "s.csv"
    csv.write_text("case\nsand\n")
    proc = subprocess.run([sys.executable, "-m", "post.captions", "caption", "--template", str(template),
                           "--table", f"summary={csv}", "--out", str(tmp_path / "c.rst")],
                          capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 2
    assert "bad.rst" in proc.stderr and "missing" in proc.stderr
    assert not (tmp_path / "c.rst").exists()


def test_a_table_name_given_twice_is_refused(tmp_path):
    csv = tmp_path / "s.csv"
    csv.write_text("case\nsand\n")
    with pytest.raises(SystemExit, match="summary is given twice"):
        captions._parse_tables([f"summary={csv}", f"summary={csv}"])
    assert captions._parse_tables([f"summary={csv}"]) == {"summary": [{"case": "sand"}]}
