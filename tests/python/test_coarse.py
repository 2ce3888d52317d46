"""Coarse graining against cases with known answers (synthetic H5MD sample sets)."""
import math

import numpy as np
import pytest

from analysis.coarse import Kernel, bin_centres, check_support, coarse_grain_set
from analysis.h5md import SampleSet
from analysis.stats import mean_sem
from synth import PARAMS, FallingColumns, lattice, write_set

THICKNESS = PARAMS["thickness"]


def static_set(path, pos, dia, frames=3, velocity=(0.0, 0.0, 0.0)):
    vel = np.tile(velocity, (len(dia), 1))
    times = 0.1 * np.arange(1, frames + 1)
    write_set(path, [(pos, vel, dia)] * frames, np.arange(1, frames + 1) * 1000, times, np.zeros(frames))


def test_bin_centres_have_one_bin_at_the_outlet_centre():
    c = bin_centres(aperture=10, spacing=1.0, x_range=1.0)
    assert len(c) == 11 and c[5] == 0.0 and c[0] == -5.0 and c[-1] == 5.0


@pytest.mark.parametrize("kernel,rel", [("heaviside", 1e-12), ("gaussian", 2e-3)])
def test_uniform_lattice_gives_its_solid_fraction(tmp_path, kernel, rel):
    spacing, d = 0.5, 0.4
    pos, dia = lattice(spacing, d, x_half=5.0, y_half=2.0, z=THICKNESS / 2)
    static_set(tmp_path / "lattice.h5", pos, dia)
    profile, scalars, _ = coarse_grain_set(tmp_path / "lattice.h5", Kernel(kernel, 1.0), 1.0, 1.0)
    expected = (math.pi * d**3 / 6) / (spacing * spacing * THICKNESS)
    np.testing.assert_allclose(profile.phi, expected, rtol=rel)
    assert scalars["phi_c"] == pytest.approx(expected, rel=rel)


@pytest.mark.parametrize("kernel", ["heaviside", "gaussian"])
def test_rigid_translation_gives_its_velocity(tmp_path, kernel):
    rng = np.random.default_rng(3)
    n = 400
    pos = np.column_stack([rng.uniform(-5, 5, n), rng.uniform(-2, 2, n), rng.uniform(0.45, 0.75, n)])
    dia = rng.uniform(0.9, 1.1, n)
    static_set(tmp_path / "rigid.h5", pos, dia, velocity=(0.3, -1.7, 0.05))
    profile, scalars, _ = coarse_grain_set(tmp_path / "rigid.h5", Kernel(kernel, 1.0), 1.0, 1.0)
    np.testing.assert_allclose(profile.v_y, -1.7, rtol=1e-12)
    assert scalars["v_c"] == pytest.approx(-1.7)


@pytest.mark.parametrize("x_range", [1.0, 0.4])  # the integral covers the aperture whatever is shown
def test_flow_rate_from_profiles_matches_counted_flow_rate(tmp_path, x_range):
    columns = FallingColumns()
    paths = columns.write_sets(tmp_path)
    counted, integrated = [], []
    for p in paths:
        profile, scalars, _ = coarse_grain_set(p, Kernel("heaviside", 1.0), 1.0, x_range)
        assert np.max(np.abs(profile.x)) <= x_range * 3.0
        counted.append(scalars["Q"])
        integrated.append(scalars["Q_profile"])
    qc, sc, _ = mean_sem(counted)
    qi, si, _ = mean_sem(integrated)
    assert sc > 0 and si > 0
    # within the combined error bar (3 sigma), and both near the exact sum m v / L
    assert abs(qc - qi) < 3 * math.hypot(sc, si)
    exact = columns.exact_flow_rate()
    assert abs(qc - exact) < 3 * sc + 1e-9
    assert abs(qi - exact) < 3 * si + 1e-9


def test_counted_flow_rate_reads_the_set_start(tmp_path):
    columns = FallingColumns()
    paths = columns.write_sets(tmp_path, sets=2)
    s = SampleSet(paths[1])
    assert s.start_time == pytest.approx(SampleSet(paths[0]).end_time)
    expected = (columns.outflow(s.end_time) - columns.outflow(s.start_time)) / (s.end_time - s.start_time)
    assert s.flow_rate() == pytest.approx(expected)


def test_padding_rows_are_ignored(tmp_path):
    # frames with different grain counts: the writer pads with NaN rows and id = -1
    pos_a, d_a = lattice(0.5, 0.4, 5.0, 2.0, 0.6)
    pos_b, d_b = pos_a[:10], d_a[:10]
    zero = np.zeros((len(d_a), 3))
    write_set(tmp_path / "pad.h5", [(pos_a, zero, d_a), (pos_b, zero[:10], d_b)], [1, 2], [0.1, 0.2], [0, 0])
    profile, _, _ = coarse_grain_set(tmp_path / "pad.h5", Kernel("heaviside", 1.0), 1.0, 1.0)
    assert np.all(np.isfinite(profile.phi))


def test_kernel_reaching_beyond_the_exit_region_is_refused():
    centres = bin_centres(6, 1.0, 1.0)
    with pytest.raises(ValueError, match="half_height"):
        check_support(Kernel("gaussian", 2.0), centres, PARAMS)   # 3 sigma = 3 > 2
    with pytest.raises(ValueError, match="margin"):
        check_support(Kernel("heaviside", 1.0), bin_centres(6, 1.0, 2.0), PARAMS)


def test_unknown_kernel_and_bad_width_are_refused():
    with pytest.raises(ValueError, match="unknown kernel"):
        Kernel("box", 1.0)
    with pytest.raises(ValueError, match="positive"):
        Kernel("heaviside", -1.0)


def test_gaussian_kernel_integrates_to_one():
    k = Kernel("gaussian", 1.0)
    h = 0.01
    g = np.arange(-2, 2 + h / 2, h)
    X, Y = np.meshgrid(g, g)
    assert np.sum(k.weights(X, Y, THICKNESS)) * h * h * THICKNESS == pytest.approx(1.0, rel=2e-2)
