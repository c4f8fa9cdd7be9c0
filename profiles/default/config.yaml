# Used by every `snakemake` call from the project root.
cores: 2
rerun-incomplete: true
printshellcmds: true
show-failed-logs: true
