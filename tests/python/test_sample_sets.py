"""One checked reader for sample sets (issue 21, item 1): a corrupt set is refused by analysis/h5md.py's
SampleSet in one line naming the file, the dataset and the first bad row; the coarse-graining script
prints that line, exits 1 and writes no table; an empty bin stays an empty bin (NaN velocity, weight 0),
distinct from corruption; a run's mean over sets never silently drops a set (n_sets is what it is over)."""
import math
import re
import shutil
import subprocess
import sys

import h5py
import numpy as np
import pandas as pd
import pytest

from analysis import vtu
from analysis.coarse import Kernel, coarse_grain_set
from analysis.h5md import SampleSet, SampleSetError
from analysis.steadiness import read_set
from analysis.tables import combine_runs, incomplete_sets
from conftest import REPO
from synth import FallingColumns, write_set

SCRIPT = REPO / "workflow" / "scripts" / "coarse_grain.py"
CG = ["--kernel", "heaviside", "--width", "1", "--spacing", "1", "--x-range", "1", "--gaussian-cutoff", "3"]
KERNEL = Kernel("heaviside", 1.0)


@pytest.fixture
def good(tmp_path):
    """One set of grains falling through the exit region (20 frames, a few grains per frame)."""
    return FallingColumns(n=30).write_sets(tmp_path, sets=1, frames=20)[0]


def grain_slot(path, frame):
    """The first slot of `frame` that holds a grain, and that grain's id."""
    with h5py.File(path, "r") as f:
        ids = f["particles/exit/id/value"][frame]
    slot = int(np.nonzero(ids >= 0)[0][0])
    return slot, int(ids[slot])


def poke(path, dataset, index, value):
    with h5py.File(path, "r+") as f:
        f[dataset][index] = value


def coarse_grain(tmp_path, frames):
    """The rule's command (workflow/rules/analysis.smk): (exit status, stderr lines, outputs left)."""
    out = {name: tmp_path / f"set=0.{name}.csv" for name in ("profile", "scalars", "series")}
    r = subprocess.run([sys.executable, str(SCRIPT), str(frames), str(out["profile"]), str(out["scalars"]),
                        "--series", str(out["series"]), "--walls", "smooth", "--h-o", "none", "--set", "0", "--fill", "0", *CG],
                       capture_output=True, text=True, timeout=120)
    lines = [line for line in r.stderr.splitlines() if line.strip()]
    return r.returncode, lines, r.stdout, [p.name for p in out.values() if p.exists()]


def assert_refused(tmp_path, frames, message):
    """The reader's message, and the script's: one line, exit 1, no table."""
    with pytest.raises(SampleSetError) as e:
        coarse_grain_set(frames, KERNEL, 1.0, 1.0)
    assert str(e.value) == message
    rc, lines, _, left = coarse_grain(tmp_path, frames)
    assert (rc, lines, left) == (1, [f"coarse_grain.py: {message}"], [])


# ----------------------------------------------------------------------- values in a slot with a grain

@pytest.mark.parametrize("dataset, component, value, expected", [
    ("velocity", 1, math.nan, "finite values"),
    ("velocity", 0, math.inf, "finite values"),
    ("position", 0, math.nan, "finite values"),
    ("position", 1, -math.inf, "finite values"),
    ("diameter", None, math.inf, "a finite positive diameter"),
    ("diameter", None, math.nan, "a finite positive diameter"),
    ("diameter", None, 0.0, "a finite positive diameter"),
])
def test_a_non_finite_value_of_a_grain_is_refused_naming_dataset_and_row(tmp_path, good, dataset, component,
                                                                         value, expected):
    frame = 7
    slot, grain = grain_slot(good, frame)
    index = (frame, slot) if component is None else (frame, slot, component)
    poke(good, f"particles/exit/{dataset}/value", index, value)
    with h5py.File(good, "r") as f:
        row = f[f"particles/exit/{dataset}/value"][frame, slot]
        step = int(f["observables/outflow_mass/step"][frame])
    shown = repr(float(row)) if component is None else "[" + ", ".join(repr(float(x)) for x in row) + "]"
    assert_refused(tmp_path, good, f"{good}: particles/exit/{dataset}/value: row {frame} (step {step}), slot "
                                   f"{slot} (grain {grain}) is {shown}, expected {expected} in every slot "
                                   "that holds a grain")


def test_the_first_bad_row_is_named_across_chunks(tmp_path, good):
    """Two bad rows in different chunks of frames: the first one is named, whatever the chunk size."""
    for frame in (13, 17):
        slot, _ = grain_slot(good, frame)
        poke(good, "particles/exit/velocity/value", (frame, slot, 1), math.nan)
    for chunk in (1, 3, 5, 2000):
        with pytest.raises(SampleSetError, match=r"velocity/value: row 13 "):
            list(SampleSet(good).exit_chunks(chunk))


def test_nan_in_an_empty_slot_is_no_grain(tmp_path):
    """The solver writes NaN into the slots past a frame's grains (docs/output-format.md): not corruption."""
    path = FallingColumns(n=30).write_sets(tmp_path, sets=1, frames=20)[0]
    with h5py.File(path, "r") as f:
        ids = f["particles/exit/id/value"][()]
        assert np.isnan(f["particles/exit/velocity/value"][()][ids < 0]).all() and (ids < 0).any()
    coarse_grain_set(path, KERNEL, 1.0, 1.0)


# ------------------------------------------------------------------------------ files, shapes, steps

def test_a_truncated_set_is_one_line_naming_the_file(tmp_path, good):
    data = open(good, "rb").read()
    cut = tmp_path / "cut.h5"
    cut.write_bytes(data[: len(data) * 2 // 3])
    with pytest.raises(SampleSetError) as e:
        SampleSet(cut)
    assert str(e.value).startswith(f"{cut}: not a readable HDF5 file (truncated, or not a sample set): "
                                   "Unable to open file (truncated file")
    rc, lines, _, left = coarse_grain(tmp_path, cut)
    assert (rc, len(lines), left) == (1, 1, []) and lines[0] == f"coarse_grain.py: {e.value}"


def test_a_file_that_is_not_hdf5_is_one_line_naming_the_file(tmp_path):
    text = tmp_path / "set=0.h5"
    text.write_text("not an HDF5 file\n")
    message = (f"{text}: not a readable HDF5 file (truncated, or not a sample set): Unable to open file "
               "(file signature not found)")
    assert_refused(tmp_path, text, message)
    assert_refused(tmp_path, tmp_path / "absent.h5", f"{tmp_path / 'absent.h5'}: no such sample set")


def test_a_missing_dataset_is_named(tmp_path, good):
    with h5py.File(good, "r+") as f:
        del f["particles/exit/velocity"]
    assert_refused(tmp_path, good, f"{good}: particles/exit/velocity/step: missing (not a sample set as the "
                                   "solver writes it)")


def test_steps_that_do_not_increase_are_refused(tmp_path, good):
    with h5py.File(good, "r") as f:
        steps = f["observables/outflow_mass/step"][()]
    poke(good, "observables/outflow_mass/step", 5, steps[4])
    assert_refused(tmp_path, good, f"{good}: observables/outflow_mass/step: row 5 is step {steps[4]}, not after "
                                   f"row 4's {steps[4]} (steps must increase)")


def test_an_element_at_other_steps_is_refused(tmp_path, good):
    with h5py.File(good, "r") as f:
        steps = f["observables/outflow_mass/step"][()]
    poke(good, "particles/exit/diameter/step", 3, steps[3] + 1)
    assert_refused(tmp_path, good, f"{good}: particles/exit/diameter/step: row 3 is step {steps[3] + 1}, but "
                                   f"the frame's step is {steps[3]} (observables/outflow_mass/step)")


def test_a_non_finite_outflow_counter_or_time_is_refused(tmp_path, good):
    poke(good, "observables/outflow_mass/value", 4, math.nan)
    assert_refused(tmp_path, good, f"{good}: observables/outflow_mass/value: row 4 is nan, expected a finite mass")


def test_a_non_finite_parameter_is_refused(tmp_path, good):
    with h5py.File(good, "r+") as f:
        f["parameters"].attrs["thickness"] = math.inf
    assert_refused(tmp_path, good, f"{good}: parameters/thickness: inf, expected a finite positive number")


def test_paired_datasets_of_unequal_length_are_refused(tmp_path):
    """An observable with a frame fewer than the exit group (a file not as the solver writes it)."""
    col = FallingColumns(n=30)
    path = col.write_sets(tmp_path, sets=1, frames=20)[0]
    with h5py.File(path, "r+") as f:
        g = f["observables/exit_count"]
        for part in ("step", "time", "value"):
            data = g[part][:-1]
            del g[part]
            g[part] = data
    assert_refused(tmp_path, path, f"{path}: observables/exit_count/step: 19 rows, expected 20 (one per frame)")


def test_an_exit_count_that_disagrees_with_the_slots_is_refused(tmp_path, good):
    with h5py.File(good, "r") as f:
        n = int(f["observables/exit_count/value"][2])
    poke(good, "observables/exit_count/value", 2, n + 1)
    assert_refused(tmp_path, good, f"{good}: particles/exit/id/value: row 2 holds {n} grains, but "
                                   f"observables/exit_count says {n + 1}")


# --------------------------------------------------------------------- the other consumers of the reader

def snapshot_set(path, bad=None):
    rng = np.random.default_rng(3)
    pos, vel = rng.uniform(-3, 3, (2, 5, 3)), rng.normal(size=(2, 5, 3))
    dia = np.ones(5)
    if bad:
        {"position": pos, "velocity": vel, "diameter": dia}[bad][..., 1] = math.nan
    frame = (pos[0, :2], vel[0, :2], dia[:2])
    write_set(path, [frame, frame], [10, 20], [0.1, 0.2], [0.0, 0.1],
              snapshots=(pos, vel, dia, np.array([10, 20]), np.array([0.1, 0.2])),
              obstacle=(np.array([[0.0, 6.0, 0.6], [1.0, 6.0, 0.6]]), np.array([1.0, 1.0])))
    return path


@pytest.mark.parametrize("bad, message", [
    ("velocity", "particles/all/velocity/value (snapshot 0, rows are grains): row 0 is [{v}], expected finite values"),
    ("diameter", "particles/all/diameter (snapshot 0, rows are grains): row 1 is nan, expected a finite positive diameter"),
])
def test_snapshots_are_checked_for_the_vtu_export_and_fig1(tmp_path, bad, message):
    path = snapshot_set(tmp_path / "snap.h5", bad)
    with h5py.File(path, "r") as f:
        v = ", ".join(repr(float(x)) for x in f["particles/all/velocity/value"][0, 0])
    with pytest.raises(SampleSetError) as e:
        vtu.export_set(path, tmp_path / "vtu")
    assert str(e.value) == f"{path}: " + message.format(v=v)
    assert not list((tmp_path / "vtu").glob("*.vtu"))
    written = {p.name for p in vtu.export_set(snapshot_set(tmp_path / "ok.h5"), tmp_path / "ok")}
    assert {"frame_0000.vtu", "frame_0001.vtu", "run.pvd"} <= written   # the same set, its values finite


def test_the_obstacle_is_checked(tmp_path):
    path = snapshot_set(tmp_path / "snap.h5")
    poke(path, "particles/obstacle/position", (1, 0), math.inf)
    with pytest.raises(SampleSetError) as e:
        SampleSet(path).obstacle()
    assert str(e.value) == f"{path}: particles/obstacle/position: row 1 is [inf, 6.0, 0.6], expected finite values"


def test_steadiness_reads_through_the_checked_reader(tmp_path, good):
    poke(good, "observables/outflow_mass/time", 3, math.nan)
    with pytest.raises(SampleSetError, match=r"observables/outflow_mass/time: row 3 is nan, expected a finite time"):
        read_set(good)


# --------------------------------------------------------------------------------------- empty bins

def test_an_empty_central_bin_is_reported_empty_not_corrupt(tmp_path):
    """No grain ever in the central bin: v_c is NaN with weight 0, phi_c is 0, the job succeeds and
    says so; corruption is never taken for this (the tests above)."""
    pos = np.array([[-2.2, 0.1, 0.6], [2.2, -0.2, 0.6]])   # outside the central bin |x| < 0.5
    frame = (pos, np.tile([0.0, -1.0, 0.0], (2, 1)), np.ones(2))
    path = tmp_path / "empty.h5"
    write_set(path, [frame] * 4, [10, 20, 30, 40], [0.1, 0.2, 0.3, 0.4], [0.0, 0.1, 0.2, 0.3])
    profile, scalars, _ = coarse_grain_set(path, KERNEL, 1.0, 1.0)
    centre = profile.centre_index()
    assert math.isnan(scalars["v_c"]) and scalars["phi_c"] == 0.0 and profile.weight[centre] == 0.0
    assert np.isfinite(profile.v_y[np.abs(profile.x) == 2.0]).all()   # the bins of the two grains
    rc, lines, out, left = coarse_grain(tmp_path, path)
    assert rc == 0 and lines == [] and out.strip().endswith("(no grain in the central bin)"), out
    assert sorted(left) == ["set=0.profile.csv", "set=0.scalars.csv", "set=0.series.csv"]
    assert math.isnan(pd.read_csv(tmp_path / "set=0.scalars.csv")["v_c"].iloc[0])


# ------------------------------------------------------------------------------ a run's mean over sets

def run_sets(v_c):
    """Per-set scalars of two runs (rough none and rough 3), Q = 1..n."""
    rows = []
    for h_o in ("none", "3"):
        for k, v in enumerate(v_c if h_o == "3" else [-2.0] * len(v_c)):
            rows.append({"walls": "rough", "h_o_label": h_o, "h_o": math.nan if h_o == "none" else 3.0, "set": k,
                         "Q": 1.0 + k, "Q_profile": 1.0 + k, "v_c": v, "phi_c": 0.5, "phi_mean": 0.5})
    return pd.DataFrame(rows)


def test_a_set_without_a_scalar_is_left_out_of_its_run_and_counted():
    """The set whose central bin stayed empty is left out of every column of its run (as the claims'
    jackknife leaves it out, analysis/inference.py), n_sets says how many sets the means are over, and
    the set is named."""
    sets = run_sets([-1.0, -2.0, math.nan, -3.0])
    row = combine_runs(sets).set_index("h_o_label").loc["3"]
    assert row.n_sets == 3
    assert row.Q == pytest.approx(np.mean([1.0, 2.0, 4.0]))          # not 2.5: set 2 is out of Q too
    assert row.v_c == pytest.approx(-2.0)
    assert row.Q_sem == pytest.approx(np.std([1.0, 2.0, 4.0], ddof=1) / math.sqrt(3))
    assert row.Q_slope == pytest.approx(1.0)                           # the drift over every set's Q
    assert incomplete_sets(sets) == ["walls=rough h_o=3: set 2 left out of the run's means (no v_c: no grain "
                                     "in the central bin)"]
    full = combine_runs(run_sets([-1.0, -2.0, -2.5, -3.0])).set_index("h_o_label").loc["3"]
    assert full.n_sets == 4 and full.Q == pytest.approx(2.5)


def test_a_run_without_a_complete_set_keeps_its_row_with_n_sets_zero():
    runs = combine_runs(run_sets([math.nan, math.nan, math.nan])).set_index("h_o_label")
    assert list(runs.index) == ["3", "none"]
    assert runs.loc["3", "n_sets"] == 0 and math.isnan(runs.loc["3", "Q"]) and runs.loc["none", "n_sets"] == 3


# ----------------------------------------------------------------------------------- cost of checking

def test_the_checks_read_each_chunk_once(tmp_path, good, monkeypatch):
    """The finite checks run on the rows exit_chunks already holds: each value dataset is read once per
    chunk, no second pass over the file."""
    reads = []
    original = h5py.Dataset.__getitem__

    def counting(self, key):
        if self.name.startswith("/particles/exit/") and self.name.endswith("/value"):
            reads.append(self.name)
        return original(self, key)

    s = SampleSet(good)
    monkeypatch.setattr(h5py.Dataset, "__getitem__", counting)
    chunks = list(s.exit_chunks(chunk_frames=5))
    assert len(chunks) == 4 and len(reads) == 4 * 4   # position, velocity, diameter, id per chunk
    shutil.rmtree(tmp_path, ignore_errors=True)


# ------------------------------------------------------------------------------ through Snakemake

@pytest.mark.parametrize("corrupt", [False, True])
def test_the_coarse_grain_rule_through_snakemake(tmp_path, corrupt):
    """The real rule (workflow/rules/analysis.smk) on a set placed where the DAG puts it, the rules
    upstream not allowed to run: a corrupt set fails the job with the one line in its log and no
    table left; a good one makes the three tables."""
    work = tmp_path / "work"
    folder = re.search(r'^RUN_DIR = "(\w+)=', (REPO / "workflow/rules/common.smk").read_text(), re.M).group(1)
    run_dir = f"{folder}=smooth/h_o=none"   # walls=..., or system=... after the rename (issue 22)
    frames = work / f"results/ci/frames/{run_dir}/set=0.h5"
    frames.parent.mkdir(parents=True)
    shutil.move(FallingColumns(n=30).write_sets(tmp_path, sets=1, frames=20)[0], frames)
    if corrupt:
        slot, _ = grain_slot(frames, 7)
        poke(frames, "particles/exit/velocity/value", (7, slot, 1), math.nan)
    target = f"results/ci/cg/{run_dir}/set=0.scalars.csv"
    r = subprocess.run([sys.executable, "-m", "snakemake", target, "-c1", "-s", str(REPO / "Snakefile"),
                        "--configfile", str(REPO / "config/ci.yaml"), "-d", str(work), "--allowed-rules",
                        "coarse_grain"], capture_output=True, text=True, timeout=300)
    made = sorted(p.name for p in (work / f"results/ci/cg/{run_dir}").glob("*")) if (work / "results/ci/cg").exists() else []
    if not corrupt:
        assert r.returncode == 0, r.stdout + r.stderr
        assert made == ["set=0.profile.csv", "set=0.scalars.csv", "set=0.series.csv"]
        return
    assert r.returncode == 1 and "Error in rule coarse_grain" in r.stderr, r.stdout + r.stderr
    log = (work / f"logs/ci/coarse_grain/{run_dir}/set=0.log").read_text().splitlines()
    assert log == [f"coarse_grain.py: results/ci/frames/{run_dir}/set=0.h5: particles/exit/velocity/value: row 7 "
                   f"(step 4000), slot {slot} (grain {slot}) is [0.0, nan, 0.0], expected finite values in every "
                   "slot that holds a grain"]
    assert made == []


@pytest.mark.parametrize("runner", ["logged.py", "figure.py"])
def test_the_script_runners_print_a_refused_set_as_one_line(tmp_path, good, runner):
    """The generic runners of `script:` rules (steadiness and the report through logged.py, the figures
    through figure.py) end on a SampleSetError with its line and exit status 1, not a traceback."""
    poke(good, "observables/outflow_mass/value", 2, math.inf)
    script = tmp_path / "reads_a_set.py"
    script.write_text(f"from analysis.h5md import SampleSet\nSampleSet({str(good)!r})\n")
    driver = tmp_path / "driver.py"
    driver.write_text(
        "import runpy, sys\nfrom types import SimpleNamespace\n"
        f"s = SimpleNamespace(log=[{str(tmp_path / 'job.log')!r}], input=SimpleNamespace(script={str(script)!r}, "
        f"code=[{str(script)!r}]))\n"
        f"runpy.run_path({str(REPO / 'workflow/scripts' / runner)!r}, init_globals={{'snakemake': s}}, "
        "run_name='__main__')\n")
    r = subprocess.run([sys.executable, str(driver)], capture_output=True, text=True, timeout=120,
                       env={"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin"})
    assert r.returncode == 1
    assert r.stderr.splitlines() == [f"{good}: observables/outflow_mass/value: row 2 is inf, expected a finite mass"]


def test_a_negative_grain_id_is_refused(tmp_path, good):
    with h5py.File(good, "r+") as f:   # the solver's files: fill value -1 on the dataset, so -5 is a bad id
        data = f["particles/exit/id/value"][()]
        del f["particles/exit/id/value"]
        f["particles/exit/id"].create_dataset("value", data=data, fillvalue=np.int64(-1))
    slot, _ = grain_slot(good, 6)
    poke(good, "particles/exit/id/value", (6, slot), -5)
    assert_refused(tmp_path, good, f"{good}: particles/exit/id/value: row 6, slot {slot} is -5, "
                                   "expected a grain id >= 0 or the fill value")
