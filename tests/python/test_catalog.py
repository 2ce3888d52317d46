"""The snakemake-workflows catalog's conventions: a top-level Snakefile, config/README.md that names every
config file and every key group of the schema, and .snakemake-workflow-catalog.yml that parses with its
usage section."""
import re

import yaml

from conftest import REPO


def test_config_readme_names_every_config_and_every_key_group():
    text = (REPO / "config" / "README.md").read_text()
    for config in sorted((REPO / "config").glob("*.yaml")):
        assert f"`{config.name}`" in text, config.name
    schema = yaml.safe_load((REPO / "workflow/schemas/config.schema.yaml").read_text())
    groups = set(re.findall(r"^\| `([a-z_]+)` \|", text, re.M))
    assert set(schema["properties"]) <= groups, set(schema["properties"]) - groups


def test_catalog_file_and_top_level_snakefile():
    assert (REPO / "Snakefile").is_file()
    catalog = yaml.safe_load((REPO / ".snakemake-workflow-catalog.yml").read_text())
    assert catalog["usage"]["mandatory-flags"]["flags"] and catalog["usage"]["mandatory-flags"]["desc"]
    assert catalog["usage"]["software-stack-deployment"] == {"conda": False, "singularity": False,
                                                             "singularity+conda": False}
