"""Write one scene file (docs/scene.md); the scene itself is built in analysis.scene from the config."""
from pathlib import Path

from analysis.scene import dump_scene

Path(snakemake.output[0]).write_text(dump_scene(snakemake.params.scene))
