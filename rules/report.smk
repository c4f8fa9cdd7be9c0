# The report's pages beyond the figures: each study's summary tables as HTML (which tables, and what
# each holds: rules/captions/tables.yaml). Figures are captioned by their own rules (caption_of).
import yaml

with open(f"{BASEDIR}/rules/captions/tables.yaml") as _tables:
    REPORT_TABLES = yaml.safe_load(_tables)


def report_tables(study, names=None):
    """The HTML pages of a study's summary tables (all of them, or ``names``)."""
    return [f"{OUT}/{study}/{name}.html" for name in (names or REPORT_TABLES[study])]


rule report_table:
    """A summary table as a page of the report."""
    output:
        report(f"{OUT}/{{study}}/{{table}}.html", caption="captions/summary_table.rst",
               category=lambda w: w.study.capitalize(), subcategory="Summary tables"),
    input:
        f"{OUT}/{{study}}/{{table}}.csv",
    wildcard_constraints:
        study="|".join(REPORT_TABLES),
        table="[A-Za-z0-9_]+",
    params:
        description=lambda w: REPORT_TABLES[w.study][w.table],
    shell:
        "{PYTHON} -m post.captions table --csv {input} --out {output}"
        " --title '{wildcards.study}: {wildcards.table}.csv' --description {params.description:q}"
