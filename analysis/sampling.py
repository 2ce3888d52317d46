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


def fill_of_set(k: int, sets: int, fills: int, extra_fills: int = 0) -> int:
    """The fill set k was sampled from; extra_fills: the fills a budgeted extension may add (below)."""
    m = sets_per_fill(sets, fills)
    if not 0 <= k < sets + extra_fills * m:
        raise ValueError(f"set {k}: expected 0 <= set < {sets} (sampling.sets)"
                         + (f" + {extra_fills * m} of the extension's fills" if extra_fills else ""))
    return k // m


def starts_chain(k: int, sets: int, fills: int, extra_fills: int = 0) -> bool:
    """Is set k the first of its fill's chain (it continues from that fill's equilibrated state, not
    from set k - 1)?"""
    m = sets_per_fill(sets, fills)
    return k % m == 0 and 0 <= k < sets + extra_fills * m


# -- the budgeted extension (analysis/extension.py) ------------------------------------------------
# Round r >= 1 adds `per_round` fills to the runs its plan names: fills F + (r - 1) per_round ... F + r per_round - 1,
# each with the base design's m sets, numbered on as above (set k on fill k // m): a run's sets on the fills
# of the base design keep their numbers, and every fill's chain is the base design's.
def extension_fills(fills: int, per_round: int, round_: int) -> list[int]:
    """The fills round `round_` (>= 1) adds to the runs it extends."""
    if round_ < 1:
        raise ValueError(f"round {round_}: the extension's rounds are 1, 2, ... (round 0 is the base design)")
    return list(range(fills + (round_ - 1) * per_round, fills + round_ * per_round))


def sets_of_fill(fill: int, sets: int, fills: int) -> list[int]:
    """The sets of one fill's chain."""
    m = sets_per_fill(sets, fills)
    return list(range(fill * m, (fill + 1) * m))


def fill_seed(seed: int, fill: int) -> int:
    """grains.seed of fill `fill`: fill 0 keeps the config's seed, so one fill is the old design."""
    return int(seed) + int(fill)
