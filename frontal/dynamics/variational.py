"""Variational equations and saltation matrices: the Poincare map's Jacobian.

The state is augmented with the sensitivity matrix Phi = d y(t) / d y(0):
``[y, Phi.ravel()]``. Along each phase dPhi/dt = A(t) Phi with A = df/dy;
at an event with guard g and reset R the sensitivity jumps by the saltation
matrix (Aizerman & Gantmacher; Hiskens & Pai 2000)

    S = R_y + (f+ - R_y f- - R_t) g_y / (g_y f- + g_t),

which accounts for the event time moving with the initial state. An event whose
reset reports kind 3 (no jump, the same vector field on both sides: the released
foot clearing h_c) has S = I, which :func:`var_reset` applies as such.

A comes from the model itself when it offers ``jac(phase, t, y, psi, p, A)``,
the exact df/dy (all models now: :func:`frontal.dynamics.models.rigid.jac`,
:func:`frontal.dynamics.models.extended.jac`): :func:`var_rhs_exact` then costs
one ``rhs`` and one ``jac`` call per stage and allocates nothing. Otherwise
:func:`var_rhs` forms A by forward differences of ``rhs`` at sqrt(eps)
(n + 1 calls, error ~1e-8). g_y,
R_y and R_t are always central differences of the model's guards and reset
(error ~1e-10). All of these differentiate the model's *algebraic* functions
(no integration inside), unlike finite differences of the whole flow, whose
error is set by the integrator tolerance.

These functions take the model's ``rhs, guards, reset`` (and ``jac``) as their
first arguments; :mod:`frontal.dynamics.engine` generates copies bound to each
model so that numba can cache them, with :func:`var_rhs_exact` in place of
:func:`var_rhs` for models that define ``jac``.
"""
from __future__ import annotations

import math

import numpy as np
from ._jit import njit

H_REL = 1e-6
"""Relative step of the central differences at events (guard gradient, reset derivatives)."""
H_FWD = 1.5e-8
"""Relative step of the forward differences for A = df/dy along the flow (sqrt of eps)."""


@njit(cache=True)
def _dim(L):
    return int((math.sqrt(1.0 + 4.0 * L) - 1.0) / 2.0 + 0.5)


@njit(cache=True)
def var_rhs(rhs, phase, t, ya, psi, p, dya):
    n = _dim(ya.shape[0])
    y = ya[:n].copy()
    f0 = np.empty(n)
    rhs(phase, t, y, psi, p, f0)
    A = np.empty((n, n))
    fp = np.empty(n)
    for j in range(n):
        # forward differences at sqrt(eps): error ~1e-8, half the rhs calls of central ones
        hj = H_FWD * max(1.0, abs(y[j]))
        yj = y[j]
        y[j] = yj + hj
        rhs(phase, t, y, psi, p, fp)
        y[j] = yj
        for i in range(n):
            A[i, j] = (fp[i] - f0[i]) / hj
    for i in range(n):
        dya[i] = f0[i]
    for i in range(n):
        for j in range(n):
            acc = 0.0
            for k in range(n):
                acc += A[i, k] * ya[n + k * n + j]
            dya[n + i * n + j] = acc


@njit(cache=True)
def var_rhs_exact(rhs, jac, phase, t, ya, psi, p, dya):
    n = _dim(ya.shape[0])
    # A is written into the tail of dya (a view, no allocation); row i of
    # A Phi then overwrites row i of A, so that row is first copied to the head
    # of dya, which receives f(y) last. A is mostly zeros (kinematic rows, the
    # swing leg): their terms are skipped.
    A = dya[n:].reshape((n, n))
    jac(phase, t, ya[:n], psi, p, A)
    for i in range(n):
        for k in range(n):
            dya[k] = A[i, k]
        row = n + i * n
        for j in range(n):
            dya[row + j] = 0.0
        for k in range(n):
            a = dya[k]
            if a != 0.0:
                col = n + k * n
                for j in range(n):
                    dya[row + j] += a * ya[col + j]
    rhs(phase, t, ya[:n], psi, p, dya[:n])


@njit(cache=True)
def var_guards(guards, phase, t, ya, psi, p, g):
    n = _dim(ya.shape[0])
    guards(phase, t, ya[:n], psi, p, g)


@njit(cache=True)
def var_reset(rhs, guards, reset, phase, k, t, ya, psi, p):
    n = _dim(ya.shape[0])
    ym = ya[:n].copy()
    yp = ym.copy()
    new_phase, kind, status = reset(phase, k, t, yp, psi, p)
    if kind == 3:
        # a switch of the guards only (no jump, the same vector field on both
        # sides): the saltation matrix is the identity, Phi carries over
        for i in range(n):
            ya[i] = yp[i]
        return new_phase, kind, status
    fm = np.empty(n)
    rhs(phase, t, ym, psi, p, fm)
    # guard gradient and time derivative
    g1 = np.zeros(4)
    g2 = np.zeros(4)
    gy = np.empty(n)
    yt = ym.copy()
    for j in range(n):
        hj = H_REL * max(1.0, abs(ym[j]))
        yt[j] = ym[j] + hj
        guards(phase, t, yt, psi, p, g1)
        yt[j] = ym[j] - hj
        guards(phase, t, yt, psi, p, g2)
        yt[j] = ym[j]
        gy[j] = (g1[k] - g2[k]) / (2.0 * hj)
    ht = H_REL * max(1.0, abs(t))
    guards(phase, t + ht, ym, psi, p, g1)
    guards(phase, t - ht, ym, psi, p, g2)
    gt = (g1[k] - g2[k]) / (2.0 * ht)
    # the reset's derivatives
    Ry = np.empty((n, n))
    a = np.empty(n)
    b = np.empty(n)
    for j in range(n):
        hj = H_REL * max(1.0, abs(ym[j]))
        a[:] = ym
        a[j] += hj
        reset(phase, k, t, a, psi, p)
        b[:] = ym
        b[j] -= hj
        reset(phase, k, t, b, psi, p)
        for i in range(n):
            Ry[i, j] = (a[i] - b[i]) / (2.0 * hj)
    a[:] = ym
    reset(phase, k, t + ht, a, psi, p)
    b[:] = ym
    reset(phase, k, t - ht, b, psi, p)
    Rt = (a - b) / (2.0 * ht)
    psi_new = psi + 0.5 if kind == 2 else psi
    fp = np.empty(n)
    rhs(new_phase, t, yp, psi_new, p, fp)
    denom = 0.0
    for j in range(n):
        denom += gy[j] * fm[j]
    denom += gt
    v = fp - Ry @ fm - Rt
    S = Ry.copy()
    if denom != 0.0:
        for i in range(n):
            for j in range(n):
                S[i, j] += v[i] * gy[j] / denom
    Phi = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            Phi[i, j] = ya[n + i * n + j]
    Phi2 = S @ Phi
    for i in range(n):
        ya[i] = yp[i]
    for i in range(n):
        for j in range(n):
            ya[n + i * n + j] = Phi2[i, j]
    return new_phase, kind, status
