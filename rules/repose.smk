# Repose study: funnel heaps and the angle of repose (decks/repose.yaml, templates/heap.in.j2,
# post/heap.py, post/repose.py, post/repose_study.py).

REPOSE = TABLES["repose"]
REPOSE_SCALE = TABLES["scale"]["repose"]
REPOSE_CASES = [c["id"] for c in REPOSE["cases"]]
REPOSE_SEEDS = list(range(REPOSE_SCALE["seeds"]))
CALIBRATED_CASES = REPOSE["calibration"]["cases"]
# the material each calibrated one-material case calibrates
CALIBRATED_MATERIAL = {c["id"]: next(iter(c["composition"])) for c in REPOSE["cases"] if c["id"] in CALIBRATED_CASES}
REPOSE_RUNS = f"{OUT}/repose/runs"


def repose_outputs():
    return [f"{OUT}/repose/summary.csv", f"{OUT}/repose/angles.png", f"{OUT}/repose/angle_vs_particles.csv"]


def calibrations_for(case_id):
    """Calibration results a case's heaps need: those of the materials it contains."""
    case = next(c for c in REPOSE["cases"] if c["id"] == case_id)
    return [f"{OUT}/repose/calibration/{cal}.json" for cal, m in CALIBRATED_MATERIAL.items() if m in case["composition"]]


rule repose_calibrate:
    """Rolling friction of a one-material case by root-finding over heaps (mean over seeds)."""
    output:
        f"{OUT}/repose/calibration/{{case}}.json",
    input:
        "templates/heap.in.j2",
        "templates/_contact.j2",
        restitution=f"{OUT}/restitution/calibration.csv",
    params:
        case=lambda w: next(c for c in REPOSE["cases"] if c["id"] == w.case),
        calibration=REPOSE["calibration"],
        heap=REPOSE["heap"],
        funnel=REPOSE["funnel"],
        materials=study_params("materials"),
        measured=study_params("measured_repose"),
        scale=REPOSE_SCALE,
    threads: REPOSE_SCALE["ranks"]
    log:
        f"{OUT}/logs/repose/calibration/{{case}}.log",
    benchmark:
        f"{OUT}/benchmarks/repose/calibration/{{case}}.tsv"
    shell:
        "{PYTHON} -m post.repose_study calibrate --scale {SCALE} --case {wildcards.case}"
        " --restitution {input.restitution} --runs {REPOSE_RUNS} --out {output} > {log} 2>&1"


rule repose_heap:
    """One funnel heap (one case, one seed) and its angle of repose by both methods."""
    output:
        f"{OUT}/repose/heaps/{{case}}/seed{{seed}}.json",
    input:
        "templates/heap.in.j2",
        "templates/_contact.j2",
        restitution=f"{OUT}/restitution/calibration.csv",
        calibration=lambda w: calibrations_for(w.case),
    params:
        case=lambda w: next(c for c in REPOSE["cases"] if c["id"] == w.case),
        heap=REPOSE["heap"],
        funnel=REPOSE["funnel"],
        materials=study_params("materials"),
        scale=REPOSE_SCALE,
    threads: REPOSE_SCALE["ranks"]
    log:
        f"{OUT}/logs/repose/{{case}}/seed{{seed}}.log",
    benchmark:
        f"{OUT}/benchmarks/repose/{{case}}/seed{{seed}}.tsv"
    shell:
        "{PYTHON} -m post.repose_study heap --scale {SCALE} --case {wildcards.case} --seed {wildcards.seed}"
        " --restitution {input.restitution} --calibration {input.calibration} --runs {REPOSE_RUNS}"
        " --out {output} > {log} 2>&1"


rule repose_summary:
    """Angle of repose per case: mean over seeds with a 95 % interval, both methods."""
    output:
        summary=f"{OUT}/repose/summary.csv",
        figure=report(f"{OUT}/repose/angles.png", caption="captions/repose_angles.rst", category="Repose"),
    input:
        heaps=expand(f"{OUT}/repose/heaps/{{case}}/seed{{seed}}.json", case=REPOSE_CASES, seed=REPOSE_SEEDS),
        calibration=expand(f"{OUT}/repose/calibration/{{case}}.json", case=CALIBRATED_CASES),
    log:
        f"{OUT}/logs/repose/summary.log",
    shell:
        "{PYTHON} -m post.repose_study summarize --scale {SCALE} --heaps {input.heaps}"
        " --calibration {input.calibration} --out {output.summary} --figure {output.figure} > {log} 2>&1"


rule repose_size_study:
    """Angle of repose against particle count: the evidence for the scales' particle counts."""
    output:
        table=f"{OUT}/repose/angle_vs_particles.csv",
        figure=report(f"{OUT}/repose/angle_vs_particles.png", caption="captions/angle_vs_particles.rst", category="Repose"),
    input:
        "templates/heap.in.j2",
        "templates/_contact.j2",
        restitution=f"{OUT}/restitution/calibration.csv",
    params:
        heap=REPOSE["heap"],
        funnel=REPOSE["funnel"],
        materials=study_params("materials"),
        scale=REPOSE_SCALE,
    threads: REPOSE_SCALE["ranks"]
    log:
        f"{OUT}/logs/repose/size_study.log",
    benchmark:
        f"{OUT}/benchmarks/repose/size_study.tsv"
    shell:
        "{PYTHON} -m post.repose_study size --scale {SCALE} --restitution {input.restitution}"
        " --runs {REPOSE_RUNS} --out {output.table} --figure {output.figure} > {log} 2>&1"
