"""A budgeted extension of the base design: more fills for the runs whose tests are still open, in rounds,
until each resolves or a CPU budget is spent (config claims.extend; workflow/rules/extend.smk;
docs/statistics.md, "A budgeted extension").

Rounds. Round 0 is the base design (sampling.sets sets over sampling.fills fills). After round r < R
(claims.extend.rounds) a plan names the runs to extend; round r + 1 adds claims.extend.fills_per_round fills
to those runs alone (analysis/sampling.py:extension_fills), and the claims are decided again on all the sets
so far.

Error rates with several looks. Each round is a look at the data. A test decided at a round keeps that
verdict and is not looked at again; the tests still open at round r are that round's family, decided by
Holm's step-down at
    alpha_r = alpha / 2^(r+1) for r < R,    alpha_R = alpha / 2^R          (the levels sum to alpha)
(look_levels; with R = 0, alpha_0 = alpha: the base design's rule). A wrong verdict at some round is a
wrong verdict in that round's family; for a design fixed in advance the chance of any over all rounds is
at most the sum of the rounds' levels, alpha, whatever the correlation of the looks' estimates (Bonferroni
over the looks, Holm within one). Here which runs grow is chosen from the interim estimates (the plan,
below), which that argument does not cover: calibrate_looks checks the rule on synthetic data with a known
truth, a test extended while it is open, beside the same looks each at the full alpha (which err more
often). The rule treats "holds" and "fails" alike. The open tests of a claim that fails leave the later
families (one "no" decides it).

The plan (fixed before the run; plan()). After round r < R, a claim not resolved is a candidate when its
open tests are expected to resolve within the fills the remaining rounds can add: each test's fills_needed
(analysis/power.py:fills_of, at the next round's Bonferroni level alpha_{r+1} / open tests, from the fills
its runs have now); a claim expected to hold needs every open test (the most fills), one expected to fail
one test expected "no" (the fewest). A candidate is priced at the fills it needs, not at the next round
alone: it needs n = ceil((fills_needed - fills now) / fills_per_round) rounds (at least 1), and round k of
the plan adds fills_per_round fills to the runs of every chosen claim that needs k rounds or more, at the
base design's measured costs (power.fills_cpu_hours on tables/power_cost.csv; price_to_need). Candidates,
fewest fills first (ties: the lower claim), are taken while that price of all the chosen, plus what the
earlier rounds were priced, stays within claims.extend.budget_cpu_hours: a claim whose rounds the budget
cannot pay for is not begun (a round spent on it would buy no verdict). The next round extends the runs
of every chosen claim; the plan after it prices them again from the new estimates. A round extends every
run of each system it touches (whole_systems), so that a system's runs keep the same fills. No candidate
fits: the rounds
left add no sets (they decide the same data again at their smaller levels, which can only resolve less). The plan reads measured costs only to check the budget: on another
machine it may differ only for a claim priced at the budget's edge; each round's plan is written
(extension/round=<r>/plan.yaml) and read again when a run resumes.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from .claims import NO, UNRESOLVED, VERDICT, YES, Region, Test, decide_family
from .inference import jackknife
from .power import claim_need as power_claim_need
from .power import edges_to_clear, fills_cpu_hours, fills_of, test_runs
from .sampling import extension_fills

ROUND_COLUMNS = ["round", "alpha", "claim", "verdict", "tests", "tests_open", "tests_decided_now"]
PLAN_KEYS = ("round", "alpha_next", "runs", "fills", "claims", "fills_needed", "rounds_needed", "cpu_hours",
             "cpu_hours_to_need", "cpu_hours_before", "budget_cpu_hours", "reason")


def look_levels(alpha: float, rounds: int) -> list[float]:
    """alpha_0 .. alpha_R (module text): they sum to alpha."""
    if rounds < 0:
        raise ValueError(f"claims.extend.rounds = {rounds}: expected 0 or more")
    if rounds == 0:
        return [float(alpha)]
    return [alpha / 2 ** (r + 1) for r in range(rounds)] + [alpha / 2**rounds]


def decided_tests(tests: pd.DataFrame, round_: int) -> dict:
    """{(claim, test): (outcome, round)} of a round's tests table (sequential_frame) that later rounds do not
    look at again: those decided at this round or before, and the open tests of a claim that fails."""
    return {(int(r.claim), int(r.test)): (r.outcome, int(r.decided_in))
            for r in tests.itertuples() if pd.notna(r.decided_in)}


def sequential_frame(long: pd.DataFrame, claims, round_: int) -> pd.DataFrame:
    """A round's tests (claims.long_frame) with the round that decided each: a resolved test's, and for the
    open tests of a claim that fails (one "no" decides it) this round, so that they leave later families."""
    def when(c, t):
        if t.decided_in is not None:
            return t.decided_in
        return round_ if t.outcome != UNRESOLVED or c.outcome == NO else math.nan
    return long.assign(round=round_, decided_in=[when(c, t) for c in claims for t in c.tests])


def verdict_frame(claims, round_: int, alpha_r: float) -> pd.DataFrame:
    """One row per claim: its verdict after this round, its tests still open and those decided now."""
    rows = []
    for c in claims:
        rows.append({"round": round_, "alpha": alpha_r, "claim": c.number, "verdict": c.verdict,
                     "tests": len(c.tests), "tests_open": sum(t.outcome == UNRESOLVED for t in c.tests),
                     "tests_decided_now": sum(t.decided_in is None and t.outcome != UNRESOLVED for t in c.tests)})
    return pd.DataFrame(rows, columns=ROUND_COLUMNS)


# -- the plan ------------------------------------------------------------------------------------
def run_fills(sets: pd.DataFrame) -> dict:
    """{"walls/h_o_label": number of fills} of a round's sets table."""
    g = sets.assign(h_o_label=sets["h_o_label"].astype(str)).groupby(["walls", "h_o_label"])["fill"].nunique()
    return {f"{w}/{h}": int(n) for (w, h), n in g.items()}


def claim_need(g: pd.DataFrame, fills: dict, level: float, power: float) -> tuple[float, list[str], int]:
    """A claim's fills needed (module text) from its open tests g (claims_tests rows), the runs they read
    and the fewest fills those runs have now. inf where a test has nothing to scale."""
    need, expected, runs = [], [], []
    for _, r in g.iterrows():
        rs = test_runs(r)
        f_now = min(fills.get(x, 0) for x in rs) if rs else 0
        row = r.copy()
        row["level"] = level
        f, _, _ = fills_of(row, power, f_now)
        need.append(f if np.isfinite(f) else math.inf)
        try:
            expected.append(edges_to_clear(float(r["estimate"]), float(r["region_lower"]), float(r["region_upper"]))[1])
        except (TypeError, ValueError):
            expected.append("")
        runs += rs
    runs = list(dict.fromkeys(runs))
    return power_claim_need(need, expected)[0], runs, min((fills.get(x, 0) for x in runs), default=0)


def whole_systems(runs: list[str], all_runs: list[str]) -> list[str]:
    """Every run of the systems among `runs` (walls/h_o): a round extends a system's runs together, so that
    all the runs of a system keep the same fills (the grouped jackknife's strata stay balanced: a test
    between an extended run and one that was not would get the extended run's degrees of freedom)."""
    systems = list(dict.fromkeys(r.split("/")[0] for r in runs))
    return [r for w in systems for r in all_runs if r.split("/")[0] == w]


def rounds_to_need(need: float, fewest: int, per_round: int) -> int:
    """The rounds of per_round fills that take runs with `fewest` fills to `need` (at least one)."""
    return max(1, math.ceil((need - fewest) / per_round))


def price_to_need(chosen: list[tuple[int, list[str]]], all_runs: list[str], per_round: int, base_fills: int,
                  cost: pd.DataFrame) -> float:
    """CPU hours of the rounds that the chosen claims, (rounds needed, runs) each, need: round k adds per_round
    fills to the whole systems of those that need k rounds or more (module text)."""
    total = 0.0
    for k in range(1, max((n for n, _ in chosen), default=0) + 1):
        union = whole_systems([r for n, rs in chosen if n >= k for r in rs], all_runs)
        total += fills_cpu_hours(base_fills + per_round, union, cost)
    return total


def plan(tests: pd.DataFrame, verdicts: pd.DataFrame, sets: pd.DataFrame, cost: pd.DataFrame, *, round_: int,
         rounds: int, per_round: int, base_fills: int, alpha: float, power: float, budget: float,
         spent: float) -> dict:
    """The plan after round `round_` (module text): which runs round_ + 1 extends, the claims it pursues,
    its price. tests/verdicts: the round's sequential tables; sets: its sets table; cost: power_cost.csv;
    spent: the CPU hours earlier rounds were priced."""
    levels = look_levels(alpha, rounds)
    out = {"round": round_, "alpha_next": levels[round_ + 1] if round_ < rounds else math.nan, "runs": [],
           "fills": [], "claims": [], "fills_needed": {}, "rounds_needed": {}, "cpu_hours": 0.0,
           "cpu_hours_to_need": 0.0, "cpu_hours_before": float(spent), "budget_cpu_hours": float(budget),
           "reason": ""}
    if round_ >= rounds:
        out["reason"] = "the last round: nothing left to plan"
        return out
    open_tests = tests[tests["outcome"] == UNRESOLVED]
    # a claim with a "no" fails whatever its other tests say: only claims not resolved are pursued
    open_claims = [int(r.claim) for r in verdicts.itertuples()
                   if r.verdict == VERDICT[UNRESOLVED] and int(r.claim) in set(open_tests["claim"].astype(int))]
    if not open_claims:
        out["reason"] = "every claim is resolved"
        return out
    fills = run_fills(sets)
    level = out["alpha_next"] / max(len(open_tests), 1)
    candidates = []
    for c in open_claims:
        need, runs, fewest = claim_need(open_tests[open_tests["claim"].astype(int) == c], fills, level, power)
        out["fills_needed"][c] = need
        if runs and math.isfinite(need) and need <= fewest + per_round * (rounds - round_):
            candidates.append((need, c, runs, rounds_to_need(need, fewest, per_round)))
    chosen, taken, cheapest = [], [], (math.inf, 0)
    for need, c, rs, n in sorted(candidates):
        alone = price_to_need([(n, rs)], list(fills), per_round, base_fills, cost)
        cheapest = min(cheapest, (alone, n))
        if spent + price_to_need(taken + [(n, rs)], list(fills), per_round, base_fills, cost) <= budget:
            chosen, taken = chosen + [c], taken + [(n, rs)]
            out["rounds_needed"][c] = n
    if not chosen:
        out["reason"] = ("no open claim is expected to resolve within the rounds left" if not candidates else
                         f"the budget left ({budget - spent:.2f} CPU h) is less than the cheapest candidate's "
                         f"price to its fills needed ({cheapest[0]:.2f} CPU h over {cheapest[1]} "
                         f"round{'s' * (cheapest[1] != 1)})")
        return out
    runs = whole_systems([r for _, rs in taken for r in rs], list(fills))
    out.update(runs=runs, claims=chosen, fills=extension_fills(base_fills, per_round, round_ + 1),
               cpu_hours=fills_cpu_hours(base_fills + per_round, runs, cost),
               cpu_hours_to_need=price_to_need(taken, list(fills), per_round, base_fills, cost),
               reason=f"claims {', '.join(map(str, chosen))}: their open tests' runs get {per_round} more fills")
    return out


def spent_before(plans: list[dict]) -> float:
    """The CPU hours the earlier rounds' plans were priced."""
    return float(sum(p["cpu_hours"] for p in plans))


# -- the calibration of the looks ------------------------------------------------------------------
def calibrate_looks(*, rounds: int = 2, base_fills: int = 2, per_round: int = 2, sets_per_fill: int = 5,
                    alpha: float = 0.05, trials: int = 2000, gap: float = 0.0, fill_share: float = 0.3,
                    seed: int = 0) -> dict:
    """One test (theta > 0) on synthetic fills, looked at after each round, through the claims' own
    estimate (grouped jackknife over the fills) and decision (decide_family), extended while unresolved.
    gap: the truth in units of one base-design error (0: at the edge, where any "yes" is wrong). Returns
    the rates of "yes" and "no" over all looks with the sequential levels and, for contrast, with the full
    alpha at every look."""
    rng = np.random.default_rng(seed)
    levels = {"sequential": look_levels(alpha, rounds), "alpha at every look": [alpha] * (rounds + 1)}
    sw = math.sqrt(1 - fill_share)
    sb = math.sqrt(fill_share)
    base_se = math.sqrt(fill_share / base_fills + (1 - fill_share) / (base_fills * sets_per_fill))
    theta = gap * base_se
    fills_max = base_fills + per_round * rounds
    counts = {k: {YES: 0, NO: 0} for k in levels}
    for _ in range(trials):
        x = theta + rng.normal(0, sb, fills_max)[:, None] + rng.normal(0, sw, (fills_max, sets_per_fill))
        for name, lv in levels.items():
            for r, a in enumerate(lv):
                n = base_fills + per_round * r
                v = x[:n].ravel()
                groups = {"run": [("s", f) for f in np.repeat(np.arange(n), sets_per_fill)]}
                t = Test("", "", "q", region=Region(0.0),
                         estimate=jackknife(lambda m: float(m["run"]["q"]), {"run": {"q": v}}, groups=groups))
                decide_family([t], a)
                if t.outcome != UNRESOLVED:
                    counts[name][t.outcome] += 1
                    break
    return {"rounds": rounds, "trials": trials, "gap": gap, "alpha": alpha,
            **{f"{name}: {o}": counts[name][o] / trials for name in levels for o in (YES, NO)}}


def calibration_frame(rounds: int, base_fills: int, per_round: int, sets_per_fill: int, alpha: float,
                      trials: int) -> pd.DataFrame:
    """calibrate_looks at the edge (the wrong-verdict rate, against alpha) and one base error inside it
    (how often the rounds resolve a true claim), for the config's design."""
    rows = []
    for gap in (0.0, 3.0):
        r = calibrate_looks(rounds=rounds, base_fills=base_fills, per_round=per_round, sets_per_fill=sets_per_fill,
                            alpha=alpha, trials=trials, gap=gap)
        for name in ("sequential", "alpha at every look"):
            rows.append({"design": name, "truth": "at the edge" if gap == 0 else f"{gap:g} base errors inside",
                         "rounds": rounds, "trials": trials, "alpha": alpha, "yes": r[f"{name}: {YES}"],
                         "no": r[f"{name}: {NO}"],
                         "wrong": r[f"{name}: {YES}"] if gap == 0 else r[f"{name}: {NO}"],
                         "decides": name == "sequential"})
    return pd.DataFrame(rows)


# -- REPORT.md -----------------------------------------------------------------------------------
def history_frame(rounds: list[pd.DataFrame]) -> pd.DataFrame:
    """The verdicts after each round, one row per claim and one column per round."""
    df = pd.concat(rounds, ignore_index=True)
    return df.pivot(index="claim", columns="round", values="verdict").rename(columns=lambda r: f"round {r}")


def markdown(rounds: list[pd.DataFrame], plans: list[dict], calibration: pd.DataFrame, paths: dict,
             measured: list[float]) -> str:
    """REPORT.md's section "A budgeted extension". measured: the CPU hours each plan's round took (its jobs'
    benchmarks), beside what the plan priced."""
    hist = history_frame(rounds)
    alphas = [float(r["alpha"].iloc[0]) for r in rounds]
    head = "| claim | " + " | ".join(f"{c} (alpha {a:.3g})" for c, a in zip(hist.columns, alphas)) + " |"
    rows = [head, "| --- |" + " --- |" * len(hist.columns)]
    rows += [f"| {c} | " + " | ".join(f"**{v}**" if v != VERDICT[UNRESOLVED] else v for v in hist.loc[c]) + " |"
             for c in hist.index]
    prows = ["| after round | claims pursued (rounds they need) | runs extended | fills added | CPU h (priced) "
             "| CPU h (measured) | CPU h to their need (priced) | CPU h before (priced) | budget | why |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for p, took in zip(plans, measured, strict=True):
        pursued = ", ".join(f"{c} ({p['rounds_needed'][c]})" for c in p["claims"]) or "—"
        prows.append(f"| {p['round']} | {pursued} | {'; '.join(p['runs']) or '—'} | "
                     f"{', '.join(map(str, p['fills'])) or '—'} | {p['cpu_hours']:.2f} | {took:.2f} | "
                     f"{p['cpu_hours_to_need']:.2f} | {p['cpu_hours_before']:.2f} | {p['budget_cpu_hours']:.2f} | "
                     f"{p['reason']} |")
    cal = calibration[calibration["truth"] == "at the edge"]
    seq = cal[cal["design"] == "sequential"].iloc[0]
    naive = cal[cal["design"] != "sequential"].iloc[0]
    return "\n".join([
        "## A budgeted extension", "",
        f"After the base design (round 0) each of {len(plans)} round{'s' * (len(plans) != 1)} may add fills to the "
        "runs whose tests are still open (config `claims.extend`; analysis/extension.py). A test decided at a "
        "round keeps its verdict; the open tests of round r are one Holm family at alpha_r (alpha / 2^(r+1), the "
        "last round alpha / 2^R), which sum to "
        f"alpha = {sum(alphas):g}, the bound on any wrong verdict over all rounds for a design fixed in advance; "
        "which runs grow is chosen from the interim estimates, so the bound is checked by simulation: "
        f"on synthetic data at the edge of a criterion ({int(seq['trials'])} trials, a test extended while open) "
        f"this rule errs in {100 * seq['wrong']:.1f} % of runs; the same looks each at the full alpha would err in "
        f"{100 * naive['wrong']:.1f} %.", "",
        "Verdicts after each round:", "", "\n".join(rows), "",
        "The plans, priced at the base design's measured costs (`tables/power_cost.csv`), and what the jobs of "
        "the round each plan started took (their benchmarks: the fills, equilibrations, sets and coarse "
        "graining it added):", "", "\n".join(prows), "",
        "Tables: " + ", ".join(f"`{p}`" for p in paths.values()) + ".", ""])


# -- files ---------------------------------------------------------------------------------------
def write_plan(path, p: dict) -> None:
    """A round's plan as YAML (extension/round=<r>/plan.yaml): the keys of PLAN_KEYS."""
    import yaml

    clean = {k: p[k] for k in PLAN_KEYS}
    clean["fills_needed"] = {int(c): float(f) for c, f in p["fills_needed"].items()}
    clean["rounds_needed"] = {int(c): int(n) for c, n in p["rounds_needed"].items()}
    with open(path, "w") as fh:
        yaml.safe_dump(clean, fh, sort_keys=False)


def read_plan(path) -> dict:
    import yaml

    with open(path) as fh:
        p = yaml.safe_load(fh)
    missing = [k for k in PLAN_KEYS if k not in (p or {})]
    if missing:
        raise ValueError(f"{path}: a plan lacks {missing} (analysis/extension.py PLAN_KEYS)")
    return p


def plans_frame(plans: list[dict], measured: list[float]) -> pd.DataFrame:
    """One row per plan (extension/plans.csv), with cpu_hours_measured: what the round it started took."""
    return pd.DataFrame([{**{k: p[k] for k in PLAN_KEYS if k not in ("runs", "fills", "claims", "fills_needed",
                                                                   "rounds_needed")},
                          "cpu_hours_measured": float(took),
                          "claims": " ".join(map(str, p["claims"])), "runs": "; ".join(p["runs"]),
                          "fills": " ".join(map(str, p["fills"])),
                          "fills_needed": "; ".join(f"{c}: {f:g}" for c, f in p["fills_needed"].items()),
                          "rounds_needed": "; ".join(f"{c}: {n}" for c, n in p["rounds_needed"].items())}
                         for p, took in zip(plans, measured, strict=True)])
