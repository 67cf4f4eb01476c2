"""The neutral-length clock l_n(t) (paper Fig. 2, book/conventions.md).

Leg phase phi = (t/T + offset) mod 1. Swing retraction occupies phi in [0, s);
there l_n = l0 - Delta h(phi/s) with h(u) = S(2u) (u <= 1/2), S(2 - 2u)
(u > 1/2) and S(x) = 10x^3 - 15x^4 + 6x^5; elsewhere l_n = l0.
The sinusoid option uses h(u) = (1 - cos 2 pi u) / 2 (Rezazadeh et al. 2015).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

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
