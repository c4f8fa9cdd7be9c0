# DEM calibration and validation of granular mixtures: reproduces and extends Wang, Deng, Taheri,
# "Digital image processing on segregation of rubber sand mixture".
#
#   snakemake --cores 2                       every study at the default scale (results/)
#   snakemake --cores 2 --config scale=smoke  a quick preview (results/smoke/)
#   snakemake --cores 2 equivalence           the heap shortcuts against the reference decks
#
# Tables users edit: decks/*.yaml (schemas in post/schemas/); deck templates: templates/;
# analysis: post/. One rule module per study:

include: "rules/common.smk"
include: "rules/restitution.smk"
include: "rules/repose.smk"
include: "rules/segregation.smk"
include: "rules/parametric.smk"
include: "rules/equivalence.smk"


rule all:
    input:
        restitution_outputs(),
        repose_outputs(),
        segregation_outputs(),
        parametric_outputs(),
    default_target: True
