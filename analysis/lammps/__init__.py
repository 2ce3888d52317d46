"""The LAMMPS route (docs/lammps.md): a scene and state as a LAMMPS deck (deck, export), LAMMPS's
output as our sample sets (convert), a whole run through `lmp` (run), and both engines compared (compare).
Each command-line module runs as `python3 -m analysis.lammps.<module> --help`."""
