# Restitution study: bead drop tests (decks/restitution.yaml, templates/drop.in.j2,
# post/restitution.py, post/restitution_study.py).

RESTITUTION = TABLES["restitution"]
SWEEP_SERIES = [s["id"] for s in RESTITUTION["sweep"]["series"]]
CALIBRATION_JOBS = [
    (c["id"], m)
    for c in RESTITUTION["calibration"]["cases"]
    for m in RESTITUTION["calibration"]["mappings"]
    if c.get("mapping", m) == m
]


def calibration_case(case_id):
    return by_id(RESTITUTION["calibration"]["cases"], case_id)


def measured_bead(bead):
    """The measured values one calibration reads: its bead, the drop height and the bead radius."""
    measured = TABLES["measured_restitution"]
    return {"bead": measured["beads"][bead], "H": measured["drop_height_mm"], "r": measured["bead_radius_mm"]}


def restitution_outputs():
    return [
        f"{OUT}/restitution/alpha_vs_zeta.csv",
        f"{OUT}/restitution/calibration.csv",
        f"{OUT}/restitution/alpha_vs_zeta.png",
        f"{OUT}/restitution/rebound_heights.png",
        f"{OUT}/restitution/wall_reading.csv",
        *report_tables("restitution"),
        # requested, so that a run made before captions were written makes them
        caption_of(f"{OUT}/restitution/alpha_vs_zeta.png"),
        caption_of(f"{OUT}/restitution/rebound_heights.png"),
    ]


rule restitution_sweep:
    """Figure 5: simulated drops over the damping ratios of one contact model/material series."""
    output:
        f"{OUT}/restitution/sweep/{{series}}.csv",
    input:
        "templates/drop.in.j2",
        "templates/_contact.j2",
    params:
        series=lambda w: by_id(RESTITUTION["sweep"]["series"], w.series),
        sweep={k: v for k, v in RESTITUTION["sweep"].items() if k != "series"},
        drop=RESTITUTION["drop_test"],
        points=TABLES["scale"]["restitution"],
        workdir=lambda w: f"{OUT}/restitution/runs/sweep/{w.series}",
    log:
        f"{OUT}/logs/restitution/sweep/{{series}}.log",
    benchmark:
        f"{OUT}/benchmarks/restitution/sweep/{{series}}.tsv"
    shell:
        "{PYTHON} -m post.restitution_study sweep " + STUDY_ARGS + " --series {wildcards.series}"
        " --out {output} --workdir {params.workdir} > {log} 2>&1"


rule restitution_calibrate:
    """Input restitution of one material under one mapping (paper: e = alpha; calibrated: root-finding)."""
    output:
        row=f"{OUT}/restitution/calibration/{{case}}-{{mapping}}.csv",
        history=f"{OUT}/restitution/calibration/{{case}}-{{mapping}}-evaluations.csv",
    input:
        "templates/drop.in.j2",
        "templates/_contact.j2",
    wildcard_constraints:
        mapping="paper|calibrated",
    params:
        case=lambda w: calibration_case(w.case),
        materials=lambda w: {m: TABLES["materials"]["materials"][m] for m in (calibration_case(w.case)["material"], "wall")},
        measured=lambda w: measured_bead(calibration_case(w.case)["measured"]),
        drop=RESTITUTION["drop_test"],
        xtol=RESTITUTION["calibration"]["xtol"],
        workdir=lambda w: f"{OUT}/restitution/runs/calibration/{w.case}-{w.mapping}",
    log:
        f"{OUT}/logs/restitution/calibration/{{case}}-{{mapping}}.log",
    benchmark:
        f"{OUT}/benchmarks/restitution/calibration/{{case}}-{{mapping}}.tsv"
    shell:
        "{PYTHON} -m post.restitution_study calibrate " + STUDY_ARGS + " --case {wildcards.case}"
        " --mapping {wildcards.mapping} --out {output.row} --history {output.history}"
        " --workdir {params.workdir} > {log} 2>&1"


rule restitution_summary:
    """Figures 4 and 5 analogues, the calibration table and the damping-ratio consistency check."""
    output:
        sweep=f"{OUT}/restitution/alpha_vs_zeta.csv",
        calibration=f"{OUT}/restitution/calibration.csv",
        consistency=f"{OUT}/restitution/damping_consistency.csv",
        figure5=captioned(f"{OUT}/restitution/alpha_vs_zeta.png", "Restitution"),
        figure4=captioned(f"{OUT}/restitution/rebound_heights.png", "Restitution"),
        caption5=caption_of(f"{OUT}/restitution/alpha_vs_zeta.png"),
        caption4=caption_of(f"{OUT}/restitution/rebound_heights.png"),
    input:
        sweep=expand(f"{OUT}/restitution/sweep/{{series}}.csv", series=SWEEP_SERIES),
        calibration=[f"{OUT}/restitution/calibration/{c}-{m}.csv" for c, m in CALIBRATION_JOBS],
    params:
        outdir=f"{OUT}/restitution",
        measured=study_params("measured_restitution"),
    log:
        f"{OUT}/logs/restitution/summary.log",
    shell:
        "{PYTHON} -m post.restitution_study summarize " + STUDY_ARGS + " --sweep {input.sweep}"
        " --calibration {input.calibration} --outdir {params.outdir} > {log} 2>&1"
        + then_captions(
            caption_command("alpha_vs_zeta.rst", "{output.caption5}", sweep="{output.sweep}"),
            caption_command("rebound_heights.rst", "{output.caption4}", calibration="{output.calibration}"))


rule restitution_wall_reading:
    """Calibrated e of every case under both readings of Table 1's k_w (decks/materials.yaml, wall)."""
    output:
        f"{OUT}/restitution/wall_reading.csv",
    input:
        "templates/drop.in.j2",
        "templates/_contact.j2",
    params:
        cases=RESTITUTION["calibration"],
        materials=study_params("materials"),
        measured=study_params("measured_restitution"),
        drop=RESTITUTION["drop_test"],
        workdir=f"{OUT}/restitution/runs/wall_reading",
    log:
        f"{OUT}/logs/restitution/wall_reading.log",
    benchmark:
        f"{OUT}/benchmarks/restitution/wall_reading.tsv"
    shell:
        "{PYTHON} -m post.restitution_study wall-reading " + STUDY_ARGS
        + " --out {output} --workdir {params.workdir} > {log} 2>&1"
