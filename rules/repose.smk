# Repose study: funnel heaps and the angle of repose (decks/repose.yaml, templates/heap.in.j2,
# post/heap.py, post/repose.py, post/repose_study.py).

REPOSE = TABLES["repose"]
REPOSE_SCALE = TABLES["scale"]["repose"]
REPOSE_CASES = [c["id"] for c in REPOSE["cases"]]
REPOSE_SEEDS = list(range(REPOSE_SCALE["seeds"]))


def repose_outputs():
    return [f"{OUT}/repose/summary.csv", f"{OUT}/repose/angles.png"]


rule repose_heap:
    """One funnel heap (one case, one seed) and its angle of repose by both methods."""
    output:
        f"{OUT}/repose/heaps/{{case}}/seed{{seed}}.json",
    input:
        "templates/heap.in.j2",
        "templates/_contact.j2",
        restitution=f"{OUT}/restitution/calibration.csv",
    params:
        case=lambda w: next(c for c in REPOSE["cases"] if c["id"] == w.case),
        heap=REPOSE["heap"],
        funnel=REPOSE["funnel"],
        materials=study_params("materials"),
        scale=REPOSE_SCALE,
        workdir=lambda w: f"{OUT}/repose/runs/{w.case}/seed{w.seed}",
    threads: REPOSE_SCALE["ranks"]
    log:
        f"{OUT}/logs/repose/{{case}}/seed{{seed}}.log",
    benchmark:
        f"{OUT}/benchmarks/repose/{{case}}/seed{{seed}}.tsv"
    shell:
        "{PYTHON} -m post.repose_study heap --scale {SCALE} --case {wildcards.case} --seed {wildcards.seed}"
        " --restitution {input.restitution} --workdir {params.workdir} --out {output} > {log} 2>&1"


rule repose_summary:
    """Angle of repose per case: mean over seeds with a 95 % interval, both methods."""
    output:
        summary=f"{OUT}/repose/summary.csv",
        figure=report(f"{OUT}/repose/angles.png", caption="captions/repose_angles.rst", category="Repose"),
    input:
        expand(f"{OUT}/repose/heaps/{{case}}/seed{{seed}}.json", case=REPOSE_CASES, seed=REPOSE_SEEDS),
    log:
        f"{OUT}/logs/repose/summary.log",
    shell:
        "{PYTHON} -m post.repose_study summarize --scale {SCALE} --heaps {input}"
        " --out {output.summary} --figure {output.figure} > {log} 2>&1"
