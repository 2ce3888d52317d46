"""The pipeline's tidy CSV tables: reading them with stable types, and combining the per-set tables
into per-run tables (mean and standard error over the sets, ratios to the no-obstacle run).
Every column, its unit and meaning: docs/tables.md."""
import numpy as np
import pandas as pd

from .stats import combine_sets, ratio, trend_slope

DTYPES = {"walls": str, "h_o_label": str,   # h_o_label stays a string: '5', 'none'
          "reference_walls": str, "reference_h_o_label": str}  # claims_tests.csv
RUN_KEYS = ["walls", "h_o_label"]
SCALARS = ["Q", "Q_profile", "v_c", "phi_c", "phi_mean"]
RATIOS = ["Q", "v_c", "phi_c"]   # scaled by the same walls' no-obstacle run: Q/Q_n, v_c/v_cn, phi_c/phi_cn


def read(path) -> pd.DataFrame:
    return pd.read_csv(path, dtype=DTYPES)


def h_o_column(labels) -> np.ndarray:
    """Numeric h_o (NaN = no obstacle) from the labels."""
    return np.array([np.nan if h == "none" else float(h) for h in labels])


def incomplete_sets(sets: pd.DataFrame) -> list[str]:
    """One line per set that lacks a scalar (SCALARS not finite: v_c of a set whose central bin no
    grain entered), naming the run, the set and the columns: what combine_runs leaves out."""
    missing = ~np.isfinite(sets[SCALARS].to_numpy(dtype=float))
    return [f"walls={r.walls} h_o={r.h_o_label}: set {r.set} left out of the run's means (no "
            f"{', '.join(c for c, m in zip(SCALARS, row) if m)}: "
            f"{'no grain in the central bin' if row[SCALARS.index('v_c')] else 'not finite'})"
            for r, row in zip(sets.itertuples(), missing) if row.any()]


def combine_runs(sets: pd.DataFrame) -> pd.DataFrame:
    """One row per run from the per-set scalars: <col>, <col>_sem, n_sets, the ratios with propagated
    errors, and the drift of Q over the sets (least-squares slope per set). What the errors are
    (stats.SEM_NOTE) is said once, in docs/tables.md and REPORT.md, not on every row.

    A set without a scalar value (incomplete_sets) is left out of every column of its run, as the
    claims' estimates leave it out (analysis/inference.py), so that n_sets is the number of sets
    every mean and error of the row is over; a run with no complete set keeps its row, n_sets 0. The
    drift Q_slope is over every set (each has its counted Q; the slope needs the sets evenly spaced)."""
    sets = sets.sort_values(RUN_KEYS + ["set"])
    order = sets[RUN_KEYS].drop_duplicates()
    complete = sets[np.isfinite(sets[SCALARS].to_numpy(dtype=float)).all(axis=1)]
    runs = order.merge(combine_sets(complete, RUN_KEYS, SCALARS), on=RUN_KEYS, how="left")
    runs["n_sets"] = runs["n_sets"].fillna(0).astype(int)
    runs.insert(2, "h_o", h_o_column(runs["h_o_label"]))
    reference = runs[runs.h_o_label == "none"].set_index("walls")
    missing = set(runs.walls) - set(reference.index)
    if missing:
        raise ValueError(f"no no-obstacle run for walls {sorted(missing)}")
    ref = reference.loc[runs["walls"]]
    for col in RATIOS:
        runs[f"{col}_ratio"], runs[f"{col}_ratio_sem"] = ratio(
            runs[col].to_numpy(), runs[f"{col}_sem"].to_numpy(), ref[col].to_numpy(), ref[f"{col}_sem"].to_numpy()
        )
    trend = {key: trend_slope(g["Q"].to_numpy()) for key, g in sets.groupby(RUN_KEYS, sort=False)}
    runs["Q_slope"], runs["Q_slope_sem"] = np.array([trend[(w, h)] for w, h in zip(runs.walls, runs.h_o_label)]).T
    return runs


def combine_profiles(profiles_sets: pd.DataFrame) -> pd.DataFrame:
    """One row per run and bin: v_y, phi, flux with their standard errors over the sets."""
    profiles = combine_sets(profiles_sets, RUN_KEYS + ["x_over_R"], ["v_y", "phi", "flux"])
    profiles.insert(2, "h_o", h_o_column(profiles["h_o_label"]))
    return profiles
