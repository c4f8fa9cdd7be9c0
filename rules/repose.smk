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
# the size study has its own runs: a job never shares a run directory with another job
SIZE_STUDY_RUNS = f"{OUT}/repose/runs_size_study"
# what a heap needs of the scale (the seed count and the size study do not change a heap)
HEAP_SCALE = {k: REPOSE_SCALE[k] for k in ("particles", "ranks")}
MAPPING = REPOSE["heap"]["restitution_mapping"]


def restitution_for(materials):
    """The restitution calibration rows (one per material) a heap of these materials reads."""
    cases = TABLES["restitution"]["calibration"]["cases"]
    return [f"{OUT}/restitution/calibration/{c['id']}-{MAPPING}.csv" for c in cases if c["material"] in materials]


def repose_case(case_id):
    return by_id(REPOSE["cases"], case_id)


def repose_outputs():
    return [f"{OUT}/repose/summary.csv", f"{OUT}/repose/method_differences.csv", f"{OUT}/repose/angles.png",
            f"{OUT}/repose/angle_vs_particles.csv", *report_tables("repose"),
            caption_of(f"{OUT}/repose/angles.png"), caption_of(f"{OUT}/repose/angle_vs_particles.png")]


def calibrations_for(case_id):
    """Calibration results a case's heaps need: those of the materials it contains."""
    case = next(c for c in REPOSE["cases"] if c["id"] == case_id)
    return [f"{OUT}/repose/calibration/{cal}.json" for cal, m in CALIBRATED_MATERIAL.items() if m in case["composition"]]


rule repose_calibrate:
    """Rolling friction of a one-material case by root-finding over heaps (mean over seeds)."""
    output:
        result=f"{OUT}/repose/calibration/{{case}}.json",
        figure=report(f"{OUT}/repose/calibration/{{case}}.png", caption="captions/repose_calibration.rst", category="Repose"),
    input:
        "templates/heap.in.j2",
        "templates/_contact.j2",
        restitution=lambda w: restitution_for(repose_case(w.case)["composition"]),
    params:
        case=lambda w: repose_case(w.case),
        calibration=REPOSE["calibration"],
        heap=REPOSE["heap"],
        funnel=REPOSE["funnel"],
        materials=study_params("materials"),
        measured=lambda w: TABLES["measured_repose"]["angles_deg"][repose_case(w.case)["measured"]],
        scale=REPOSE_SCALE,
    # one evaluation's seeds run side by side: 1-rank heaps two at a time
    threads: max(2, REPOSE_SCALE["ranks"])
    resources:
        **mpi_resources(REPOSE_SCALE["ranks"]),
    log:
        f"{OUT}/logs/repose/calibration/{{case}}.log",
    benchmark:
        f"{OUT}/benchmarks/repose/calibration/{{case}}.tsv"
    shell:
        "{PYTHON} -m post.repose_study calibrate " + STUDY_ARGS + " --case {wildcards.case} --jobs {threads}"
        " --restitution {input.restitution} --runs {REPOSE_RUNS} --out {output.result} --figure {output.figure} > {log} 2>&1"


rule repose_heap:
    """One funnel heap (one case, one seed) and its angle of repose by every operator."""
    output:
        f"{OUT}/repose/heaps/{{case}}/seed{{seed}}.json",
    input:
        "templates/heap.in.j2",
        "templates/_contact.j2",
        restitution=lambda w: restitution_for(repose_case(w.case)["composition"]),
        calibration=lambda w: calibrations_for(w.case),
    params:
        case=lambda w: repose_case(w.case),
        heap=REPOSE["heap"],
        funnel=REPOSE["funnel"],
        materials=study_params("materials"),
        scale=HEAP_SCALE,
    threads: REPOSE_SCALE["ranks"]
    resources:
        **mpi_resources(REPOSE_SCALE["ranks"]),
    log:
        f"{OUT}/logs/repose/{{case}}/seed{{seed}}.log",
    benchmark:
        f"{OUT}/benchmarks/repose/{{case}}/seed{{seed}}.tsv"
    shell:
        "{PYTHON} -m post.repose_study heap " + STUDY_ARGS + " --case {wildcards.case} --seed {wildcards.seed}"
        " --restitution {input.restitution} --calibration {input.calibration} --runs {REPOSE_RUNS}"
        " --out {output} > {log} 2>&1"


rule repose_summary:
    """Angle of repose per case: mean over seeds with a 95 % interval, every operator; their paired differences."""
    output:
        summary=f"{OUT}/repose/summary.csv",
        methods=f"{OUT}/repose/method_differences.csv",
        figure=captioned(f"{OUT}/repose/angles.png", "Repose"),
        caption=caption_of(f"{OUT}/repose/angles.png"),
    input:
        heaps=expand(f"{OUT}/repose/heaps/{{case}}/seed{{seed}}.json", case=REPOSE_CASES, seed=REPOSE_SEEDS),
        calibration=expand(f"{OUT}/repose/calibration/{{case}}.json", case=CALIBRATED_CASES),
    params:
        cases=REPOSE["cases"],
        measured=study_params("measured_repose"),
        analysis=REPOSE["analysis"],
    log:
        f"{OUT}/logs/repose/summary.log",
    shell:
        "{PYTHON} -m post.repose_study summarize " + STUDY_ARGS + " --heaps {input.heaps}"
        " --calibration {input.calibration} --out {output.summary} --methods {output.methods} --figure {output.figure} > {log} 2>&1"
        + then_caption("repose_angles.rst", summary="{output.summary}")


rule repose_size_study:
    """Angle of repose against particle count: the evidence for the scales' particle counts."""
    output:
        table=f"{OUT}/repose/angle_vs_particles.csv",
        figure=captioned(f"{OUT}/repose/angle_vs_particles.png", "Repose"),
        caption=caption_of(f"{OUT}/repose/angle_vs_particles.png"),
    input:
        "templates/heap.in.j2",
        "templates/_contact.j2",
        restitution=lambda w: restitution_for(repose_case(REPOSE_SCALE["size_study"]["case"])["composition"]),
    params:
        case=repose_case(REPOSE_SCALE["size_study"]["case"]),
        heap=REPOSE["heap"],
        funnel=REPOSE["funnel"],
        materials=study_params("materials"),
        scale=REPOSE_SCALE,
    threads: REPOSE_SCALE["ranks"]
    resources:
        **mpi_resources(REPOSE_SCALE["ranks"]),
    log:
        f"{OUT}/logs/repose/size_study.log",
    benchmark:
        f"{OUT}/benchmarks/repose/size_study.tsv"
    shell:
        "{PYTHON} -m post.repose_study size " + STUDY_ARGS + " --restitution {input.restitution}"
        " --runs {SIZE_STUDY_RUNS} --out {output.table} --figure {output.figure} > {log} 2>&1"
        + then_caption("angle_vs_particles.rst", size="{output.table}")
