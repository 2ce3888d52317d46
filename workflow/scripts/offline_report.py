#!/usr/bin/python3
"""The HTML report on a machine without internet access: the pipeline's REPORT.html.

Snakemake 7.21's `snakemake --report` downloads its JavaScript and styles while it writes the page, so
it needs internet access (and a page written without them shows nothing). Offline, read
results/<run>/REPORT.html instead: REPORT.md with its figures and tables in one file, made by pandoc
(the report_html rule, part of the default target). This command makes it (and what it needs, like
`snakemake report_html`) and, with --report FILE, copies it to FILE:

    /usr/bin/python3 workflow/scripts/offline_report.py [--report report.html] [other snakemake options]
"""
import argparse
import shutil
import subprocess
import sys
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[2]


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0], add_help=True)
    ap.add_argument("--report", help="copy REPORT.html here")
    ap.add_argument("--configfile", "--configfiles", dest="configfile")
    ap.add_argument("-d", "--directory", default=".")
    args, rest = ap.parse_known_args(argv)
    config = Path(args.configfile) if args.configfile else REPO / "config" / "config.yaml"
    run = yaml.safe_load(config.read_text())["run"]
    cmd = [sys.executable, "-m", "snakemake", "-s", str(REPO / "Snakefile"), "-d", args.directory, *rest]
    if args.configfile:
        cmd += ["--configfile", args.configfile]
    if not any(a in ("-c", "-j", "--cores", "--jobs") or a.startswith(("-c", "-j", "--cores=", "--jobs="))
               for a in rest):
        cmd.append("-c1")
    rc = subprocess.run([*cmd, "report_html"]).returncode
    page = Path(args.directory) / "results" / run / "REPORT.html"
    if rc == 0 and args.report and page.exists():
        shutil.copyfile(page, args.report)
        print(f"{args.report}: a copy of {page}")
    return rc


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
