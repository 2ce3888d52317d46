# SLURM profile for Snakemake 7.21's built-in executor (--slurm; no plugin needed):
#
#   snakemake --profile workflow/profiles/slurm --configfile config/paper.yaml \
#             --default-resources slurm_account=ACCOUNT slurm_partition=PARTITION
#
# (a --default-resources on the command line replaces the list below, so repeat runtime and mem_mb
# there if you give it.) build_solver and scene run on the submitting node (localrules); every other
# job is one sbatch job with --cpus-per-task = its threads (solver.threads in the config).
slurm: true
jobs: 200                 # jobs queued at once; a run's ten sets are serial by construction
latency-wait: 120         # shared file systems show a finished job's files late
rerun-incomplete: true
keep-going: true          # a failed run does not stop the others
printshellcmds: true
default-resources:
  - runtime=30            # minutes
  - mem_mb=2000
# Minutes per job at the paper's protocol (config/paper.yaml, ~1 ms per step for 18 860 grains on one
# core, dt = 1e-4): a set is 2e6 steps ~ 35 min; fill and equilibrate are bounded by their max_time
# (200 time units = 2e6 steps). Raise these for slower nodes or lower solver.threads.
set-resources:
  - fill:runtime=120
  - equilibrate:runtime=120
  - sample:runtime=90
  - snapshot:runtime=30
  - coarse_grain:runtime=20
  - combine_sets:mem_mb=8000
