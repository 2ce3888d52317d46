"""Snakemake script of rule claim3_study: claim 3 at every placement of the smooth role, in a Holm family of
its own (analysis/claim3_study.py; config report.claim3_study):
  claim3.csv          one row per placement: Q, Q_n, 1 - Q/Q_n with the claims' errors
  claim3_tests.csv    the study's tests (claim 3 at 25 d, Q back at Q_n above it, the deficit shrinking)
  claim3_engines.csv  each engine's deficit from the LAMMPS route's table, where it ran
  claim3.md           REPORT.md's section"""
from analysis.claim3_study import write

sm = snakemake  # noqa: F821
write(dict(sm.output), dict(sm.input), sm.params.claims, sm.params.smooth)
open(sm.log[0], "w").write(open(sm.output.md).read())
