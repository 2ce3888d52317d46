# SLURM profile for Snakemake 7.21's built-in executor (--slurm; no plugin needed):
#
#   snakemake --profile workflow/profiles/slurm --configfile config/paper.yaml \
#             --default-resources slurm_account=ACCOUNT slurm_partition=PARTITION
#
# Every rule declares its own mem_mb and runtime (minutes), computed from the config's sizes (grains,
# steps of each stage, frames) and the cost model in the config's optional `resources:` section
# (workflow/rules/common.smk, defaults in workflow/schemas/config.schema.yaml): no default-resources
# are needed here, so a --default-resources on the command line (which replaces this profile's
# list) loses nothing. build_solver, the scenes and the small tables run on the submitting node
# (localrules); every other job is one sbatch job with --cpus-per-task = its threads
# (solver.threads in the config).
slurm: true
jobs: 200                 # jobs queued at once; a run's sets are serial by construction
latency-wait: 120         # shared file systems show a finished job's files late
rerun-incomplete: true
keep-going: true          # a failed run does not stop the others
printshellcmds: true
