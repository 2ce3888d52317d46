"""The pipeline's tidy CSV tables: reading them with stable types, and combining the per-set tables
into per-run tables (mean and standard error over the sets, ratios to the no-obstacle run).
Every column, its unit and meaning: docs/tables.md."""
import numpy as np
import pandas as pd

from .stats import combine_sets, fill_share, ratio, trend_slope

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
    """One row per run from the per-set scalars: <col>, <col>_sem, n_sets, n_fills, the ratios with
    propagated errors, and the drift of Q over the sets (least-squares slope per set, within each
    fill's chain). What the errors are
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
    runs["n_fills"] = runs["n_fills"].fillna(0).astype(int)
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
    trend = {key: trend_slope(g["Q"].to_numpy(), g["fill"].to_numpy() if "fill" in g else None)
             for key, g in sets.groupby(RUN_KEYS, sort=False)}
    runs["Q_slope"], runs["Q_slope_sem"] = np.array([trend[(w, h)] for w, h in zip(runs.walls, runs.h_o_label)]).T
    return runs


def combine_profiles(profiles_sets: pd.DataFrame) -> pd.DataFrame:
    """One row per run and bin: v_y, phi, flux with their standard errors over the sets."""
    profiles = combine_sets(profiles_sets, RUN_KEYS + ["x_over_R"], ["v_y", "phi", "flux"])
    profiles.insert(2, "h_o", h_o_column(profiles["h_o_label"]))
    return profiles


FILL_QUANTITIES = ["Q", "v_c", "phi_c", "phi_mean"]
FILL_COLUMNS = RUN_KEYS + ["h_o", "quantity", "fills", "sets", "MSB", "MSW", "sigma_b", "sigma_w", "share", "p"]


def fill_table(sets: pd.DataFrame) -> pd.DataFrame:
    """tables/fills.csv: for every run and quantity, the two levels of its sets (analysis/stats.py:
    fill_share): the fill-to-fill and set-to-set standard deviations, the fill-to-fill share of the
    variance and the test of no fill-to-fill spread. Empty (the columns only) where the sets have one
    fill."""
    rows = []
    if "fill" in sets:
        for (w, h), g in sets.sort_values(RUN_KEYS + ["set"]).groupby(RUN_KEYS, sort=False):
            for q in FILL_QUANTITIES:
                share = fill_share(g[q].to_numpy(dtype=float), g["fill"].to_numpy())
                if share["fills"] > 1:
                    rows.append({"walls": w, "h_o_label": h, "h_o": np.nan if h == "none" else float(h),
                                 "quantity": q, **share})
    return pd.DataFrame(rows, columns=FILL_COLUMNS)


def fill_markdown(table: pd.DataFrame, path: str = "tables/fills.csv") -> str:
    """REPORT.md's "Fill to fill": how much of the set-to-set variance is the packing's (the fill's), per
    quantity over the runs; '' without fills."""
    if table.empty:
        return ""
    fills = int(table["fills"].max())
    lines = ["## Fill to fill", "",
             f"Each run's sets come from {fills} independent fills (`sampling.fills`; docs/statistics.md, \"Two levels: "
             "fills and sets\"), so its error bars are over the fills' means and hold the packing's share of the "
             f"scatter. Per quantity over the {table[RUN_KEYS].drop_duplicates().shape[0]} runs ([{path}]({path})): "
             "sigma_b the fill-to-fill and sigma_w the set-to-set standard deviation (method of moments), the "
             "fill-to-fill share sigma_b^2 / (sigma_b^2 + sigma_w^2) of one set's variance, and in how many runs the "
             "F test of no fill-to-fill spread gives p < 0.05 (each run alone; by chance alone about 1 in 20).", "",
             "| quantity | share: median | share: range | sigma_b / sigma_w: median | runs with p < 0.05 |",
             "| --- | --- | --- | --- | --- |"]
    for q, g in table.groupby("quantity", sort=False):
        sh = g["share"].dropna()
        ratio_bw = (g["sigma_b"] / g["sigma_w"]).replace([np.inf, -np.inf], np.nan).dropna()
        rng = f"{sh.min():.2f} to {sh.max():.2f}" if len(sh) else ""
        lines.append(f"| {q} | {sh.median():.2f} | {rng} | {ratio_bw.median():.2f} | "
                     f"{int((g['p'] < 0.05).sum())} of {len(g)} |")
    lines += ["", "With F fills a run's error has F - 1 degrees of freedom whatever the number of sets: where the "
              "share is large, more fills, not longer sets, shrink the error bars."]
    return "\n".join(lines) + "\n"
