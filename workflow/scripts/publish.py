"""The publish rule (workflow/rules/publish.smk): copy REPORT.md, the figures (PNG) and the tables (CSV)
of a run into the config's report.publish folder, in results/<run>/'s layout so the report's links work
there. The report gets a first line saying what it is a copy of; its links to what stays in results/
(the PDF beside each figure) are dropped."""
import re
import shutil
from pathlib import Path

params, log = snakemake.params, snakemake.log[0]
if not snakemake.output:
    raise SystemExit("config report.publish: empty, so there is no folder to publish into "
                     "(the default config publishes into docs/reproduction)")
with open(log, "w") as f:
    for src, dst in zip(params.sources, map(Path, snakemake.output)):
        dst.parent.mkdir(parents=True, exist_ok=True)
        if dst.name == "REPORT.md":
            text = re.sub(r" \(also as \[PDF\]\([^)]*\.pdf\)\)", "", Path(src).read_text())
            dst.write_text(f"> {params.note}\n\n{text}")
        else:
            shutil.copyfile(src, dst)
        print(f"{src} -> {dst}", file=f)
