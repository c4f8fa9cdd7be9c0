# SLURM: `snakemake --profile profiles/slurm [targets] [--config scale=...]` from a login node
# (plugin: pip install -e ".[cluster]", or `bash setup.sh cluster`). The tables stay as they are;
# only where and how jobs run changes. Site-specific settings (partition, account) go on the command
# line, e.g. `--default-resources slurm_partition=short slurm_account=myproject`.
executor: slurm
jobs: 50                      # jobs queued at once
latency-wait: 60              # s: shared file systems show outputs late
rerun-incomplete: true
printshellcmds: true
show-failed-logs: true
# Resources from the measured benchmarks (results/benchmarks/, README "Benchmarks"): a drop or an
# analysis takes seconds and < 200 MB; a 6000-particle heap 4-5 min on 1 core, a 12,000-particle
# heap 11 min, both < 500 MB. Runtimes in minutes with a safety factor of about 3.
default-resources:
  runtime: 30
  mem_mb: 1000
# A job's threads become its CPUs (cpus_per_task). A heap job of more than one MPI rank is an MPI
# job (its rule's resources, rules/common.smk mpi_resources: mpi=srun, tasks=ranks, one CPU each):
# inside it the runner starts the ranks with `srun` (post/liggghts.py mpi_launcher; set
# DEM_SRUN_MPI=pmix where the site's MpiDefault does not wire Open MPI). 1-rank jobs run as they are.
set-resources:
  repose_heap: {runtime: 60, mem_mb: 2000}
  repose_calibrate: {runtime: 600, mem_mb: 2000}
  repose_size_study: {runtime: 600, mem_mb: 4000}
  segregation_analyse: {runtime: 30, mem_mb: 2000}
  parametric_heap: {runtime: 120, mem_mb: 2000}
  equivalence_heap: {runtime: 120, mem_mb: 2000}
  # one job runs a diagnosis's whole design (dozens of heaps): give it cores, it runs threads/ranks at once
  diagnosis: {runtime: 1440, mem_mb: 8000}
  synthetic_dataset: {runtime: 240, mem_mb: 4000}
set-threads:
  diagnosis: 8
  synthetic_dataset: 4
