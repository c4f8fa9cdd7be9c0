# DEM calibration and validation of granular mixtures: reproduces and extends Wang, Deng, Taheri,
# "Digital image processing on segregation of rubber sand mixture".
#
#   snakemake --cores 2                       every study and the paper data's diagnosis (results/)
#   snakemake --cores 2 --config scale=smoke  a quick preview (results/smoke/)
#   snakemake --cores 2 repose                one study (restitution, repose, segregation, parametric)
#   snakemake --cores 2 equivalence           the heap shortcuts against the reference decks
#   snakemake --cores 2 diagnose --config measured=FILE    what the simulation gets wrong, and why
#   snakemake --cores 2 synthesize --config truth=FILE     measured data with a planted effect
#
# Tables users edit: decks/*.yaml (schemas in post/schemas/); deck templates: templates/;
# analysis: post/. One rule module per study:

# The report's landing page (`snakemake --report report.html`): what the workflow is and how to read it.
report: "rules/captions/workflow.rst"


include: "rules/common.smk"
include: "rules/report.smk"
include: "rules/restitution.smk"
include: "rules/repose.smk"
include: "rules/animation.smk"
include: "rules/segregation.smk"
include: "rules/parametric.smk"
include: "rules/equivalence.smk"
include: "rules/diagnosis.smk"


rule all:
    input:
        restitution_outputs(),
        repose_outputs(),
        segregation_outputs(),
        parametric_outputs(),
        repose_animation_outputs(),
        paper_diagnosis_outputs(),
    default_target: True


# One target per study: `snakemake --cores 2 repose` (each pulls in what it builds on).
rule restitution:
    input:
        restitution_outputs(),


rule repose:
    input:
        repose_outputs(),


rule segregation:
    input:
        segregation_outputs(),


rule parametric:
    input:
        parametric_outputs(),
