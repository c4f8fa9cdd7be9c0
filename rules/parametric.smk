# Parametric study: Table 3 and density ratio against sliding friction (decks/parametric.yaml,
# templates/heap.in.j2, post/parametric.py, post/parametric_study.py).
#
# A heap is named by its configuration's key (a hash of both ingredients), not by a case id:
# configurations that are identical (Table 3's case 1 and the grid's ratio 2 at friction 0.3) run
# once, and editing one case creates new heaps for that case only.
from post import parametric as _parametric

PARAMETRIC_SCALE = TABLES["scale"]["parametric"]
PARAMETRIC_CONFIGS = _parametric.configurations(TABLES["parametric"], PARAMETRIC_SCALE["stiffness_scale"],
                                                PARAMETRIC_SCALE["stiffness_check"])
PARAMETRIC_KEYS = _parametric.by_key(PARAMETRIC_CONFIGS)
PARAMETRIC_SEEDS = list(range(PARAMETRIC_SCALE["seeds"]))
PARAMETRIC_RUNS = f"{OUT}/parametric/runs"
PARAMETRIC_TABLES = ["table3", "density_friction", "stiffness_check", "claims", "heaps"]
# each figure and its caption template (rules/captions/); every caption reads every table
PARAMETRIC_FIGURES = {
    "table3": "parametric_table3.rst",
    "density_friction": "parametric_density_friction.rst",
    "stiffness_check": "parametric_stiffness_check.rst",
    "heaps": "parametric_heaps.rst",
}
PARAMETRIC_CAPTIONS = then_captions(*(
    caption_command(template, caption_of(f"{OUT}/parametric/{name}.png"),
                    **{t: f"{OUT}/parametric/{t}.csv" for t in PARAMETRIC_TABLES})
    for name, template in PARAMETRIC_FIGURES.items()))


# the friction decomposition needs two sliding frictions among the density ratios above 1
PARAMETRIC_GRID = [c for c in PARAMETRIC_CONFIGS if c["study"] == "density_friction"]
FRICTION_GEOMETRY = len({c["sliding_friction"] for c in PARAMETRIC_GRID if c["density_ratio"] > 1}) >= 2


def parametric_outputs():
    friction = [f"{OUT}/parametric/friction_geometry.csv", caption_of(f"{OUT}/parametric/friction_geometry.png")]
    return [*(f"{OUT}/parametric/{name}.csv" for name in PARAMETRIC_TABLES), *report_tables("parametric"),
            *(caption_of(f"{OUT}/parametric/{name}.png") for name in PARAMETRIC_FIGURES),
            *(friction if FRICTION_GEOMETRY else [])]


rule parametric_heap:
    """One configuration's heap (one seed) and Cs of ingredient A (Eq. 5)."""
    output:
        f"{OUT}/parametric/heaps/{{key}}/seed{{seed}}.json",
    input:
        "templates/heap.in.j2",
        "templates/_contact.j2",
    params:
        # what the heap depends on: both ingredients, the wall, the funnel and procedure, the scale
        ingredients=lambda w: {k: PARAMETRIC_KEYS[w.key][k] for k in ("A", "B")},
        wall=TABLES["materials"]["materials"]["wall"],
        pair_rules=TABLES["materials"]["pair_rules"],
        heap=REPOSE["heap"],
        funnel=REPOSE["funnel"],
        cut_fraction=TABLES["segregation"]["cut_fraction"],
        scale={k: PARAMETRIC_SCALE[k] for k in ("particles", "ranks")},
    wildcard_constraints:
        key="|".join(PARAMETRIC_KEYS),
    threads: PARAMETRIC_SCALE["ranks"]
    resources:
        **mpi_resources(PARAMETRIC_SCALE["ranks"]),
    log:
        f"{OUT}/logs/parametric/{{key}}/seed{{seed}}.log",
    benchmark:
        f"{OUT}/benchmarks/parametric/{{key}}/seed{{seed}}.tsv"
    shell:
        "{PYTHON} -m post.parametric_study heap " + STUDY_ARGS + " --key {wildcards.key}"
        " --seed {wildcards.seed} --runs {PARAMETRIC_RUNS} --out {output} > {log} 2>&1"


rule parametric_summary:
    """Cs per configuration (mean over seeds, 95 % interval), the paper's claims tested, Figures 15-16."""
    output:
        [f"{OUT}/parametric/{name}.csv" for name in PARAMETRIC_TABLES],
        [captioned(f"{OUT}/parametric/{name}.png", "Parametric") for name in PARAMETRIC_FIGURES],
        [caption_of(f"{OUT}/parametric/{name}.png") for name in PARAMETRIC_FIGURES],
    input:
        expand(f"{OUT}/parametric/heaps/{{key}}/seed{{seed}}.json", key=sorted(PARAMETRIC_KEYS), seed=PARAMETRIC_SEEDS),
    params:
        table=study_params("parametric"),
        scale={k: PARAMETRIC_SCALE[k] for k in ("stiffness_scale", "stiffness_check")},
    log:
        f"{OUT}/logs/parametric/summary.log",
    shell:
        "{PYTHON} -m post.parametric_study summarize " + STUDY_ARGS + " --heaps {input}"
        " --outdir {OUT}/parametric > {log} 2>&1"
        + PARAMETRIC_CAPTIONS


rule parametric_friction_geometry:
    """Whether the friction effect on Cs is composition or heap shape: the segregation study's geometry
    record of every density-friction heap, and the friction coefficient of Cs's parts."""
    output:
        table=f"{OUT}/parametric/friction_geometry.csv",
        geometry=f"{OUT}/parametric/grid_geometry.csv",
        levels=f"{OUT}/parametric/friction_levels.csv",
        figure=captioned(f"{OUT}/parametric/friction_geometry.png", "Parametric"),
        caption=caption_of(f"{OUT}/parametric/friction_geometry.png"),
    input:
        [f"{OUT}/parametric/heaps/{c['key']}/seed{seed}.json" for c in PARAMETRIC_GRID for seed in PARAMETRIC_SEEDS],
    params:
        cut_fraction=TABLES["segregation"]["cut_fraction"],
    log:
        f"{OUT}/logs/parametric/friction_geometry.log",
    shell:
        "{PYTHON} -m post.parametric_study friction_geometry " + STUDY_ARGS + " --heaps {input}"
        " --out {output.table} --geometry {output.geometry} --levels {output.levels} --figure {output.figure}"
        " > {log} 2>&1"
        + then_caption("parametric_friction_geometry.rst", friction_geometry="{output.table}")
