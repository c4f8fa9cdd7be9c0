# Heap-formation animations (post/animate.py): the pour of the first seed's heap of each repose
# case, from the VTK snapshots LIGGGHTS wrote in its run directory (the heap JSON's "workdir").
# Include after rules/repose.smk (uses REPOSE_CASES, REPOSE_SEEDS, repose_case).


def repose_animation_outputs():
    """One GIF per repose case (add to `rule all` to make them by default)."""
    return expand(f"{OUT}/repose/animations/{{case}}.gif", case=REPOSE_CASES)


rule repose_animation:
    """GIF of the first seed's heap of a repose case: every snapshot, one fixed camera, the funnel translucent."""
    output:
        report(f"{OUT}/repose/animations/{{case}}.gif", caption="captions/repose_animation.rst", category="Repose"),
    input:
        heap=f"{OUT}/repose/heaps/{{case}}/seed{REPOSE_SEEDS[0]}.json",
    params:
        # particle types 1..n are the case's materials in the order of its composition (post/heap.py)
        materials=lambda w: [m for m, f in repose_case(w.case)["composition"].items() if f > 0],
    wildcard_constraints:
        case="|".join(REPOSE_CASES),
    threads: 1
    log:
        f"{OUT}/logs/repose/animations/{{case}}.log",
    benchmark:
        f"{OUT}/benchmarks/repose/animations/{{case}}.tsv"
    # LP_NUM_THREADS: Mesa's software renderer (headless EGL) keeps to the job's threads
    shell:
        "LP_NUM_THREADS={threads} {PYTHON} -m post.animate {input.heap} --out {output} --materials {params.materials}"
        " > {log} 2>&1"
