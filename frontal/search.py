"""Minimum stride frequency (continuation) and minimum hip width (bisection).

Conventions (book/conventions.md): follow the cycle from a high frequency downwards, each solve
warm-started from the previous one; omega_s,min is the lower edge of the
first stable interval met on the way down, refined to 0.01 rad/s or better.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from . import status as st
from . import validation
from .models import get_model
from .orbits import OrbitResult, periodic_orbit
from .params import ModelParams


@dataclass
class MinFrequencyResult:
    """Outcome of :func:`min_stride_frequency`.

    Attributes
    ----------
    omega : float
        omega_s,min (rad/s): the lowest stable frequency found (the stable
        side of ``bracket``); ``nan`` when no stable cycle was met.
    bracket : (float, float)
        (unstable or lost, stable) frequencies around the edge (rad/s).
    crossing : str
        How stability ended below ``omega``: ``"flip"`` (multiplier through -1),
        ``"fold"`` (+1), ``"complex"`` (a complex pair), or ``"lost"`` when the
        cycle stopped being a walking cycle first (see ``reason``).
    reason : str
        Why the branch ended below the edge when ``crossing == "lost"``
        (for example flight), else the status of the unstable neighbour.
    orbit : OrbitResult
        The stable orbit at ``omega``.
    upper_edge : float
        Upper edge of the stable band (rad/s), ``nan`` if the band reaches the
        top of the scan (``omega_max``).
    branch : pandas.DataFrame
        Every solve: omega, max_multiplier, stable, status, reason, dominant.
    """

    model: str
    params: ModelParams
    omega: float
    bracket: tuple
    crossing: str
    reason: str
    orbit: OrbitResult | None
    upper_edge: float
    omega_max: float
    branch: pd.DataFrame = field(repr=False)
    control: dict | None = None
    nmaps: int = 0

    @property
    def omega_hz(self) -> float:
        return self.omega / (2 * math.pi)

    @property
    def found(self) -> bool:
        return math.isfinite(self.omega)

    @property
    def at_scan_limit(self) -> bool:
        """True when the cycle was stable down to ``omega_min`` of the scan: then
        ``omega`` is an upper bound on omega_s,min, not an edge."""
        return self.found and self.crossing == "none"

    def to_dict(self) -> dict:
        return {"model": self.model, "omega_min": self.omega, "omega_min_hz": self.omega_hz,
                "bracket_low": self.bracket[0], "bracket_high": self.bracket[1],
                "crossing": self.crossing, "reason": self.reason,
                "upper_edge": self.upper_edge, "omega_max": self.omega_max,
                "at_scan_limit": self.at_scan_limit,
                "max_multiplier_at_edge": self.orbit.max_multiplier if self.orbit else math.nan,
                "nmaps": self.nmaps, "found": self.found}

    def plot(self, ax=None):
        """Largest |multiplier| along the scanned branch, with the edge marked."""
        import matplotlib.pyplot as plt

        ax = ax or plt.gca()
        b = self.branch.sort_values("omega")
        ok = b[b.status == 0]
        ax.plot(ok.omega, ok.max_multiplier, ".-", label=f"{self.model}")
        ax.axhline(1.0, color="k", lw=0.8)
        if self.found:
            ax.axvline(self.omega, color="C3", ls="--", lw=0.8)
        ax.set_xlabel(r"stride frequency $\omega_s$ (rad/s)")
        ax.set_ylabel(r"largest $|\mu|$")
        return ax

    def __repr__(self):
        return (f"MinFrequencyResult({self.model}: omega_min={self.omega:.3f} rad/s "
                f"({self.omega_hz:.3f} Hz), crossing={self.crossing}, "
                f"upper_edge={self.upper_edge:.3f}, reason={self.reason!r})")


def _row(r: OrbitResult) -> dict:
    return {"omega": r.omega, "max_multiplier": r.max_multiplier, "stable": r.stable,
            "status": r.status, "reason": st.SHORT.get(r.status, str(r.status)),
            "dominant": r.crossing if r.exists else "none"}


def default_omega_max(params: ModelParams) -> float:
    """Top of the downward scan: 2.5 x the paper's prediction omega_n + omega_p."""
    return 2.5 * (params.natural_frequency + params.pendulum_frequency)


def _bisect(solve, stable, other, resolution):
    """Narrow a (stable, not stable) pair of orbits to ``resolution`` rad/s."""
    while abs(stable.omega - other.omega) > resolution:
        r = solve(0.5 * (stable.omega + other.omega), stable.state, stable.jacobian)
        if r.stable:
            stable = r
        else:
            other = r
    return stable, other


def min_stride_frequency(params: ModelParams, model="fixed_hip", control=None,
                         omega_max=None, omega_min=None, step=None, resolution=0.01,
                         rtol=None, atol=None, orbit_fn=None) -> MinFrequencyResult:
    """Minimum stride frequency omega_s,min for a stable symmetric cycle.

    Parameters
    ----------
    params : ModelParams
    model : str
        ``"fixed_hip"``, ``"fixed_ankle"`` or ``"extended"``.
    control : dict, optional
        Active stance control gains (see :func:`frontal.periodic_orbit`).
    omega_max : float, optional
        Where the downward continuation starts (rad/s); default
        :func:`default_omega_max`.
    omega_min : float, optional
        Where it gives up (rad/s); default 0.2 x omega_max.
    step : float, optional
        Continuation step (rad/s); default omega_max / 60. Halved (down to
        ``resolution``) when a solve fails, so the branch is followed closely.
    resolution : float
        Width of the final bracket around the edge (rad/s), default 0.01.
    orbit_fn : callable, optional
        Orbit solver with the signature of :func:`frontal.periodic_orbit`
        (default); :mod:`frontal.reference` passes its SciPy route here.

    Returns
    -------
    MinFrequencyResult
    """
    validation.check_search(params, model, control=control, omega_max=omega_max, omega_min=omega_min, step=step, resolution=resolution, rtol=rtol, atol=atol)  # noqa: E501
    model = get_model(model)
    if resolution <= 0 or not math.isfinite(resolution):
        raise ValueError(f"resolution must be > 0 rad/s, got {resolution!r}")
    omega_max = default_omega_max(params) if omega_max is None else float(omega_max)
    omega_min = 0.2 * omega_max if omega_min is None else float(omega_min)
    if not (0 < omega_min < omega_max):
        raise ValueError(f"need 0 < omega_min < omega_max, got {omega_min!r}, {omega_max!r}")
    step = omega_max / 60 if step is None else float(step)
    kw = {"control": control, "describe_orbit": False}
    if rtol is not None:
        kw["rtol"] = rtol
    if atol is not None:
        kw["atol"] = atol
    rows = []
    nmaps = 0

    orbit = orbit_fn or periodic_orbit

    def solve(omega, guess, J=None):
        nonlocal nmaps
        r = orbit(params, model, omega, guess=guess, _jacobian=J, **kw)
        if not r.exists and J is not None:
            # a stale chord matrix can fail where a fresh Jacobian succeeds; a
            # fresh start (guess=None) is not tried: it may jump to another branch
            nmaps += r.nmaps
            r = orbit(params, model, omega, guess=guess, **kw)
        nmaps += r.nmaps
        rows.append(_row(r))
        return r

    # 1. walk down from omega_max until the first stable cycle, then on until it is lost
    omega = omega_max
    prev = solve(omega, None)
    first_stable = prev if prev.stable else None
    above_unstable = None if prev.stable else prev  # last non-stable point above the band
    last_stable = first_stable
    below = None
    h = step
    while omega - h >= omega_min:
        om = omega - h
        guess = prev.state if prev.exists else None
        r = solve(om, guess, prev.jacobian if prev.exists else None)
        if not r.exists and prev.exists and h > 4 * resolution:
            h *= 0.5  # refine before declaring the branch lost
            continue
        omega, prev = om, r
        if r.stable:
            if first_stable is None:
                first_stable = r
            last_stable = r
        elif first_stable is None:
            above_unstable = r
        else:
            below = r
            break
        h = min(step, h * 2)

    if last_stable is None:
        b = pd.DataFrame(rows)
        return MinFrequencyResult(model.name, params, math.nan, (math.nan, math.nan), "none",
                                  "no stable cycle between omega_min and omega_max", None,
                                  math.nan, omega_max, b, control, nmaps)

    # 2. bisect the lower edge between `below` (unstable/lost) and last_stable
    lo, hi = below, last_stable
    if lo is not None:
        hi, lo = _bisect(solve, hi, lo, resolution)
    if lo is None:
        crossing, reason, lo_omega = "none", "stable down to omega_min", omega_min
    elif lo.exists:
        crossing, reason, lo_omega = lo.crossing, "ok", lo.omega
    else:
        crossing, reason, lo_omega = "lost", lo.reason, lo.omega

    # 3. the upper edge, where the scan met an unstable cycle above the band
    upper = math.nan
    if above_unstable is not None:
        upper = _bisect(solve, first_stable, above_unstable, resolution)[0].omega

    branch = pd.DataFrame(rows).sort_values("omega", ascending=False, ignore_index=True)
    if hi.exists:  # durations and step width for the reported edge orbit only
        from .orbits import MapContext, describe

        ctx = MapContext.build(params, model, hi.omega, control,
                               **{k: v for k, v in kw.items() if k in ("rtol", "atol")})
        hi.durations, hi.step_width = describe(ctx, hi.state)
    return MinFrequencyResult(model.name, params, hi.omega, (lo_omega, hi.omega), crossing,
                              reason, hi, upper, omega_max, branch, control, nmaps)


def has_stable_cycle(params: ModelParams, model="fixed_hip", **kw) -> bool:
    return min_stride_frequency(params, model, **kw).found


def min_hip_width(params: ModelParams, model="fixed_hip", lo=0.01, hi=None, resolution=1e-3,
                  **kw) -> float:
    """Smallest hip width (m) at which a stable cycle exists at some stride frequency.

    Bisection on ``hip_width`` between ``lo`` and ``hi`` (default: 2 x the
    current width) with :func:`min_stride_frequency` as the test. Assumes one
    threshold in between (paper §"Effect of hip width"); returns ``nan`` if
    ``hi`` has no stable cycle, ``lo`` if ``lo`` already has one.
    """
    hi = 2 * params.hip_width if hi is None else float(hi)
    if not (0 < lo < hi):
        raise ValueError(f"need 0 < lo < hi for hip_width bounds, got {lo!r}, {hi!r}")
    if not has_stable_cycle(params.replace(hip_width=hi), model, **kw):
        return math.nan
    if has_stable_cycle(params.replace(hip_width=lo), model, **kw):
        return lo
    while hi - lo > resolution:
        mid = 0.5 * (lo + hi)
        if has_stable_cycle(params.replace(hip_width=mid), model, **kw):
            hi = mid
        else:
            lo = mid
    return hi
