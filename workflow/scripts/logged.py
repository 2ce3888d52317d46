"""Run the script the rule names as its input `script` with the job's `snakemake` object, its output
and warnings going to the job's log (a `script:` of its own writes them to the terminal). The
script is an input, so a change of its content redoes the job; a touch or a checkout does not."""
import contextlib
import runpy
import sys

from analysis.h5md import SampleSetError

try:
    with open(snakemake.log[0], "w") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
        runpy.run_path(snakemake.input.script, init_globals={"snakemake": snakemake}, run_name="__main__")
except SampleSetError as e:   # a refused sample set: one line, not a traceback (docs/reliability.md)
    sys.exit(str(e))
