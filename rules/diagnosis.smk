# Measured-data diagnosis (decks/extensions.yaml, decks/diagnosis.yaml, post/diagnosis_study.py,
# post/diagnosis.py):
#   snakemake --cores 2 diagnose   --config measured=FILE [scale=S] [candidates=a,b or none]
#                                                                    -> results/[S/]diagnosis/<dataset>/
#   snakemake --cores 2 synthesize --config truth=FILE [scale=S]     -> results/[S/]synthetic/<dataset>.yaml
# A measured-data or truth file is validated here, at parse time: a bad file stops the workflow
# before any simulation, naming the file, the measurement and the field.

from post.measured import MeasuredDataError, load_measured, load_truth

DIAGNOSIS_RUNS = f"{OUT}/diagnosis/runs"   # shared by every dataset: runs are cached by deck content
DIAGNOSIS_SCALE = TABLES["scale"]["diagnosis"]
PARTICLE_MATERIALS = [m for m, v in TABLES["materials"]["materials"].items() if "density" in v]
# a subset of decks/extensions.yaml's candidates (default: all of them; "none": the baseline alone)
CANDIDATES = [c for c in str(config.get("candidates", "")).split(",") if c]
BASELINE_ALONE = CANDIDATES == ["none"]

try:
    MEASURED = load_measured(config.get("measured", "decks/measured/paper.yaml"), workflow.basedir)
    TRUTH = load_truth(config["truth"], workflow.basedir) if "truth" in config else None
except MeasuredDataError as err:
    sys.exit(f"Error in the measured data:\n{err}")


DIAGNOSIS_FIGURES = ["residuals", "candidates", "surrogates", "heldout", "proposals"]
DIAGNOSIS_CAPTIONS = then_captions(*(
    caption_command(f"diagnosis_{name}.rst", caption_of(f"{OUT}/diagnosis/{MEASURED.dataset}/{name}.png"),
                    diagnosis=f"{OUT}/diagnosis/{MEASURED.dataset}/diagnosis.json")
    for name in DIAGNOSIS_FIGURES))


def diagnosis_figure(name):
    """A diagnosis figure in the report, captioned by the caption the rule writes for MEASURED.dataset."""
    caption = os.path.abspath(caption_of(f"{OUT}/diagnosis/{MEASURED.dataset}/{name}.png"))
    return report(f"{OUT}/diagnosis/{{dataset}}/{name}.png", caption=caption, category="Diagnosis")


def diagnosis_outputs(dataset):
    return [f"{OUT}/diagnosis/{dataset}/{name}" for name in
            ("diagnosis.json", "report.md", *(f"{figure}.caption.rst" for figure in DIAGNOSIS_FIGURES))]


def paper_diagnosis_outputs():
    """The default target's diagnosis: the paper's data against every candidate, where the scale's
    diagnosis block says so (in_default_target; a smoke sand heap has no slope to diagnose).
    With --config measured=FILE the default target leaves the diagnosis to `diagnose`: the rule
    runs for one dataset per call."""
    if not DIAGNOSIS_SCALE["in_default_target"] or "measured" in config or CANDIDATES:
        return []
    return diagnosis_outputs(MEASURED.dataset)


rule diagnose:
    """The diagnosis of --config measured=FILE (default: the paper's data)."""
    input:
        diagnosis_outputs(MEASURED.dataset),


rule synthesize:
    """A synthetic measured-data file from --config truth=FILE."""
    input:
        f"{OUT}/synthetic/{TRUTH.dataset}.yaml" if TRUTH else [],


rule diagnosis:
    """Baseline residuals, every candidate's design, fit, evidence and held-out prediction, the named cause."""
    output:
        json=f"{OUT}/diagnosis/{{dataset}}/diagnosis.json",
        report=f"{OUT}/diagnosis/{{dataset}}/report.md",
        # a caption path holds no wildcard: the rule only ever runs for MEASURED.dataset
        residuals=diagnosis_figure("residuals"),
        candidates=diagnosis_figure("candidates"),
        surrogates=diagnosis_figure("surrogates"),
        heldout=diagnosis_figure("heldout"),
        proposals=diagnosis_figure("proposals"),
        captions=[f"{OUT}/diagnosis/{{dataset}}/{name}.caption.rst" for name in DIAGNOSIS_FIGURES],
    input:
        measured=str(MEASURED.path),
        restitution=restitution_for(PARTICLE_MATERIALS),
        templates=["templates/heap.in.j2", "templates/drop.in.j2", "templates/_contact.j2"],
        # the candidates and the diagnosis's thresholds: editing them reruns it (runs stay cached)
        diagnosis_tables=["decks/extensions.yaml", "decks/diagnosis.yaml"],
    params:
        # what the diagnosis depends on beyond its inputs: editing a table reruns it (runs stay cached)
        tables=lambda w: {k: TABLES[k] for k in ("materials", "repose", "restitution", "segregation")},
        scale=DIAGNOSIS_SCALE,
        ranks=DIAGNOSIS_SCALE["ranks"],
        candidates="--candidates" if BASELINE_ALONE else ("--candidates " + " ".join(CANDIDATES)) if CANDIDATES else "",
    threads: 2
    wildcard_constraints:
        dataset=MEASURED.dataset,
    log:
        f"{OUT}/logs/diagnosis/{{dataset}}.log",
    benchmark:
        f"{OUT}/benchmarks/diagnosis/{{dataset}}.tsv"
    shell:
        "{PYTHON} -m post.diagnosis_study diagnose --root {BASEDIR} --scale {SCALE} --measured {input.measured}"
        " --restitution {input.restitution} --runs {DIAGNOSIS_RUNS} --workers $(( {threads} / {params.ranks} > 0 ? {threads} / {params.ranks} : 1 ))"
        " {params.candidates} --out {OUT}/diagnosis/{wildcards.dataset} > {log} 2>&1"
        + DIAGNOSIS_CAPTIONS


# Defined only with a truth file: a synthetic dataset diagnosed later is then an input file like any
# measured data, not an output whose recipe disappeared.
if TRUTH:

  rule synthetic_dataset:
    """The baseline with the truth's planted extension, at its seed, with instrument noise."""
    output:
        f"{OUT}/synthetic/{TRUTH.dataset}.yaml",
    input:
        truth=str(TRUTH.path),
        restitution=restitution_for(PARTICLE_MATERIALS),
        templates=["templates/heap.in.j2", "templates/drop.in.j2", "templates/_contact.j2"],
    params:
        tables=lambda w: {k: TABLES[k] for k in ("materials", "repose", "restitution", "segregation")},
        scale=DIAGNOSIS_SCALE,
        ranks=DIAGNOSIS_SCALE["ranks"],
    threads: 2
    log:
        f"{OUT}/logs/synthetic/{TRUTH.dataset}.log",
    shell:
        "{PYTHON} -m post.diagnosis_study synthesize --root {BASEDIR} --scale {SCALE} --truth {input.truth}"
        " --restitution {input.restitution} --runs {DIAGNOSIS_RUNS} --workers $(( {threads} / {params.ranks} > 0 ? {threads} / {params.ranks} : 1 ))"
        " --out {output} > {log} 2>&1"
