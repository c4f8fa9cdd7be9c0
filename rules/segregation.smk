# Segregation study: the repose study's 50/50 mixture heaps truncated at mid height, measured from
# the particle data and by DIP of renderings (post/segregation.py, post/render.py, post/dip.py,
# post/segregation_study.py).

SEGREGATION = TABLES["segregation"]
SEGREGATION_CASE = SEGREGATION["case"]
SEGREGATION_SEEDS = list(range(TABLES["scale"]["segregation"]["seeds"]))


def segregation_outputs():
    return [f"{OUT}/segregation/summary.csv", f"{OUT}/segregation/fractions.png", *report_tables("segregation"),
            caption_of(f"{OUT}/segregation/fractions.png")]


rule segregation_analyse:
    """One mixture heap: truncation, particle-data fractions, renderings (Figure 8 analogues), DIP."""
    output:
        analysis=f"{OUT}/segregation/heaps/{{case}}/seed{{seed}}.json",
        # the renderings (Figure 8 analogues and the DIP overlay), each in the report
        images=report(directory(f"{OUT}/segregation/images/{{case}}/seed{{seed}}"), patterns=["{name}.png"],
                      caption="captions/segregation_images.rst", category="Segregation", subcategory="Renderings"),
    input:
        heap=f"{OUT}/repose/heaps/{{case}}/seed{{seed}}.json",
    params:
        analysis={k: v for k, v in SEGREGATION.items() if k != "paper"},
    log:
        f"{OUT}/logs/segregation/{{case}}/seed{{seed}}.log",
    benchmark:
        f"{OUT}/benchmarks/segregation/{{case}}/seed{{seed}}.tsv"
    shell:
        "{PYTHON} -m post.segregation_study analyse " + STUDY_ARGS + " --heap {input.heap}"
        " --outdir {output.images} --out {output.analysis} > {log} 2>&1"


rule segregation_summary:
    """Sand fractions of circle and ring and Cs per method, mean over seeds with 95 % intervals."""
    output:
        rows=f"{OUT}/segregation/summary.csv",
        stats=f"{OUT}/segregation/summary_stats.csv",
        figure=captioned(f"{OUT}/segregation/fractions.png", "Segregation"),
        caption=caption_of(f"{OUT}/segregation/fractions.png"),
    input:
        expand(f"{OUT}/segregation/heaps/{SEGREGATION_CASE}/seed{{seed}}.json", seed=SEGREGATION_SEEDS),
    params:
        paper=study_params("measured_segregation"),
    log:
        f"{OUT}/logs/segregation/summary.log",
    shell:
        "{PYTHON} -m post.segregation_study summarize " + STUDY_ARGS + " --analyses {input}"
        " --out {output.rows} --stats {output.stats} --figure {output.figure} > {log} 2>&1"
        + then_caption("segregation_fractions.rst", stats="{output.stats}",
                       paper=f"{BASEDIR}/decks/measured/segregation.yaml")
