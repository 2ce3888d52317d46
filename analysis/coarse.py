"""Coarse graining at the exit plane y = 0 (the paper's Heaviside kernel, a Gaussian as an option).

A bin is centred at (x_c, 0) and spans the whole thickness t. With the kernel W (a density: its integral
over x and y is 1, and it is divided by t so that its integral over the volume is 1), pooled over the F
frames of a set:

    solid fraction  phi(x_c) = sum_frames sum_i V_i W(x_i - x_c, y_i) / F
    velocity        v_y(x_c) = sum W m_i v_y,i / sum W m_i          (mass-weighted)
    mass flux       j_y(x_c) = sum W m_i v_y,i / F

For the Heaviside kernel W = 1 / (w^2 t) inside the box |x - x_c| < w/2, |y| < w/2, which is the notes'
reading of the paper: volumes of the grains whose centres are in the box over the box volume, and the
mass-weighted mean velocity of those grains. Every step is vectorised over grains: a chunk of frames is
flattened and weighted against all bins at once.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable

import numpy as np

from .h5md import ExitChunk, SampleSet, grain_mass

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
class Profile:
    x: np.ndarray         # bin centres [B]
    phi: np.ndarray       # solid fraction [B]
    v_y: np.ndarray       # mass-weighted vertical velocity [B] (NaN where no grain was seen)
    flux: np.ndarray      # mass flux density j_y [B]
    weight: np.ndarray    # sum of W m over the set [B] (how much mass the velocity rests on)
    frames: int

    def centre_index(self) -> int:
        return int(np.argmin(np.abs(self.x)))

    def select(self, mask) -> "Profile":
        return Profile(x=self.x[mask], phi=self.phi[mask], v_y=self.v_y[mask], flux=self.flux[mask],
                       weight=self.weight[mask], frames=self.frames)

    def integrated_flow_rate(self, spacing: float, thickness: float) -> float:
        """Q from the profile: -integral of j_y over the exit plane (x by the bin spacing, z by t)."""
        return float(-np.sum(self.flux) * spacing * thickness)


def exit_profile(
    chunks: Iterable[ExitChunk], centres: np.ndarray, kernel: Kernel, thickness: float, density: float
) -> Profile:
    """Pool the coarse-grained sums over all frames of the chunks."""
    sum_v = np.zeros_like(centres)
    sum_m = np.zeros_like(centres)
    sum_mv = np.zeros_like(centres)
    frames = 0
    for ch in chunks:
        frames += ch.frames
        if len(ch.diameter) == 0:
            continue
        w = kernel.weights(
            ch.position[:, 0, None] - centres[None, :], ch.position[:, 1, None], thickness
        )  # [G, B]
        volume = math.pi * ch.diameter**3 / 6.0
        mass = grain_mass(ch.diameter, density)
        sum_v += volume @ w
        sum_m += mass @ w
        sum_mv += (mass * ch.velocity[:, 1]) @ w
    if frames == 0:
        raise ValueError("no frames to coarse-grain")
    with np.errstate(invalid="ignore", divide="ignore"):
        v_y = np.where(sum_m > 0, sum_mv / sum_m, np.nan)
    return Profile(x=centres, phi=sum_v / frames, v_y=v_y, flux=sum_mv / frames, weight=sum_m,
                   frames=frames)


def coarse_grain_set(path, kernel: Kernel, spacing: float, x_range: float, chunk_frames: int = 2000):
    """Profile (bins with |x| <= x_range * R), counted flow rate, the flow rate integrated from the
    mass flux over bins that tile the whole aperture (whatever x_range), and set metadata."""
    s = SampleSet(path)
    p = s.parameters
    aperture, thickness = float(p["aperture"]), float(p["thickness"])
    shown = bin_centres(aperture, spacing, x_range)
    n_full = aperture_bins(aperture, spacing)
    n = max(n_full, (len(shown) - 1) // 2)
    centres = spacing * np.arange(-n, n + 1, dtype=float)
    check_support(kernel, centres, p)
    full = exit_profile(s.exit_chunks(chunk_frames), centres, kernel, thickness, s.density)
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
