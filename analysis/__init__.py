"""Analysis of the silo solver's output (H5MD sample sets, state files).

Modules:
  h5md       read sample sets, snapshots and state files written by build/bin/silo
  coarse     coarse-graining kernels (Heaviside box, Gaussian) and exit-plane profiles
  stats      statistics over sample sets (mean, standard error of the mean) and comparisons
  tables     the tidy CSV tables: reading them, combining per-set tables into per-run tables
  scene      scene files (docs/scene.md) from the pipeline config
  config_check  what the config schema cannot say, and the solver's check of every scene, before any job
  claims     the seven claims of the paper, evaluated on the tidy tables
  plotstyle  shared figure style
  vtu        export of full snapshots to VTU + PVD (ParaView)

Only Debian's numpy, pandas, h5py, matplotlib and meshio are used.
"""
