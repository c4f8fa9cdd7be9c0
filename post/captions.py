"""Report text from a run's own results: figure captions with the run's headline numbers, and the
studies' summary tables as pages of the report.

A caption template (``rules/captions/*.rst``) is reStructuredText with Jinja2 over ``tables``: each
``--table NAME=PATH`` is a list of row dicts (CSV) or the parsed object (JSON). Undefined names fail
the rendering (a renamed column stops the rule instead of printing a blank), and the filters
``num`` and ``pm`` print an empty or NaN value as "n/a", so a heap without a slope shows as such.

    python -m post.captions caption --template rules/captions/repose_angles.rst \
        --table summary=results/repose/summary.csv --out results/repose/angles.caption.rst
    python -m post.captions table --csv results/repose/summary.csv --out results/repose/summary.html \
        --title "Repose: summary.csv" --description "..."
"""
from __future__ import annotations

import argparse
import html
import json
import math
import sys
from pathlib import Path

import jinja2
import pandas as pd

from post import cli

MISSING = "n/a"


def _number(value) -> float | None:
    """``value`` as a float, or None for an empty, NaN or non-numeric cell."""
    if value is None or (isinstance(value, str) and not value.strip()):
        return None
    try:
        number = float(value)
    except (TypeError, ValueError):
        return None
    return None if math.isnan(number) else number


def num(value, digits: int = 2) -> str:
    """A number with ``digits`` decimals (``digits`` < 0: that many significant figures), or "n/a"."""
    number = _number(value)
    if number is None:
        return MISSING
    if digits < 0:
        return f"{number:.{-digits}g}"
    return f"{number:.{digits}f}"


def pm(mean, half_width, digits: int = 2) -> str:
    """"mean ± half-width" (e.g. a mean with its 95 % interval's half-width), or "n/a"."""
    if _number(mean) is None:
        return MISSING
    if _number(half_width) is None:
        return num(mean, digits)
    return f"{num(mean, digits)} ± {num(half_width, digits)}"


def mean_of(rows: list[dict], column: str) -> float:
    """The mean of ``column`` over ``rows``, skipping empty and NaN cells (NaN if none is left)."""
    values = [v for v in (_number(row[column]) for row in rows) if v is not None]
    return sum(values) / len(values) if values else math.nan


def max_abs_difference(rows: list[dict], a: str, b: str) -> float:
    """The largest |row[a] - row[b]| over ``rows`` with both present (NaN if none)."""
    values = [abs(x - y) for x, y in ((_number(r[a]), _number(r[b])) for r in rows) if x is not None and y is not None]
    return max(values) if values else math.nan


def present(value) -> bool:
    """Jinja test: a cell that holds a value (not empty, not NaN)."""
    if isinstance(value, str):
        return bool(value.strip())
    return value is not None and not (isinstance(value, float) and math.isnan(value))


def load_table(path: Path):
    """A CSV as a list of row dicts (numbers parsed, missing cells NaN), a JSON or YAML file as its object."""
    path = Path(path)
    if path.suffix == ".json":
        return json.loads(path.read_text())
    if path.suffix in (".yaml", ".yml"):
        import yaml

        return yaml.safe_load(path.read_text())
    if not path.read_text().strip():
        return []   # a table with no rows at this scale (e.g. a check the scale leaves out)
    return pd.read_csv(path).to_dict("records")


def render_caption(template: str, tables: dict) -> str:
    """The caption ``template`` (Jinja2 over ``tables``) rendered; raises on an undefined name."""
    env = jinja2.Environment(undefined=jinja2.StrictUndefined, trim_blocks=True, lstrip_blocks=True,
                             keep_trailing_newline=True)
    env.filters["num"] = num
    env.filters["pm"] = pm
    env.filters["mean_of"] = mean_of
    env.filters["max_abs_difference"] = max_abs_difference
    env.tests["present"] = present
    text = env.from_string(template).render(tables=tables)
    # Snakemake renders the caption through Jinja once more: nothing of ours may look like a tag
    if "{{" in text or "{%" in text:
        raise ValueError("a rendered caption must not contain Jinja delimiters")
    return text


def _cell(value) -> str:
    number = _number(value)
    if number is None:
        return html.escape(str(value)) if str(value).strip() else MISSING
    if isinstance(value, str) and not any(c in value for c in ".eE") and value.strip().lstrip("-").isdigit():
        return value.strip()
    return f"{number:.4g}"


def html_table(frame: pd.DataFrame, title: str, description: str = "") -> str:
    """A self-contained HTML page of ``frame``: numbers to 4 significant figures, missing as "n/a"."""
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in frame.columns)
    body = "\n".join("<tr>" + "".join(f"<td>{_cell(v)}</td>" for v in row) + "</tr>"
                     for row in frame.astype(object).where(frame.notna(), "").itertuples(index=False))
    return f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{html.escape(title)}</title>
<style>
body {{ font-family: sans-serif; font-size: 13px; margin: 1em; }}
table {{ border-collapse: collapse; }}
th, td {{ border: 1px solid #ccc; padding: 2px 6px; text-align: right; white-space: nowrap; }}
th {{ background: #eee; position: sticky; top: 0; }}
td:first-child, th:first-child {{ text-align: left; }}
</style></head><body>
<h3>{html.escape(title)}</h3>
<p>{html.escape(description)}</p>
<p>{f"{len(frame)} rows, {len(frame.columns)} columns." if len(frame) else "no rows: this scale runs none of this table."}</p>
<table>
<tr>{head}</tr>
{body}
</table></body></html>
"""


def _parse_tables(items: list[str]) -> dict:
    """``NAME=PATH`` items as tables, each name once."""
    tables: dict = {}
    for item in items:
        name, sep, path = item.partition("=")
        if not sep or not name or not path:
            raise SystemExit(f"--table wants NAME=PATH, got {item!r}")
        if name in tables:
            raise SystemExit(f"--table {name} is given twice")
        tables[name] = load_table(Path(path))
    return tables


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m post.captions", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    cap = sub.add_parser("caption", help="render a caption template with this run's tables")
    cap.add_argument("--template", type=Path, required=True)
    cap.add_argument("--table", action="append", default=[], metavar="NAME=PATH")
    cap.add_argument("--out", type=Path, required=True)
    tab = sub.add_parser("table", help="a CSV as an HTML page of the report")
    tab.add_argument("--csv", type=Path, required=True)
    tab.add_argument("--out", type=Path, required=True)
    tab.add_argument("--title", required=True)
    tab.add_argument("--description", default="")
    args = parser.parse_args(argv)
    if args.command == "caption":
        try:
            text = render_caption(args.template.read_text(), _parse_tables(args.table))
        except (jinja2.TemplateError, ValueError, KeyError) as err:
            return cli.refuse(f"{args.template}: {err}")
        args.out.write_text(text)
    else:
        # a table with no rows at this scale (a check the scale leaves out) is a page saying so
        frame = (pd.read_csv(args.csv, dtype=str, keep_default_na=False) if args.csv.read_text().strip()
                 else pd.DataFrame())
        args.out.write_text(html_table(frame, args.title, args.description))
    return 0


if __name__ == "__main__":
    sys.exit(main())
