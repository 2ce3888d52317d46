#!/usr/bin/python3
"""`snakemake --report` on a machine without internet access.

Snakemake 7.21 downloads the report's JavaScript/CSS (tailwind, react, vega) and the licenses of the
packages it credits while it writes the report, and fails offline. This wrapper hands it empty text for
every remote resource, so that everything else (report() markers, captions, categories, the files
themselves) is built and checked; the HTML then lacks its scripts and styles. With network access use
plain `snakemake --report report.html`.

    /usr/bin/python3 workflow/scripts/offline_report.py --report report.html [other snakemake options]
"""
import sys

import snakemake
import snakemake.report
from snakemake.common import is_local_file
from snakemake.report.data import common, packages

_fetch = common.get_resource_as_string


def _offline(path_or_uri):
    return _fetch(path_or_uri) if is_local_file(path_or_uri) else ""


for module in (common, packages, snakemake.report):   # each imported the function by name
    module.get_resource_as_string = _offline

if __name__ == "__main__":
    sys.argv[0] = "snakemake"
    snakemake.main()
