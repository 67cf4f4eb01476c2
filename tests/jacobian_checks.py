"""Helpers shared by the exact-Jacobian tests: a model module's rhs, its central
differences and its ``jac`` as plain arrays."""
from __future__ import annotations

import numpy as np


def rhs(module, n, phase, t, y, psi, p):
    """``module.rhs`` as a function returning dy/dt (n states)."""
    dy = np.empty(n)
    module.rhs(phase, t, y, psi, p, dy)
    return dy


def central(module, n, phase, t, y, psi, p, rel):
    """Central differences of ``module.rhs`` in each state (relative step ``rel``)."""
    A = np.empty((n, n))
    for j in range(n):
        h = rel * max(1.0, abs(y[j]))
        a, b = y.copy(), y.copy()
        a[j] += h
        b[j] -= h
        A[:, j] = (rhs(module, n, phase, t, a, psi, p) - rhs(module, n, phase, t, b, psi, p)) / (2 * h)
    return A


def jac(module, n, phase, t, y, psi, p):
    """``module.jac`` into a NaN-filled matrix: jac must fill every entry (the engine
    hands it stale memory)."""
    A = np.full((n, n), np.nan)
    module.jac(phase, t, y, psi, p, A)
    return A
