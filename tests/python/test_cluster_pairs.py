"""analysis.cluster_pairs on arrangements whose lists and clusters are known by hand (issue 19, item 2)."""
import h5py
import numpy as np
import pytest

from analysis import cluster_pairs as cp


def chain(n, spacing=0.95, y=5.0):
    """n grains of radius 0.5 on a line along x, `spacing` apart: each touches its two neighbours only."""
    position = np.c_[spacing * np.arange(n) - 8.0, np.full(n, y), np.full(n, 0.6)]
    return position, np.full(n, 0.5)


def test_a_chain_lists_its_neighbours_and_no_further_grain():
    position, radius = chain(16)
    i, j, touching = cp.listed_pairs(position, radius, skin=0.2, y_lo=0.0, y_hi=20.0)
    assert sorted(zip(i.tolist(), j.tolist())) == [(k, k + 1) for k in range(15)]  # 1.9 apart is beyond 1.2
    assert touching.all()
    # a skin wide enough for the second neighbours lists them, apart
    i, j, touching = cp.listed_pairs(position, radius, skin=1.0, y_lo=0.0, y_hi=20.0)
    assert len(i) == 15 + 14 and touching.sum() == 15


def test_the_list_wraps_the_periodic_height():
    position = np.array([[0.0, 0.1, 0.6], [0.0, 19.95, 0.6], [3.0, 10.0, 0.6]])
    i, j, touching = cp.listed_pairs(position, np.full(3, 0.5), skin=0.2, y_lo=0.0, y_hi=20.0)
    assert list(zip(i, j)) == [(0, 1)] and touching.all()  # 0.15 apart across the period


def test_memory_order_is_by_cell_then_id():
    # cells of 2 over x in [-4, 4) and y in [0, 4): two rows of four cells
    position = np.array([[3.0, 3.0, 0], [-3.0, 1.0, 0], [-3.5, 1.5, 0], [1.0, 1.0, 0], [-3.0, 3.0, 0]])
    rank = cp.cell_rank(position, np.array([0, 1, 2, 3, 4]), -4.0, 4.0, 0.0, 4.0, cutoff=2.0)
    # cell (row 0, col 0) holds ids 1 and 2, then (0, 2) id 3, then (1, 0) id 4, then (1, 3) id 0
    assert rank.tolist() == [4, 0, 1, 2, 3]


def test_a_chain_in_clusters_of_four_runs_its_own_and_the_next_clusters_lanes():
    position, radius = chain(16)
    i, j, touching = cp.listed_pairs(position, radius, skin=0.2, y_lo=0.0, y_hi=20.0)
    r = cp.cluster_lanes(np.arange(16), i, j, touching, size=4)
    # 4 clusters against themselves (6 pairs each) and 3 against the next (16 lanes each): 72 lanes
    assert r["lanes_per_grain"] == pytest.approx(72 / 16)
    assert r["cluster_pairs_per_cluster"] == pytest.approx(7 / 4)
    assert r["listed_share"] == pytest.approx(15 / 72) and r["touching_share"] == pytest.approx(15 / 72)
    # clusters of one are the list itself
    assert cp.cluster_lanes(np.arange(16), i, j, touching, size=1)["listed_share"] == pytest.approx(1.0)


def test_a_state_is_read_with_its_scene_and_a_bad_one_refused(tmp_path):
    position, radius = chain(16)
    scene = ("grains: {diameter_max: 1.0}\nintegration: {skin: 0.2}\nsilo: {width: 20}\n"
             "recirculation: {exit_y: 0, top_y: 20}\n")
    path = tmp_path / "state.h5"
    with h5py.File(path, "w") as f:
        f["grains/position"], f["grains/diameter"], f["grains/id"] = position, 2 * radius, np.arange(16)
        f["scene"] = np.bytes_(scene)
    r = cp.from_state(path, sizes=(4,))
    assert r["listed_per_grain"] == pytest.approx(15 / 16)
    assert r["clusters"][0]["lanes_per_grain"] == pytest.approx(72 / 16)
    with h5py.File(tmp_path / "bare.h5", "w") as f:
        f["x"] = 1
    with pytest.raises(ValueError, match="bare.h5: not a solver state"):
        cp.from_state(tmp_path / "bare.h5")
    assert cp.main([str(tmp_path / "bare.h5")]) == 2
    with h5py.File(tmp_path / "empty.h5", "w") as f:
        f["grains/position"], f["grains/diameter"], f["grains/id"] = np.zeros((0, 3)), np.zeros(0), np.zeros(0, int)
        f["scene"] = np.bytes_(scene)
    with pytest.raises(ValueError, match="empty.h5: .* at least one \\(they hold 0, 0, 0\\)"):
        cp.from_state(tmp_path / "empty.h5")
