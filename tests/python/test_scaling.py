"""bench/scaling.sh's table (analysis/scaling.py): the best repeat per size and thread count, refusals."""
import pandas as pd
import pytest

from analysis import scaling


def _table(tmp_path, rows, columns=scaling.COLUMNS):
    path = tmp_path / "scaling.csv"
    pd.DataFrame(rows, columns=list(columns)).to_csv(path, index=False)
    return path


def test_the_fastest_repeat_is_kept_per_size_and_threads(tmp_path):
    path = _table(tmp_path, [(2400, 1, 52.7, 2500), (2400, 1, 52.2, 2530), (2400, 2, 28.9, 2500),
                             (997032, 1, 67.1, 644), (997032, 1, 63.8, 640)])
    t = scaling.read(path)
    assert list(zip(t.grains, t.threads)) == [(2400, 1), (997032, 1), (2400, 2)]
    assert list(t.ns_per_particle_step) == [52.2, 63.8, 28.9]
    assert list(t.bytes_per_grain) == [2530, 640, 2500]  # the fastest repeat's row, whole


def test_a_missing_column_names_the_file_and_the_column(tmp_path):
    path = _table(tmp_path, [(2400, 1, 52.7)], columns=scaling.COLUMNS[:3])
    with pytest.raises(ValueError, match=r"scaling\.csv: missing column\(s\) bytes_per_grain"):
        scaling.read(path)


def test_an_empty_table_is_refused(tmp_path):
    with pytest.raises(ValueError, match="no measurements"):
        scaling.read(_table(tmp_path, []))


def test_the_figure_is_written(tmp_path):
    out = tmp_path / "scaling.png"
    scaling.plot(scaling.read(_table(tmp_path, [(2400, 1, 52.2, 2530), (18860, 1, 55.4, 918)])), out)
    assert out.stat().st_size > 10_000  # a drawn figure, not an empty file
