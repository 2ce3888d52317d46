"""The accuracy-cost table's pieces (analysis/accuracy_cost.py) against numbers: which frames the analysis
knobs keep, and one name table for the knobs (analysis/accuracy.py KNOBS) for the figures and the report."""
import numpy as np

from analysis.accuracy import KNOBS, SIMULATED_KNOBS, knob_name
from analysis.accuracy_cost import analysis_keeps


def test_frames_knob_keeps_the_first_fraction_and_interval_every_mth():
    keeps = {(k, v): keep for k, v, keep in analysis_keeps({"frames": [0.25, 0.01], "interval": [3]})}
    i = np.arange(20)
    assert keeps[("frames", "0.25")](i, 20).nonzero()[0].tolist() == [0, 1, 2, 3, 4]
    assert keeps[("frames", "0.01")](i, 20).nonzero()[0].tolist() == [0]          # never no frame
    assert keeps[("interval", "3")](i, 20).nonzero()[0].tolist() == [2, 5, 8, 11, 14, 17]   # ends on the m-th


def test_every_knob_has_its_three_names():
    assert set(KNOBS) == {*SIMULATED_KNOBS, "frames", "interval", "w"}
    assert knob_name("k_n") == "k_n (dt scaled)" and knob_name("k_n", "legend") == "stiffness k_n (dt scaled)"
    assert knob_name("fill", "text") == "fill (fraction of the grains)"
    assert knob_name("skin", "text") == "skin"
