"""bench/instructions.sh's reading of callgrind (analysis/instructions.py): passes summed, per particle-step, refusals."""
import pytest

from analysis import instructions

EVENTS = "Events shown:     Ir Dr Dw I1mr D1mr D1mw ILmr DLmr DLmw Bc Bcm Bi Bim\n"


def _line(ir, bcm, d1mr, dlmr, name):
    # Ir Dr Dw I1mr D1mr D1mw ILmr DLmr DLmw Bc Bcm Bi Bim, each with a share as callgrind_annotate prints it
    counts = [ir, 7, 7, 1, d1mr, 2, 1, dlmr, 3, 50, bcm, 4, 5]
    return "  ".join(f"{c:,} ({c % 97:.2f}%)" if c else ". " for c in counts) + f"  ???:{name} [/build/bin/silo]\n"


ANNOTATE = ("Profile data file 'x.callgrind' (creator: callgrind-3.19.0)\n" + EVENTS +
            "-" * 80 + "\n" +
            _line(10_000, 100, 40, 30, "silo::Simulation::step(long)") +
            _line(4_000, 10, 20, 15, "void silo::Simulation::pair_pass<silo::SpringDashpot, true>(unsigned long)") +
            _line(3_999, 10, 20, 15, "void silo::Simulation::pair_pass<silo::SpringDashpot, true>(unsigned long) [clone ._omp_fn.0]") +
            _line(3_000, 60, 10, 8, "void silo::Simulation::grain_pass<silo::SpringDashpot, true, true, true, true, true>(unsigned long)") +
            _line(1_200, 0, 5, 5, "bool silo::Simulation::kick_drift<true, true>()") +
            _line(30, 0, 0, 0, "void silo::Simulation::kick<true>()") +
            _line(500, 3, 1, 1, "silo::Simulation::rebuild()") +
            _line(9_000, 9, 9, 9, "silo::(anonymous namespace)::validate(silo::State const&)"))


def test_each_pass_is_its_functions_summed_without_their_openmp_bodies():
    sums = instructions.read(ANNOTATE)
    assert sums["pairs"]["Ir"] == 4_000  # the ._omp_fn body is inside the inclusive line already
    assert sums["integration"]["Ir"] == 1_230  # kick_drift and the last half-kick
    assert sums["visit"]["Bcm"] == 60
    assert set(sums) == {"step", "pairs", "visit", "integration", "rebuild"}  # validate is no pass


def test_per_particle_step_divides_and_adds_the_kinds_of_miss():
    rows = instructions.per_particle_step(instructions.read(ANNOTATE), 100)
    assert list(rows) == ["step", "pairs", "visit", "integration", "rebuild"]
    step = rows["step"]
    assert step["instructions"] == pytest.approx(100.0)
    assert step["branch_misses"] == pytest.approx((100 + 5) / 100)  # conditional and indirect
    assert step["L1_misses"] == pytest.approx((1 + 40 + 2) / 100)  # instruction, data read, data write
    assert step["L2_misses"] == pytest.approx((1 + 30 + 3) / 100)
    assert rows["integration"]["branch_misses"] == pytest.approx(2 * 5 / 100)  # a "." counts as zero


def test_a_run_without_the_simulated_caches_is_refused_by_name():
    with pytest.raises(ValueError, match=r"run\.annotate: events .*D1mr.* not recorded"):
        instructions.read("Events shown:     Ir\n 1,000 (100.0%)  ???:silo::Simulation::step(long)\n", "run.annotate")


def test_text_that_is_not_callgrind_annotate_is_refused():
    with pytest.raises(ValueError, match="no 'Events shown' line"):
        instructions.read("seconds=2.5 steps=2000\n")
    with pytest.raises(ValueError, match=r"no Simulation::step\(long\) line"):
        instructions.read(EVENTS + _line(5, 0, 0, 0, "main"))
    with pytest.raises(ValueError, match="3 counts for 13 events"):
        instructions.read(EVENTS + " 1 (1%)  2 (2%)  3 (3%)  ???:silo::Simulation::step(long)\n")
    with pytest.raises(ValueError, match="particle-steps must be positive"):
        instructions.per_particle_step(instructions.read(ANNOTATE), 0)


def test_the_command_prints_a_line_a_pass(tmp_path, capsys):
    path = tmp_path / "x.annotate"
    path.write_text(ANNOTATE)
    assert instructions.main([str(path), "--scene", "s", "--particle-steps", "10"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == ("instructions: scene=s pass=step per_particle_step=1000.0 branch_misses=10.50 "
                      "L1_misses=4.30 L2_misses=3.40")
    assert len(out) == 5
    assert instructions.main([str(tmp_path / "missing"), "--scene", "s", "--particle-steps", "10"]) == 2
