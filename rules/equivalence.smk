# Equivalence study: the repose table's heap shortcuts against the reference decks on the same
# seeds (decks/equivalence.yaml, post/equivalence_study.py, post/stats.py).

EQUIVALENCE = TABLES["equivalence"]
EQUIVALENCE_SEEDS = list(range(TABLES["scale"]["equivalence"]["seeds"]))
# its own run directories: a job never shares a run directory with another job
EQUIVALENCE_RUNS = f"{OUT}/equivalence/runs"
SWEEP_CASE = EQUIVALENCE["sweeps"]["case"]
SWEEP_SEEDS = list(range(TABLES["scale"]["equivalence"]["sweep_seeds"]))
SWEEP_VARIANTS = [name for name, _, _ in sweep_variants(TABLES)]
BISECT_VARIANTS = bisect_variants(TABLES)
PAIR_RULE_CASE = EQUIVALENCE["pair_rules"]["case"]
PAIR_RULE_VARIANTS = pair_rule_variants(TABLES)
PAIR_RULE_SEEDS = list(range(TABLES["scale"]["equivalence"]["pair_rule_seeds"]))
POWERED_VARIANT = powered_variant(TABLES)
POWERED_CASES = EQUIVALENCE["powered"]["cases"]
# new pairs only: the first `seeds` were the pilots' (heap_shortcuts, bisect), so the powered test is
# not a second look at pairs an earlier test has judged
POWERED_SEEDS = list(range(TABLES["scale"]["equivalence"]["seeds"], TABLES["scale"]["equivalence"]["powered_seeds"]))


def equivalence_outputs():
    return [f"{OUT}/equivalence/heap_shortcuts.csv", f"{OUT}/equivalence/heap_shortcuts.png",
            f"{OUT}/equivalence/bisect.csv", f"{OUT}/equivalence/sweep_limits.csv", f"{OUT}/equivalence/sweeps.png",
            f"{OUT}/equivalence/power.csv",
            *report_tables("equivalence", ["heap_shortcuts", "heap_shortcuts_cost", "bisect", "sweep_limits", "power"]),
            *(caption_of(f"{OUT}/equivalence/{name}.png") for name in ("heap_shortcuts", "bisect", "sweeps"))]


# Not part of the default target: its reference heaps are the expensive old decks (about 40 min
# at the default scale). `snakemake --cores 2 equivalence` runs it.
rule equivalence:
    input:
        equivalence_outputs(),


# The unlike-pair rules against the table's choice, on the reference heaps' seeds (paired):
# `snakemake --cores 2 pair_rules` (61 min at the default scale for three rules at 6 pairs, 24 heaps;
# pair_rules_power.csv: the pairs that would resolve each observable, set by equivalence.pair_rule_seeds).
rule pair_rules:
    input:
        f"{OUT}/equivalence/pair_rules.csv",
        f"{OUT}/equivalence/pair_rules.png",
        f"{OUT}/equivalence/pair_rules_power.csv",
        report_tables("equivalence", ["pair_rules", "pair_rules_cost", "pair_rules_power"]),
        caption_of(f"{OUT}/equivalence/pair_rules.png"),


# One shortcut with the pairs power.csv asks for (decks/equivalence.yaml, powered):
# `snakemake --cores 2 powered` (at the default scale 18 new pairs of sand and mixture, seeds 6-23,
# about 100 min; the pilots' seeds are left out: reusing pairs already judged is a second look).
rule powered:
    input:
        f"{OUT}/equivalence/powered.csv",
        caption_of(f"{OUT}/equivalence/powered.png"),
        report_tables("equivalence", ["powered", "powered_cost"]),


rule equivalence_heap:
    """One heap of one variant (shortcut or reference), one case, one seed, and its observables."""
    output:
        f"{OUT}/equivalence/heaps/{{variant}}/{{case}}/seed{{seed}}.json",
    input:
        "templates/heap.in.j2",
        "templates/_contact.j2",
        restitution=lambda w: restitution_for(repose_case(w.case)["composition"]),
    wildcard_constraints:
        variant="shortcut|reference|(rayleigh_fraction|youngs_modulus_cap)-[0-9.e+-]+|neighbor_bins-(cutoff|half_cutoff)|pair_rules-[a-z_]+",
    params:
        case=lambda w: repose_case(w.case),
        heap=REPOSE["heap"],
        reference=lambda w: None if w.variant == "shortcut" else EQUIVALENCE["reference"],
        sweep=lambda w: w.variant if w.variant not in ("shortcut", "reference") else None,
        pair_rules=lambda w: TABLES["materials"]["pair_rules"] if w.variant.startswith("pair_rules-") else None,
        funnel=REPOSE["funnel"],
        materials=study_params("materials"),
        analysis={k: SEGREGATION[k] for k in ("sand_material", "cut_fraction")},
        scale=HEAP_SCALE,
    threads: REPOSE_SCALE["ranks"]
    resources:
        **mpi_resources(REPOSE_SCALE["ranks"]),
    log:
        f"{OUT}/logs/equivalence/{{variant}}/{{case}}/seed{{seed}}.log",
    benchmark:
        f"{OUT}/benchmarks/equivalence/{{variant}}/{{case}}/seed{{seed}}.tsv"
    shell:
        "{PYTHON} -m post.equivalence_study heap " + STUDY_ARGS + " --variant {wildcards.variant}"
        " --case {wildcards.case} --seed {wildcards.seed} --restitution {input.restitution}"
        " --runs {EQUIVALENCE_RUNS}/{wildcards.variant} --out {output} > {log} 2>&1"


rule equivalence_summary:
    """Paired TOST per case and observable, the cost ratios, and the figure."""
    output:
        table=f"{OUT}/equivalence/heap_shortcuts.csv",
        cost=f"{OUT}/equivalence/heap_shortcuts_cost.csv",
        figure=captioned(f"{OUT}/equivalence/heap_shortcuts.png", "Equivalence"),
        caption=caption_of(f"{OUT}/equivalence/heap_shortcuts.png"),
    input:
        expand(f"{OUT}/equivalence/heaps/{{variant}}/{{case}}/seed{{seed}}.json",
               variant=["reference", "shortcut"], case=EQUIVALENCE["cases"], seed=EQUIVALENCE_SEEDS),
    params:
        alpha=EQUIVALENCE["alpha"],
        margins=EQUIVALENCE["margins"],
        factor=TABLES["scale"]["equivalence"]["margin_factor"],
    log:
        f"{OUT}/logs/equivalence/summary.log",
    shell:
        "{PYTHON} -m post.equivalence_study summarize " + STUDY_ARGS + " --heaps {input}"
        " --out {output.table} --cost {output.cost} --figure {output.figure} > {log} 2>&1"
        + then_caption("heap_shortcuts.rst", tests="{output.table}")


rule equivalence_bisect:
    """Each physical shortcut alone against the reference, on the sweep case and every seed."""
    output:
        table=f"{OUT}/equivalence/bisect.csv",
        cost=f"{OUT}/equivalence/bisect_cost.csv",
        figure=captioned(f"{OUT}/equivalence/bisect.png", "Equivalence"),
        caption=caption_of(f"{OUT}/equivalence/bisect.png"),
    input:
        expand(f"{OUT}/equivalence/heaps/{{variant}}/{SWEEP_CASE}/seed{{seed}}.json",
               variant=["reference", *BISECT_VARIANTS], seed=EQUIVALENCE_SEEDS),
    params:
        alpha=EQUIVALENCE["alpha"],
        margins=EQUIVALENCE["margins"],
        factor=TABLES["scale"]["equivalence"]["margin_factor"],
    log:
        f"{OUT}/logs/equivalence/bisect.log",
    shell:
        "{PYTHON} -m post.equivalence_study summarize " + STUDY_ARGS + " --heaps {input}"
        " --variants {BISECT_VARIANTS} --cases {SWEEP_CASE}"
        " --out {output.table} --cost {output.cost} --figure {output.figure} > {log} 2>&1"
        + then_caption("heap_shortcuts.rst", tests="{output.table}")


rule equivalence_sweeps:
    """Each shortcut setting swept alone from the reference: where the heaps stay within their spread."""
    output:
        table=f"{OUT}/equivalence/sweeps.csv",
        limits=f"{OUT}/equivalence/sweep_limits.csv",
        figure=captioned(f"{OUT}/equivalence/sweeps.png", "Equivalence"),
        caption=caption_of(f"{OUT}/equivalence/sweeps.png"),
    input:
        expand(f"{OUT}/equivalence/heaps/reference/{SWEEP_CASE}/seed{{seed}}.json", seed=EQUIVALENCE_SEEDS),
        expand(f"{OUT}/equivalence/heaps/{{variant}}/{SWEEP_CASE}/seed{{seed}}.json", variant=SWEEP_VARIANTS, seed=SWEEP_SEEDS),
    params:
        sweeps=EQUIVALENCE["sweeps"],
        alpha=EQUIVALENCE["alpha"],
    log:
        f"{OUT}/logs/equivalence/sweeps.log",
    shell:
        "{PYTHON} -m post.equivalence_study sweeps " + STUDY_ARGS + " --heaps {input}"
        " --out {output.table} --limits {output.limits} --figure {output.figure} > {log} 2>&1"
        + then_caption("sweeps.rst", limits="{output.limits}")


rule equivalence_pair_rules:
    """The sand-rubber pair values by other rules against the table's: paired TOST per observable."""
    output:
        table=f"{OUT}/equivalence/pair_rules.csv",
        cost=f"{OUT}/equivalence/pair_rules_cost.csv",
        figure=captioned(f"{OUT}/equivalence/pair_rules.png", "Equivalence"),
        caption=caption_of(f"{OUT}/equivalence/pair_rules.png"),
    input:
        # only the paired reference heaps: the test reads the seeds both ran
        expand(f"{OUT}/equivalence/heaps/reference/{PAIR_RULE_CASE}/seed{{seed}}.json", seed=PAIR_RULE_SEEDS),
        expand(f"{OUT}/equivalence/heaps/{{variant}}/{PAIR_RULE_CASE}/seed{{seed}}.json",
               variant=PAIR_RULE_VARIANTS, seed=PAIR_RULE_SEEDS),
    params:
        alpha=EQUIVALENCE["alpha"],
        margins=EQUIVALENCE["margins"],
        factor=TABLES["scale"]["equivalence"]["margin_factor"],
    log:
        f"{OUT}/logs/equivalence/pair_rules.log",
    shell:
        "{PYTHON} -m post.equivalence_study summarize " + STUDY_ARGS + " --heaps {input}"
        " --variants {PAIR_RULE_VARIANTS} --cases {PAIR_RULE_CASE}"
        " --out {output.table} --cost {output.cost} --figure {output.figure} > {log} 2>&1"
        + then_caption("pair_rules.rst", tests="{output.table}")


rule equivalence_pair_rules_power:
    """The pairs each unlike-pair rule's test would need, from its own paired spreads (the pilot)."""
    output:
        f"{OUT}/equivalence/pair_rules_power.csv",
    input:
        pair_rules=f"{OUT}/equivalence/pair_rules.csv",
    log:
        f"{OUT}/logs/equivalence/pair_rules_power.log",
    shell:
        "{PYTHON} -m post.equivalence_study power " + STUDY_ARGS
        + " --pilot pair_rules={input.pair_rules} --out {output} > {log} 2>&1"


rule equivalence_power:
    """The paired test's power against the number of pairs, from the pilots' spreads."""
    output:
        f"{OUT}/equivalence/power.csv",
    input:
        bisect=f"{OUT}/equivalence/bisect.csv",
        shortcut=f"{OUT}/equivalence/heap_shortcuts.csv",
    log:
        f"{OUT}/logs/equivalence/power.log",
    shell:
        "{PYTHON} -m post.equivalence_study power " + STUDY_ARGS
        + " --pilot bisect={input.bisect} shortcut={input.shortcut} --out {output} > {log} 2>&1"


rule equivalence_powered:
    """decks/equivalence.yaml's powered shortcut against the reference on powered_seeds pairs."""
    output:
        table=f"{OUT}/equivalence/powered.csv",
        cost=f"{OUT}/equivalence/powered_cost.csv",
        figure=captioned(f"{OUT}/equivalence/powered.png", "Equivalence"),
        caption=caption_of(f"{OUT}/equivalence/powered.png"),
    input:
        expand(f"{OUT}/equivalence/heaps/{{variant}}/{{case}}/seed{{seed}}.json",
               variant=["reference", POWERED_VARIANT], case=POWERED_CASES, seed=POWERED_SEEDS),
    params:
        alpha=EQUIVALENCE["alpha"],
        margins=EQUIVALENCE["margins"],
        factor=TABLES["scale"]["equivalence"]["margin_factor"],
    log:
        f"{OUT}/logs/equivalence/powered.log",
    shell:
        "{PYTHON} -m post.equivalence_study summarize " + STUDY_ARGS + " --heaps {input}"
        " --variants {POWERED_VARIANT} --cases {POWERED_CASES}"
        " --out {output.table} --cost {output.cost} --figure {output.figure} > {log} 2>&1"
        + then_caption("heap_shortcuts.rst", tests="{output.table}")

