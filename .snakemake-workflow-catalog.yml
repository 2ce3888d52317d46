# The snakemake-workflows catalog's description of this workflow (its conventions: a top-level Snakefile,
# config/ with a README, a schema for the config).
usage:
  mandatory-flags:
    desc: >-
      Give the cores, e.g. `snakemake -c2`. Without --configfile the default run (config/config.yaml) is
      made; `--configfile config/ci.yaml` runs the whole DAG on tiny silos in minutes. The solver is
      built by the DAG itself (CMake, Debian's packages: bash .ci/install-deps.sh).
    flags: "-c2"
  software-stack-deployment:
    conda: false
    singularity: false
    singularity+conda: false
  report: true
