# Shared by every study: the scale, the validated tables, output locations.
import os
import sys

from post.config import TableError, load_tables
from post.tables import schema as load_table_schema
from post.equivalence_study import bisect_variants, pair_rule_variants, powered_variant, sweep_variants

# An unknown --config key (a typo: scael=smoke) would be ignored and plan the default run: refused.
_ALLOWED = load_table_schema("workflow_config")["properties"]
_UNKNOWN = sorted(set(config) - set(_ALLOWED))
if _UNKNOWN:
    sys.exit(f"Error in --config: unknown key(s) {', '.join(_UNKNOWN)}; allowed: "
             + "; ".join(f"{k} ({v['description']})" for k, v in _ALLOWED.items()))

SCALE = config.get("scale", "default")
try:
    # Validated at parse time: a bad table stops even `snakemake -n`, before any job runs.
    TABLES = load_tables(workflow.basedir, SCALE)
except TableError as err:
    sys.exit(f"Error in the case tables:\n{err}")

OUT = "results" if SCALE == "default" else f"results/{SCALE}"
# Jobs read the same tables as the parse step, wherever snakemake is started from.
BASEDIR = workflow.basedir
PYTHON = sys.executable
CAPTIONS = f"{BASEDIR}/rules/captions"
# a study step's first arguments, joined into a shell string at parse time ("..." + STUDY_ARGS + "..."),
# so the rule's code (what Snakemake's code trigger hashes) is the text it was before: {BASEDIR} and
# {SCALE} are filled by Snakemake when the job runs. It reads the tables the parse step validated.
STUDY_ARGS = "--root {BASEDIR} --scale {SCALE}"


def study_params(*keys):
    """The slice of the tables a job depends on: editing anything else does not rerun it."""
    node = TABLES
    for key in keys:
        node = node[key]
    return node


def caption_of(figure):
    """The caption a rule writes beside ``figure``: its template in rules/captions/ with this run's
    headline numbers (post/captions.py)."""
    return os.path.splitext(figure)[0] + ".caption.rst"


def captioned(figure, category, **kwargs):
    """``figure`` in the report with the caption its rule writes (``caption_of``). A caption path
    cannot hold wildcards: per-case figures keep a fixed caption."""
    return report(figure, caption=os.path.abspath(caption_of(figure)), category=category, **kwargs)


def caption_command(template, out, **tables):
    """The shell command that renders rules/captions/``template`` into ``out`` with ``tables`` (name ->
    CSV, JSON or YAML path, or a rule placeholder such as "{output.table}"; post/captions.py)."""
    table_args = "".join(f" --table {name}={path}" for name, path in tables.items())
    return f"{PYTHON} -m post.captions caption --template {CAPTIONS}/{template}{table_args} --out {out}"


def then_captions(*commands):
    """Shell text to append to a rule's main command: its captions, their messages in the job's log."""
    return " && ( " + " && ".join(commands) + " ) >> {log} 2>&1"


def then_caption(template, out="{output.caption}", **tables):
    """``then_captions`` of a rule's one caption: rules/captions/``template`` rendered into ``out``
    (by default the rule's ``caption`` output) with ``tables`` (``caption_command``)."""
    return then_captions(caption_command(template, out, **tables))


def mpi_resources(ranks):
    """A job that runs one heap on ``ranks`` > 1 MPI ranks is an MPI job on SLURM: ``ranks`` tasks of
    one CPU on one node, started by ``srun`` inside the job (post/liggghts.py, mpi_launcher). A local run
    ignores these resources; a 1-rank job has none."""
    return {"mpi": "srun", "tasks": ranks, "cpus_per_task": 1, "nodes": 1} if ranks > 1 else {}


def by_id(items, item_id):
    """The item of a case list with this id."""
    return next(item for item in items if item["id"] == item_id)
