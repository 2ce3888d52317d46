"""Run one figure's own script (the rule's first code input) with the job's `snakemake` object,
its warnings going to the job's log.

Every figure rule names this one script, so that the rules can be made in a loop (a `script:` path
is evaluated again when the job runs, by then with the loop's last value), while each figure's code
stays in its own file, whose change redoes that figure alone."""
import contextlib
import runpy
import sys

from analysis.h5md import SampleSetError

try:
    with open(snakemake.log[0], "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
        runpy.run_path(snakemake.input.code[0], init_globals={"snakemake": snakemake}, run_name="__main__")
except SampleSetError as e:   # a refused sample set: one line, not a traceback (docs/reliability.md)
    sys.exit(str(e))
