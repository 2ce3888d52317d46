"""Would a cluster-pair layout pay here? (issue 19, item 2) The lanes it would evaluate, from a state.

    /usr/bin/python3 -m analysis.cluster_pairs STATE.h5 [--sizes 2 4 8]

Molecular-dynamics codes (GROMACS's cluster pairs, LAMMPS's KOKKOS/INTEL neighbour bins) share loads
between pairs by evaluating clusters of C grains against clusters of C grains on vector lanes, every
lane of a listed cluster pair, with no gathers. That pays where a grain has hundreds of neighbours.
Here a grain has 2.6 listed partners (half list), so the question is how many of a cluster pair's lanes
are listed pairs at all. Clusters are C grains consecutive in the solver's memory order (sorted by
neighbour cell, then id: neighbour.cpp's sort_order, with CellGrid's cells), and a cluster pair is
counted when at least one of its grain pairs is listed (the fewest lanes any such layout could run).
One line a cluster size: cluster pairs a cluster, lane pairs a grain, and the share of lanes that are
listed or touching pairs.
"""
from __future__ import annotations

import argparse
import sys

import h5py
import numpy as np
import yaml
from scipy.spatial import cKDTree


def listed_pairs(position, radius, skin, y_lo, y_hi):
    """The solver's half list: every pair closer than R_i + R_j + skin, periodic in y over [y_lo, y_hi).
    Returns (i, j, touching), i < j by index, touching where closer than R_i + R_j."""
    period = y_hi - y_lo
    p = np.array(position, dtype=float)
    # cKDTree wraps every axis it is given a box for: x and z get one far wider than the silo.
    shifted = np.c_[p[:, 0] - p[:, 0].min(), np.mod(p[:, 1] - y_lo, period), p[:, 2] - p[:, 2].min()]
    span = 4 * (np.ptp(p[:, [0, 2]], axis=0) + 2 * radius.max() + skin) + 1
    tree = cKDTree(shifted, boxsize=[span[0], period, span[1]])
    candidates = tree.query_pairs(2 * radius.max() + skin, output_type="ndarray")
    if len(candidates) == 0:
        return np.zeros(0, int), np.zeros(0, int), np.zeros(0, bool)
    i, j = candidates[:, 0], candidates[:, 1]
    r = shifted[i] - shifted[j]
    r[:, 1] -= period * np.round(r[:, 1] / period)
    dist = np.linalg.norm(r, axis=1)
    keep = dist < radius[i] + radius[j] + skin
    return i[keep], j[keep], (dist < radius[i] + radius[j])[keep]


def cell_rank(position, ids, x_lo, x_hi, y_lo, y_hi, cutoff):
    """Each grain's place in the solver's memory order: by cell (row-major, cells of at least `cutoff`),
    then by id (CellGrid and NeighbourList::sort_order)."""
    nx = max(1, int(np.floor((x_hi - x_lo) / cutoff)))
    ny = int(np.floor((y_hi - y_lo) / cutoff))
    cx = np.clip(np.floor((position[:, 0] - x_lo) / ((x_hi - x_lo) / nx)), 0, nx - 1).astype(int)
    cy = np.clip(np.floor((position[:, 1] - y_lo) / ((y_hi - y_lo) / ny)), 0, ny - 1).astype(int)
    order = np.lexsort((ids, cy * nx + cx))
    rank = np.empty(len(ids), int)
    rank[order] = np.arange(len(ids))
    return rank


def cluster_lanes(rank, i, j, touching, size):
    """For clusters of `size` consecutive grains: cluster pairs a cluster, lane pairs a grain (a cluster
    against itself runs its size (size - 1) / 2 distinct pairs), and the shares of lanes listed and touching."""
    n = len(rank)
    clusters = -(-n // size)
    a, b = rank[i] // size, rank[j] // size
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    keys = np.unique(lo.astype(np.int64) * clusters + hi)
    own = int(np.sum(keys // clusters == keys % clusters))
    lanes = (len(keys) - own) * size * size + own * size * (size - 1) / 2
    return {"size": size, "cluster_pairs_per_cluster": len(keys) / clusters, "lanes_per_grain": lanes / n,
            "listed_share": len(i) / lanes, "touching_share": float(np.sum(touching)) / lanes}


def from_state(path, sizes=(2, 4, 8)):
    """Read a solver state (its grains and its scene) and count the lanes for each cluster size."""
    try:
        with h5py.File(path, "r") as f:
            position = f["grains/position"][:]
            radius = 0.5 * f["grains/diameter"][:]
            ids = f["grains/id"][:]
            scene = yaml.safe_load(f["scene"][()].decode())
    except (OSError, KeyError) as e:
        raise ValueError(f"{path}: not a solver state with grains/position, grains/diameter, grains/id and scene ({e})")
    try:
        skin = float(scene["integration"]["skin"])
        cutoff = float(scene["grains"]["diameter_max"]) + skin
        half_width = 0.5 * float(scene["silo"]["width"])
        y_lo, y_hi = float(scene["recirculation"]["exit_y"]), float(scene["recirculation"]["top_y"])
    except (KeyError, TypeError) as e:
        raise ValueError(f"{path}: its scene lacks {e} (integration.skin, grains.diameter_max, silo.width, "
                         "recirculation.exit_y and top_y are read)")
    if len(ids) == 0 or len(position) != len(ids) or len(radius) != len(ids):
        raise ValueError(f"{path}: grains/position, grains/diameter and grains/id must hold the same number "
                         f"of grains, at least one (they hold {len(position)}, {len(radius)}, {len(ids)})")
    i, j, touching = listed_pairs(position, radius, skin, y_lo, y_hi)
    rank = cell_rank(position, ids, -half_width, half_width, y_lo, y_hi, cutoff)
    n = len(ids)
    return {"grains": n, "listed_per_grain": len(i) / n, "touching_per_grain": float(np.sum(touching)) / n,
            "clusters": [cluster_lanes(rank, i, j, touching, c) for c in sizes]}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("state")
    ap.add_argument("--sizes", type=int, nargs="+", default=[2, 4, 8])
    args = ap.parse_args(argv)
    if any(c < 1 for c in args.sizes):
        ap.error("--sizes: each cluster size must be at least 1")
    try:
        r = from_state(args.state, args.sizes)
    except ValueError as e:
        print(f"cluster_pairs: {e}", file=sys.stderr)
        return 2
    print(f"{args.state}: {r['grains']} grains, {r['listed_per_grain']:.2f} listed and "
          f"{r['touching_per_grain']:.2f} touching pairs a grain")
    for c in r["clusters"]:
        print(f"clusters of {c['size']}: {c['cluster_pairs_per_cluster']:.2f} cluster pairs a cluster, "
              f"{c['lanes_per_grain']:.1f} lane pairs a grain, {100 * c['listed_share']:.0f} % of lanes listed, "
              f"{100 * c['touching_share']:.0f} % touching")
    return 0


if __name__ == "__main__":
    sys.exit(main())
