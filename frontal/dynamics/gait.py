"""The neutral-length clock l_n(t) (paper Fig. 2, book/conventions.md).

Leg phase phi = (t/T + offset) mod 1. Swing retraction occupies phi in [0, s);
there l_n = l0 - Delta h(phi/s) with h(u) = S(2u) (u <= 1/2), S(2 - 2u)
(u > 1/2) and S(x) = 10x^3 - 15x^4 + 6x^5; elsewhere l_n = l0.
The sinusoid option uses h(u) = (1 - cos 2 pi u) / 2 (Rezazadeh et al. 2015).

Both profiles are C^1 in u (the quintic C^2), but not smooth at their
breakpoints: the quintic's third derivative jumps at phi = 0, s/2 and s, the
sinusoid's second at phi = 0 and s. The integrator ends a step exactly on each
of them (:func:`next_breakpoint`), for both legs' clocks.
"""
from __future__ import annotations

import math

import numpy as np
from ._jit import njit

from .layout import P_DELTA, P_L0, P_PROFILE, P_S, P_T


@njit(cache=True)
def _shape(u, profile):
    """h(u) and dh/du for u in [0, 1]."""
    if profile == 1:  # sinusoid
        return 0.5 * (1.0 - math.cos(2.0 * math.pi * u)), math.pi * math.sin(2.0 * math.pi * u)
    if u <= 0.5:
        x = 2.0 * u
        return x * x * x * (10.0 - 15.0 * x + 6.0 * x * x), 2.0 * 30.0 * x * x * (1.0 - x) ** 2
    x = 2.0 - 2.0 * u
    return x * x * x * (10.0 - 15.0 * x + 6.0 * x * x), -2.0 * 30.0 * x * x * (1.0 - x) ** 2


@njit(cache=True)
def neutral_length(phase, p):
    """Neutral length l_n (m) and its rate dl_n/dt (m/s) at leg phase ``phase``.

    ``p`` is the packed parameter vector (see :mod:`frontal.dynamics.layout`).
    """
    phi = phase - math.floor(phase)
    s = p[P_S]
    if phi >= s:
        return p[P_L0], 0.0
    h, dh = _shape(phi / s, p[P_PROFILE])
    return p[P_L0] - p[P_DELTA] * h, -p[P_DELTA] * dh / (s * p[P_T])


BREAK_TOL = 1e-12
"""Breakpoints closer than this (relative to max(1, |t|), s) to ``t`` count as reached."""


@njit(cache=True)
def next_breakpoint(t, psi, p):
    """The first time after ``t`` (s) at which either leg's clock is on a breakpoint.

    The two clocks are t/T + psi and t/T + psi + 1/2 (the stance and the swing
    leg, in either order); the breakpoints are at phase 0, s/2 (quintic only)
    and s. Breakpoints within :data:`BREAK_TOL` of ``t`` are not returned.
    Returns ``inf`` when the profile is flat (zero retraction depth).
    """
    if p[P_DELTA] == 0.0:
        return math.inf
    T = p[P_T]
    s = p[P_S]
    x = t / T + psi
    tol = BREAK_TOL * max(1.0, abs(t))
    best = math.inf
    nb = 2 if p[P_PROFILE] == 1 else 3
    for leg in range(2):
        for j in range(nb):
            # breakpoint phase b of the leg with offset leg / 2: x + leg/2 = b (mod 1)
            if j == 0:
                b = 0.0
            elif j == nb - 1:
                b = s
            else:
                b = 0.5 * s
            c = b - 0.5 * leg
            tb = (math.floor(x - c) + 1.0 + c - psi) * T
            if tb <= t + tol:
                tb += T
            elif tb - T > t + tol:  # round-off in floor: an earlier one is still ahead
                tb -= T
            if tb < best:
                best = tb
    return best


def neutral_profile(params, omega, t, offset=0.0):
    """Vectorised neutral length and rate for plotting.

    Parameters
    ----------
    params : ModelParams
    omega : float
        Stride frequency omega_s (rad/s); period T = 2 pi / omega_s.
    t : array_like
        Times (s).
    offset : float
        Phase offset of the leg (0 = swing starts at t = 0; the other leg runs 0.5).

    Returns
    -------
    ln, ln_dot : ndarray
        Neutral length (m) and its time derivative (m/s).
    """
    from .layout import pack

    p = pack(params, omega)
    t = np.asarray(t, dtype=float)
    flat = t.ravel()
    ln = np.empty_like(flat)
    lnd = np.empty_like(flat)
    T = p[P_T]
    for i, ti in enumerate(flat):
        ln[i], lnd[i] = neutral_length(ti / T + offset, p)
    return ln.reshape(t.shape), lnd.reshape(t.shape)
