$schema: "https://json-schema.org/draft/2020-12/schema"
title: snakemake --config keys of this workflow
# Checked when the Snakefile is parsed (rules/common.smk): an unknown key stops even `snakemake -n`,
# naming the key and the allowed ones, before anything is planned or written.
type: object
additionalProperties: false
properties:
  scale: {type: string, description: "a scale of decks/scales/ (default, smoke, paper)"}
  measured: {type: string, description: "a measured-data file to diagnose (diagnose target)"}
  truth: {type: string, description: "a truth file to synthesize measured data from (synthesize target)"}
  candidates: {type: string, description: "comma-separated candidates of decks/extensions.yaml to diagnose against (none: the baseline alone)"}
