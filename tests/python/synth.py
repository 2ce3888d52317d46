"""Synthetic sample sets in the solver's H5MD layout (docs/output-format.md), with known answers."""
from __future__ import annotations

import math

import h5py
import numpy as np

PARAMS = {"width": 20.0, "thickness": 1.2, "aperture": 6.0, "density": 1.0, "exit_y": -7.0, "top_y": 32.0,
          "dt": 1e-4, "exit_margin": 2.0, "exit_half_height": 2.0}


def mass(d, density=1.0):
    return density * math.pi * np.asarray(d, dtype=float) ** 3 / 6.0


def _series(group, name, steps, times, value):
    g = group.create_group(name)
    g["step"] = np.asarray(steps, dtype=np.int64)
    g["time"] = np.asarray(times, dtype=float)
    g["value"] = value
    return g


def write_set(path, frames, steps, times, outflow_mass, start=(0, 0.0, 0.0), params=None,
              snapshots=None, obstacle=None):
    """frames: list of (position [n,3], velocity [n,3], diameter [n]) of the exit-region grains;
    outflow_mass: cumulative value per frame; start: (start_step, start_time, start_value);
    snapshots: optional (position [S,N,3], velocity [S,N,3], diameter [N], steps [S], times [S]);
    obstacle: optional (position [M,3], diameter [M])."""
    p = {**PARAMS, **(params or {})}
    F = len(frames)
    C = max(1, max(len(f[2]) for f in frames))
    pos = np.full((F, C, 3), np.nan)
    vel = np.full((F, C, 3), np.nan)
    dia = np.full((F, C), np.nan)
    ids = np.full((F, C), -1, dtype=np.int64)
    for i, (x, v, d) in enumerate(frames):
        n = len(d)
        pos[i, :n], vel[i, :n], dia[i, :n], ids[i, :n] = x, v, d, np.arange(n)
    with h5py.File(path, "w") as f:
        f.create_group("h5md").attrs["version"] = [1, 1]
        f["h5md"].create_group("creator").attrs.update({"name": "silo", "version": "synthetic"})
        f["h5md"].create_group("author").attrs["name"] = "silo"
        ex = f.create_group("particles/exit")
        box = ex.create_group("box")
        box.attrs.update({"dimension": 3, "boundary": np.array([b"none", b"periodic", b"none"])})
        box["edges"] = [p["width"], p["top_y"] - p["exit_y"], p["thickness"]]
        for name, value in (("position", pos), ("velocity", vel), ("diameter", dia), ("id", ids)):
            _series(ex, name, steps, times, value)
        obs = f.create_group("observables")
        om = _series(obs, "outflow_mass", steps, times, np.asarray(outflow_mass, dtype=float))
        om.attrs.update({"start_step": start[0], "start_time": start[1], "start_value": start[2]})
        _series(obs, "exit_count", steps, times, np.array([len(fr[2]) for fr in frames], dtype=np.int64))
        _series(obs, "max_overlap", steps, times, np.zeros(F))
        if snapshots is not None:
            sp, sv, sd, ss, st = snapshots
            al = f.create_group("particles/all")
            _series(al, "position", ss, st, sp)
            _series(al, "velocity", ss, st, sv)
            al["diameter"] = sd
        if obstacle is not None:
            og = f.create_group("particles/obstacle")
            og["position"], og["diameter"] = obstacle
        prm = f.create_group("parameters")
        prm.attrs.update({"solver_version": "synthetic", "scene_name": "synthetic",
                          "obstacle_h_o": np.nan if obstacle is None else 3.0,
                          "obstacle_diameter": np.nan if obstacle is None else 6.0,
                          "obstacle_centre_y": np.nan if obstacle is None else 6.0,
                          "obstacle_shape": "none" if obstacle is None else "circle",
                          "obstacle_rotation": np.nan if obstacle is None else 0.0, "obstacle_height": np.nan,
                          "mu_front": 0.0, "mu_rear": 0.0, "mu_left": 0.4, "mu_right": 0.4, "mu_base": 0.4, **p})
        prm["scene"] = "synthetic"


def lattice(spacing, diameter, x_half, y_half, z):
    """A static rectangular lattice of grains with centres at (i + 1/2) * spacing in x and y."""
    xs = np.arange(-x_half + spacing / 2, x_half, spacing)
    ys = np.arange(-y_half + spacing / 2, y_half, spacing)
    X, Y = np.meshgrid(xs, ys)
    pos = np.column_stack([X.ravel(), Y.ravel(), np.full(X.size, z)])
    return pos, np.full(len(pos), diameter)


class FallingColumns:
    """Grains falling at fixed speeds v(x) through a periodic strip of height L around y = 0: exact
    outflow counts (downward crossings of y = 0), exit-region frames and a known flux sum m v / L."""

    def __init__(self, n=60, radius=3.0, L=8.0, v0=2.0, seed=1):
        rng = np.random.default_rng(seed)
        self.L = L
        self.x = rng.uniform(-radius + 0.5, radius - 0.5, n)
        self.y0 = rng.uniform(-L / 2, L / 2, n)
        self.z = np.full(n, 0.6)
        self.d = rng.uniform(0.9, 1.1, n)
        self.v = v0 * (1.0 - 0.8 * (self.x / radius) ** 2)   # downward speed, a parabolic profile
        self.m = mass(self.d)

    def unwrapped_y(self, t):
        return self.y0 - self.v * t

    def outflow(self, t):
        """Mass that has crossed y = 0 downward in (0, t]: crossings of y = kL from above."""
        return float(np.sum(self.m * (np.floor(self.y0 / self.L) - np.floor(self.unwrapped_y(t) / self.L))))

    def frame(self, t, half_height):
        y = (self.unwrapped_y(t) + self.L / 2) % self.L - self.L / 2
        inside = np.abs(y) <= half_height
        pos = np.column_stack([self.x, y, self.z])[inside]
        vel = np.column_stack([np.zeros_like(y), -self.v, np.zeros_like(y)])[inside]
        return pos, vel, self.d[inside]

    def exact_flow_rate(self):
        return float(np.sum(self.m * self.v) / self.L)

    def write_sets(self, directory, sets=10, frames=200, frame_dt=0.05, half_height=2.0):
        """Consecutive sample sets; returns their paths."""
        paths, t0 = [], 0.0
        for k in range(sets):
            times = t0 + frame_dt * np.arange(1, frames + 1)
            steps = np.rint(times / PARAMS["dt"]).astype(np.int64)
            path = f"{directory}/set{k}.h5"
            write_set(path, [self.frame(t, half_height) for t in times], steps, times,
                      [self.outflow(t) for t in times], start=(int(round(t0 / PARAMS["dt"])), t0, self.outflow(t0)))
            paths.append(path)
            t0 = float(times[-1])
        return paths
