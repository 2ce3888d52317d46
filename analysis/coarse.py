"""Coarse graining at the exit plane y = 0 (the paper's Heaviside kernel, a Gaussian as an option).

A bin is centred at (x_c, 0) and spans the whole thickness t. With the kernel W (a density: its integral
over x and y is 1, and it is divided by t so that its integral over the volume is 1), pooled over the F
frames of a set:

    solid fraction  phi(x_c) = sum_frames sum_i V_i W(x_i - x_c, y_i) / F
    velocity        v_y(x_c) = sum W m_i v_y,i / sum W m_i          (mass-weighted; NaN: an empty bin)
    mass flux       j_y(x_c) = sum W m_i v_y,i / F

For the Heaviside kernel W = 1 / (w^2 t) inside the box |x - x_c| < w/2, |y| < w/2, which is the notes'
reading of the paper: volumes of the grains whose centres are in the box over the box volume, and the
mass-weighted mean velocity of those grains. Every step is vectorised over grains: a chunk of frames is
flattened and weighted against all bins at once. The reader (analysis/h5md.py) refuses a set with a
non-finite value in a slot that holds a grain, so a NaN here only ever means an empty bin.

The set's value is the frame average of the per-frame values (FrameSeries, the central bin frame by
frame, for the independence check of analysis/independence.py), defined so that it is exact:

    phi_c  = mean over the frames of phi_c(f)                      (plain mean: every frame counts once)
    v_c    = sum_f M_c(f) v_c(f) / sum_f M_c(f),  M_c(f) = sum_i W m_i of frame f
                                                                   (mass-weighted: a frame with more mass
                                                                    in the bin counts more; an empty frame,
                                                                    v_c(f) = NaN, has weight 0)
    Q      = sum_f Q(f) dt(f) / sum_f dt(f),  Q(f) = outflow mass of the frame interval ending at f / dt(f)
                                                                   (time-weighted: the counted Q of the set)
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable

import numpy as np

from .h5md import ExitChunk, SampleSet, SampleSetError, grain_mass

KERNELS = ("heaviside", "gaussian")


@dataclass(frozen=True)
class Kernel:
    name: str
    width: float                 # w: box edge (heaviside); 2 sigma (gaussian)
    gaussian_cutoff: float = 3.0  # gaussian: truncated at this many sigma (square support, renormalised)

    def __post_init__(self):
        if self.name not in KERNELS:
            raise ValueError(f"unknown kernel {self.name!r}; choose one of {KERNELS}")
        if not self.width > 0:
            raise ValueError(f"kernel width must be positive, got {self.width}")

    @property
    def sigma(self) -> float:
        # w = 2 sigma: the Gaussian's full width at about 0.6 of its peak equals the box edge
        return self.width / 2.0

    @property
    def reach(self) -> float:
        """Half-extent of the kernel's support in x and in y."""
        return self.width / 2.0 if self.name == "heaviside" else self.gaussian_cutoff * self.sigma

    def weights(self, dx: np.ndarray, dy: np.ndarray, thickness: float) -> np.ndarray:
        """W(dx, dy) per unit volume (broadcasting); zero outside the support."""
        if self.name == "heaviside":
            h = self.width / 2.0
            # half-open box, so that tiled bins count a grain on a shared edge exactly once
            inside = (dx >= -h) & (dx < h) & (dy >= -h) & (dy < h)
            return inside / (self.width**2 * thickness)
        s, c = self.sigma, self.gaussian_cutoff
        inside = (np.abs(dx) <= c * s) & (np.abs(dy) <= c * s)
        norm = 2.0 * math.pi * s * s * thickness * math.erf(c / math.sqrt(2.0)) ** 2
        return inside * np.exp(-(dx * dx + dy * dy) / (2.0 * s * s)) / norm


def bin_centres(aperture: float, spacing: float, x_range: float) -> np.ndarray:
    """Bin centres at multiples of `spacing` (so one bin sits at x = 0) with |x| <= x_range * R."""
    radius = aperture / 2.0
    n = int(math.floor(x_range * radius / spacing + 1e-9))
    return spacing * np.arange(-n, n + 1, dtype=float)


def aperture_bins(aperture: float, spacing: float) -> int:
    """n such that bins centred at k * spacing, |k| <= n, tile the whole aperture |x| <= R."""
    return int(math.ceil(aperture / 2.0 / spacing - 0.5 - 1e-9))


def check_support(kernel: Kernel, centres: np.ndarray, parameters: dict) -> None:
    """The solver writes only grains of the exit region; the kernel must not reach beyond it."""
    half_height = float(parameters["exit_half_height"])
    half_width = float(parameters["aperture"]) / 2.0 + float(parameters["exit_margin"])
    if kernel.reach > half_height:
        raise ValueError(
            f"kernel reaches |y| = {kernel.reach} but the exit region has half_height {half_height}: "
            "raise scene.sample.exit_region.half_height or lower coarse_graining.width"
        )
    if np.max(np.abs(centres)) + kernel.reach > half_width + 1e-12:
        raise ValueError(
            f"outermost bin reaches |x| = {np.max(np.abs(centres)) + kernel.reach} but the exit region "
            f"ends at {half_width}: raise scene.sample.exit_region.margin or lower coarse_graining.x_range"
        )


@dataclass
class FrameSeries:
    """One bin frame by frame: the per-frame values whose frame average is the set's value (module
    docstring), so that the correlation in time of a set's v_c and phi_c can be measured."""

    x: float               # the bin's centre
    phi: np.ndarray        # solid fraction of each frame [F]
    weight: np.ndarray     # sum of W m of each frame [F] (the frame's weight in the set's v_y)
    momentum: np.ndarray   # sum of W m v_y of each frame [F]

    @property
    def v_y(self) -> np.ndarray:
        """Mass-weighted vertical velocity of each frame (NaN where no grain was in the bin)."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(self.weight > 0, self.momentum / self.weight, np.nan)


@dataclass
class Profile:
    x: np.ndarray         # bin centres [B]
    phi: np.ndarray       # solid fraction [B]
    v_y: np.ndarray       # mass-weighted vertical velocity [B] (NaN where no grain was seen)
    flux: np.ndarray      # mass flux density j_y [B]
    weight: np.ndarray    # sum of W m over the set [B] (how much mass the velocity rests on)
    frames: int
    series: FrameSeries | None = None   # one bin frame by frame, where exit_profile was asked for it

    def centre_index(self) -> int:
        return int(np.argmin(np.abs(self.x)))

    def select(self, mask) -> "Profile":
        return Profile(x=self.x[mask], phi=self.phi[mask], v_y=self.v_y[mask], flux=self.flux[mask],
                       weight=self.weight[mask], frames=self.frames, series=self.series)

    def integrated_flow_rate(self, spacing: float, thickness: float) -> float:
        """Q from the profile: -integral of j_y over the exit plane (x by the bin spacing, z by t)."""
        return float(-np.sum(self.flux) * spacing * thickness)


def exit_profile(
    chunks: Iterable[ExitChunk], centres: np.ndarray, kernel: Kernel, thickness: float, density: float,
    series_bin: int | None = None,
) -> Profile:
    """Pool the coarse-grained sums over all frames of the chunks; with series_bin (an index into
    centres), keep that bin's sums frame by frame too (Profile.series), from the same weights, so
    that their frame average is the pooled value exactly."""
    sum_v = np.zeros_like(centres)
    sum_m = np.zeros_like(centres)
    sum_mv = np.zeros_like(centres)
    frame_v, frame_m, frame_mv = [], [], []
    frames = 0
    for ch in chunks:
        first, frames = frames, frames + ch.frames
        if len(ch.diameter) == 0:
            for part in (frame_v, frame_m, frame_mv) if series_bin is not None else ():
                part.append(np.zeros(ch.frames))
            continue
        w = kernel.weights(
            ch.position[:, 0, None] - centres[None, :], ch.position[:, 1, None], thickness
        )  # [G, B]
        volume = math.pi * ch.diameter**3 / 6.0
        mass = grain_mass(ch.diameter, density)
        sum_v += volume @ w
        sum_m += mass @ w
        sum_mv += (mass * ch.velocity[:, 1]) @ w
        if series_bin is not None:
            # chunks are consecutive blocks of frames: ch.frame - first indexes the block
            wc, f = w[:, series_bin], ch.frame - first
            frame_v.append(np.bincount(f, weights=volume * wc, minlength=ch.frames))
            frame_m.append(np.bincount(f, weights=mass * wc, minlength=ch.frames))
            frame_mv.append(np.bincount(f, weights=mass * ch.velocity[:, 1] * wc, minlength=ch.frames))
    if frames == 0:
        raise ValueError("no frames to coarse-grain")
    with np.errstate(invalid="ignore", divide="ignore"):
        v_y = np.where(sum_m > 0, sum_mv / sum_m, np.nan)
    series = None
    if series_bin is not None:
        series = FrameSeries(x=float(centres[series_bin]), phi=np.concatenate(frame_v),
                             weight=np.concatenate(frame_m), momentum=np.concatenate(frame_mv))
    return Profile(x=centres, phi=sum_v / frames, v_y=v_y, flux=sum_mv / frames, weight=sum_m,
                   frames=frames, series=series)


def central_series(series: FrameSeries, s: SampleSet) -> dict:
    """The set's per-frame series (the columns of set=K.series.csv, docs/tables.md): time and the
    cumulative outflow mass of each frame, the flow rate Q over the frame interval that ends at the
    frame (the first from the set's start: consecutive sets join), and the central bin's v_c, phi_c
    and weight M_c (what v_c of the frame rests on). Their frame averages (module docstring,
    frame_average) are the set's Q, v_c and phi_c."""
    mass = np.asarray(s.observables["outflow_mass"], dtype=float)
    if len(mass) != len(series.phi) or len(s.times) != len(series.phi):
        raise SampleSetError(f"{s.path}: {len(series.phi)} frames of exit-region grains but {len(mass)} of "
                         "observables/outflow_mass: the file is not one the solver wrote")
    dt = np.diff(s.times, prepend=s.start_time)
    if not np.all(dt > 0):
        raise SampleSetError(f"{s.path}: frame times do not increase from the set's start_time {s.start_time}")
    return {"frame": np.arange(len(mass)), "time": s.times, "outflow_mass": mass,
            "Q": np.diff(mass, prepend=s.start_outflow_mass) / dt,
            "v_c": series.v_y, "phi_c": series.phi, "weight_c": series.weight}


def frame_average(time, t_start, Q, v_c, phi_c, weight_c) -> dict:
    """The set's Q, v_c and phi_c from its per-frame series (the definitions of the module
    docstring): Q time-weighted, v_c weighted by each frame's mass in the bin, phi_c a plain mean."""
    time, Q, v_c, phi_c, weight_c = (np.asarray(a, dtype=float) for a in (time, Q, v_c, phi_c, weight_c))
    dt = np.diff(time, prepend=t_start)
    seen = weight_c > 0
    total = float(np.sum(weight_c[seen]))
    return {"Q": float(np.sum(Q * dt) / np.sum(dt)),
            "v_c": float(np.sum(weight_c[seen] * v_c[seen]) / total) if total > 0 else math.nan,
            "phi_c": float(np.mean(phi_c))}


def coarse_grain_set(path, kernel: Kernel, spacing: float, x_range: float, chunk_frames: int = 2000):
    """Profile (bins with |x| <= x_range * R; its .series is the central bin frame by frame, for
    central_series), counted flow rate, the flow rate integrated from the mass flux over bins that
    tile the whole aperture (whatever x_range), and set metadata."""
    s = SampleSet(path)
    p = s.parameters
    aperture, thickness = float(p["aperture"]), float(p["thickness"])
    shown = bin_centres(aperture, spacing, x_range)
    n_full = aperture_bins(aperture, spacing)
    n = max(n_full, (len(shown) - 1) // 2)
    centres = spacing * np.arange(-n, n + 1, dtype=float)
    check_support(kernel, centres, p)
    # bin n of the centres is x = 0, the central bin whose v_c and phi_c the set reports
    full = exit_profile(s.exit_chunks(chunk_frames), centres, kernel, thickness, s.density, series_bin=n)
    k = np.arange(-n, n + 1)
    profile = full.select(np.isin(centres, shown))
    scalars = {
        "Q": s.flow_rate(),
        "Q_profile": full.select(np.abs(k) <= n_full).integrated_flow_rate(spacing, thickness),
        "v_c": float(profile.v_y[profile.centre_index()]),
        "phi_c": float(profile.phi[profile.centre_index()]),
        "frames": s.frames,
        "step_start": s.start_step,
        "step_end": s.end_step,
        "t_start": s.start_time,
        "t_end": s.end_time,
        "outflow_start": s.start_outflow_mass,
        "outflow_end": float(s.observables["outflow_mass"][-1]),
        "max_overlap": float(np.max(s.observables["max_overlap"])) if "max_overlap" in s.observables else math.nan,
    }
    return profile, scalars, s


# -- the coarse-graining job's tables (workflow/scripts/coarse_grain.py) ---------------------------
def set_tables(profile, scalars, s, keys):
    """The rows a set contributes: its profile (one row a bin, x also over R) and its scalars with the
    aperture-mean solid fraction (claim 6) and the solver's version, each led by the run's keys."""
    radius = float(s.parameters["aperture"]) / 2.0
    profile_columns = {**keys, "x": profile.x, "x_over_R": profile.x / radius, "phi": profile.phi,
                       "v_y": profile.v_y, "flux": profile.flux, "weight": profile.weight}
    row = {**keys, **scalars, "phi_mean": float(np.mean(profile.phi)),
           "solver_version": s.parameters.get("solver_version", "")}
    return profile_columns, row


def write_columns(path, columns):
    """CSV from equal-length columns (scalars are repeated; floats as repr, integer arrays stay integers)."""
    import csv

    n = max((len(v) for v in columns.values() if isinstance(v, np.ndarray)), default=1)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(columns)
        for i in range(n):
            w.writerow([repr(v[i].item()) if isinstance(v, np.ndarray) else v for v in columns.values()])
