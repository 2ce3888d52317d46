"""Analysis of the silo solver's output (H5MD sample sets, state files).

Modules:
  h5md       read sample sets, snapshots and state files written by build/bin/silo
  coarse     coarse-graining kernels (Heaviside box, Gaussian) and exit-plane profiles
  stats      statistics over sample sets (mean, standard error of the mean) and comparisons
  independence  are consecutive sample sets independent? (tau_int per frame, correlation of set means)
  tables     the tidy CSV tables: reading them, combining per-set tables into per-run tables
  scene      scene files (docs/scene.md) from the pipeline config
  config_check  what the config schema cannot say, and the solver's check of every scene, before any job
  claims     the seven claims of the paper, evaluated on the tidy tables
  symmetry   the symmetry finding: the set-up's former asymmetries, the old and new symmetry tests'
             false-alarm rates (Monte Carlo), the report's section
  power      the set length each claim's tests need to resolve (power analysis), and its CPU time
  accuracy   what accuracy costs, as a decision: the cheapest settings for a target uncertainty
  accuracy_cost  what accuracy costs, measured: each setting's error and CPU seconds, its figure
  studies    the scenes of the studies (main runs, LAMMPS cross-validation, accuracy-cost variants)
  figures    the report's figures, declared once (workflow/report/figures.yaml)
  paper      what the paper's figures show (the registry's `paper:` entries), checked, for the report
  report     REPORT.md, section by section
  lammps     the LAMMPS route: a scene as a deck, LAMMPS's output as sample sets, both engines compared
  steadiness  each run's outflow record from the opening through every set, Q in windows, the transient (MSER)
  plotstyle  shared figure style
  vtu        export of full snapshots to VTU + PVD (ParaView)
  mdanalysis  a sample set's snapshots as an MDAnalysis Universe, in one call

Only Debian's numpy, pandas, h5py, matplotlib and meshio are used.
"""
