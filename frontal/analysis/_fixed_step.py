"""The fixed-step pieces both linear theories share (:mod:`frontal.analysis.linear`,
:mod:`frontal.analysis.linear_sway`): a classical Runge-Kutta step, the Illinois
locator of a guard's zero within a step, and the Newton-Broyden fixed-point solver of
a cheap section map.

``deriv(phase, t, y, psi, p, with_phi, flags, a31, dy, work)`` writes the rate of the
reference state (and, with ``with_phi``, of the monodromy stored after it) into ``dy``,
with ``work`` (``nwork`` values, one array for the four stages of a step) as scratch;
``guards(phase, t, y, psi, p, flags, g)`` writes the phase's two guards into ``g``.
Each theory builds its own compiled steps from its pair with :func:`make_steps`.
"""
from __future__ import annotations

import math

import numpy as np

from ..dynamics import status as st
from ..dynamics._jit import njit


def make_steps(deriv, guards, nwork):
    """The compiled ``(rk4, locate, advance)`` of a theory's ``deriv`` and ``guards``.

    ``rk4(phase, t, y, h, psi, p, with_phi, flags, a31, out)`` is one classical
    Runge-Kutta step of length ``h`` from ``(t, y)`` into ``out``;
    ``locate(phase, t, y, h, psi, p, flags, a31, k)`` the substep s in (0, h] at which
    guard ``k`` crosses zero (Illinois method on the substep of the reference alone);
    ``advance(phase, t, y, h, psi, p, with_phi, flags, a31, ynew)`` a step of at most
    ``h`` cut at the first guard that fires; ``nwork`` the size of ``deriv``'s scratch.
    Each theory builds them once, at import; they are cached on disk as any compiled
    function (the cache key holds which ``deriv`` and ``guards`` they call).
    """

    @njit(cache=True)
    def rk4(phase, t, y, h, psi, p, with_phi, flags, a31, out):
        n = y.size
        k1 = np.empty(n)
        k2 = np.empty(n)
        k3 = np.empty(n)
        k4 = np.empty(n)
        tmp = np.empty(n)
        work = np.empty(nwork)
        deriv(phase, t, y, psi, p, with_phi, flags, a31, k1, work)
        for i in range(n):
            tmp[i] = y[i] + 0.5 * h * k1[i]
        deriv(phase, t + 0.5 * h, tmp, psi, p, with_phi, flags, a31, k2, work)
        for i in range(n):
            tmp[i] = y[i] + 0.5 * h * k2[i]
        deriv(phase, t + 0.5 * h, tmp, psi, p, with_phi, flags, a31, k3, work)
        for i in range(n):
            tmp[i] = y[i] + h * k3[i]
        deriv(phase, t + h, tmp, psi, p, with_phi, flags, a31, k4, work)
        for i in range(n):
            out[i] = y[i] + h * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) / 6.0


    @njit(cache=True)
    def locate(phase, t, y, h, psi, p, flags, a31, k):
        ytmp = np.empty(y.size)
        g = np.empty(2)
        a, b = 0.0, h
        guards(phase, t, y, psi, p, flags, g)
        ga = g[k]
        rk4(phase, t, y, b, psi, p, False, flags, a31, ytmp)
        guards(phase, t + b, ytmp, psi, p, flags, g)
        gb = g[k]
        side = 0
        for _ in range(60):
            s = b - gb * (b - a) / (gb - ga) if gb != ga else 0.5 * (a + b)
            if not (a < s < b):
                s = 0.5 * (a + b)
            rk4(phase, t, y, s, psi, p, False, flags, a31, ytmp)
            guards(phase, t + s, ytmp, psi, p, flags, g)
            gs = g[k]
            if gs == 0.0 or (b - a) < 1e-15 * max(1.0, h):
                break
            if (gs > 0.0) == (ga > 0.0):
                a, ga = s, gs
                if side == -1:
                    gb *= 0.5
                side = -1
            else:
                b, gb = s, gs
                if side == 1:
                    ga *= 0.5
                side = 1
            if abs(gs) < 1e-14 * (1.0 + abs(ga) + abs(gb)) and b - a < 1e-9 * h:
                break
        return b

    @njit(cache=True)
    def advance(phase, t, y, h, psi, p, with_phi, flags, a31, ynew):
        """A step of at most ``h`` from ``(t, y)`` into ``ynew``, cut at the first guard
        to cross zero: returns ``(k, s)``, that guard (-1 if none) and the step taken."""
        g0 = np.empty(2)
        g1 = np.empty(2)
        rk4(phase, t, y, h, psi, p, with_phi, flags, a31, ynew)
        guards(phase, t + h, ynew, psi, p, flags, g1)
        guards(phase, t, y, psi, p, flags, g0)
        kfire = -1
        sfire = h
        for k in range(2):
            if g0[k] >= 0.0 and g1[k] < 0.0:
                s = locate(phase, t, y, h, psi, p, flags, a31, k)
                if kfire < 0 or s < sfire:
                    kfire, sfire = k, s
        if kfire >= 0:
            rk4(phase, t, y, sfire, psi, p, with_phi, flags, a31, ynew)
        return kfire, sfire

    return rk4, locate, advance


def fixed_point(P, z, tol):
    """Fixed point of the section map ``P(z) -> (P(z), status)`` from ``z`` by Newton
    shooting: a finite-difference Jacobian of the cheap map, Broyden-updated while the
    steps converge fast, halved steps where a full one does not lower the residual.

    Returns ``(z, status, residual)``: ``status`` is the map's where it fails, else OK
    when the residual max |P(z) - z| is below ``tol`` (or 1e3 ``tol`` after 30 steps),
    else NO_CONVERGENCE.
    """
    n = z.size
    J = None
    fz, s = P(z)
    res = math.inf
    for _ in range(30):
        if s:
            return z, s, math.inf
        r = fz - z
        res = float(np.max(np.abs(r)))
        if res < tol:
            return z, st.OK, res
        if J is None:  # finite differences; between them Broyden updates (no maps)
            J = np.empty((n, n))
            for j in range(n):
                e = np.zeros(n)
                e[j] = 1e-7 * max(1.0, abs(z[j]))
                fj, sj = P(z + e)
                if sj:
                    return z, st.NO_CONVERGENCE, res
                J[:, j] = (fj - fz) / e[j]
        try:
            dz = -np.linalg.solve(J - np.eye(n), r)
        except np.linalg.LinAlgError:
            return z, st.NO_CONVERGENCE, res
        lam = 1.0
        for _ in range(10):
            zt = z + lam * dz
            ft, s2 = P(zt)
            if s2 == 0 and np.max(np.abs(ft - zt)) < res:
                break
            lam *= 0.5
        rest = float(np.max(np.abs(ft - zt))) if s2 == 0 else math.inf
        if s2 == 0 and lam == 1.0 and rest < 0.2 * res:
            sz = zt - z
            J = J + np.outer((ft - fz) - J @ sz, sz) / float(sz @ sz)
        else:
            J = None  # slow or damped: a fresh Jacobian at the next iterate
        z, fz, s = zt, ft, s2
    res = float(np.max(np.abs(fz - z))) if s == 0 else math.inf  # fz = P(z) already
    return z, (st.OK if res < 1e3 * tol else st.NO_CONVERGENCE), res
