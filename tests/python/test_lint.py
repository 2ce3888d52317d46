"""The lint check's comparison (analysis/lint.py): a finding is new unless a row justifies it, a row is
gone when it justifies none, and a row's rule name may be a pattern."""
from analysis.lint import FINDINGS, compare

CONDA = FINDINGS["conda"]


def test_rows_and_patterns_against_findings():
    found = {("rule fill", CONDA), ("rule figure_fig1", CONDA), ("rule figure_fig6", CONDA), ("rule extra", CONDA)}
    allowed = {("rule fill", CONDA), ("rule figure_*", CONDA), ("rule gone_rule", CONDA)}
    new, gone = compare(found, allowed)
    assert new == [("rule extra", CONDA)]
    assert gone == [("rule gone_rule", CONDA)]
    assert compare({("rule fill", "another finding")}, {("rule fill", CONDA)}) == (
        [("rule fill", "another finding")], [("rule fill", CONDA)])
