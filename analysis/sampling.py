"""How a run's sample sets come from independent fills (docs/statistics.md, "Two levels: fills and sets").

Each system is filled `sampling.fills` times, fill f with the seed grains.seed + f (another packing,
other diameters); every placement carves its obstacle into each fill, so a run (system, h_o) has one
chain of consecutive sets per fill. The run's `sampling.sets` sets are numbered 0..sets-1 as before,
fill by fill: set k is set k mod m of fill k // m's chain, m = sets / fills. This module is the one
place that says so: the DAG (which state a set continues from), the coarse graining (the `fill`
column of every per-set table) and the statistics (what is independent of what) read it from here.
"""
from __future__ import annotations


def sets_per_fill(sets: int, fills: int) -> int:
    """m: the sets of each fill's chain. ValueError unless fills divides sets."""
    if fills < 1 or sets % fills:
        raise ValueError(f"sampling.sets = {sets} is not a whole number of sets per fill for sampling.fills = {fills}")
    return sets // fills


def fill_of_set(k: int, sets: int, fills: int) -> int:
    """The fill set k was sampled from."""
    if not 0 <= k < sets:
        raise ValueError(f"set {k}: expected 0 <= set < {sets} (sampling.sets)")
    return k // sets_per_fill(sets, fills)


def starts_chain(k: int, sets: int, fills: int) -> bool:
    """Is set k the first of its fill's chain (it continues from that fill's equilibrated state, not
    from set k - 1)?"""
    return k % sets_per_fill(sets, fills) == 0 and 0 <= k < sets


def fill_seed(seed: int, fill: int) -> int:
    """grains.seed of fill `fill`: fill 0 keeps the config's seed, so one fill is the old design."""
    return int(seed) + int(fill)
