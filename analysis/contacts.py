"""The contact law's derived numbers (collision time t_c, restitution e_n), from the solver.

They have one home, the solver's contact-law type; `silo check --format json --scene F` prints them for a
scene (docs/cli.md): {"scene", "law", "contacts": [{"between", "m_e", "t_c", "e_n"}, ...] (grains of
d = 1: grain-grain, one per surface, grain-obstacle), "stiffest": {"between", "diameter", "t_c",
"steps", "min_steps"}}. Python asks for them here instead of writing the formula again.
"""
from __future__ import annotations

import json
import subprocess


def solver_check(solver, scene_path) -> dict:
    """The parsed `silo check --format json --scene scene_path`; a refusal (or a solver without --format json) as a
    ValueError with the solver's message."""
    r = subprocess.run([str(solver), "check", "--format", "json", "--scene", str(scene_path)], capture_output=True,
                       text=True, timeout=60)
    if r.returncode != 0:
        lines = [s for s in (r.stderr or r.stdout).splitlines() if s.strip()]
        raise ValueError(f"{solver} check --format json --scene {scene_path} (exit {r.returncode}): "
                         f"{lines[-1] if lines else 'no message'}")
    try:
        return json.loads(r.stdout)
    except json.JSONDecodeError as e:
        raise ValueError(f"{solver} check --format json --scene {scene_path}: not one JSON object ({e}): "
                         f"{r.stdout[:200]!r}") from None


def contact(check: dict, between: str) -> dict:
    """The entry of `check['contacts']` for one pair ('grain-grain', 'grain-left', 'grain-obstacle')."""
    for c in check["contacts"]:
        if c["between"] == between:
            return c
    raise KeyError(f"silo check --format json gives no contact {between!r} "
                   f"(it gives {', '.join(c['between'] for c in check['contacts'])})")
