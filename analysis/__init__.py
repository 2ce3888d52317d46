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
  paper      what the paper's figures show (workflow/report/paper.yaml), checked, for the report
  steadiness  each run's outflow record from the opening through every set, Q in windows, the transient (MSER)
  plotstyle  shared figure style
  vtu        export of full snapshots to VTU + PVD (ParaView)

Only Debian's numpy, pandas, h5py, matplotlib and meshio are used.
"""
