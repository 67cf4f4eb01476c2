"""The extended model's fast route (reduced coordinates) against the general constrained solve.

:func:`frontal.dynamics.models.extended.solve` eliminates the stance foot's
constraint (5x5 reduced mass matrix, unrolled Cholesky) and adds the leading
foot's by a 2x2 Schur complement; :func:`~frontal.dynamics.models.extended.solve_reference`
solves the full [M -J^T; J 0] system of the 7 coordinates by LU. They are
the same equations, so accelerations, ground forces, guards and resets must
agree to round-off at any state, and a whole half stride to the integrator's
own noise.
"""
from __future__ import annotations

import numpy as np
import pytest

from frontal.dynamics.engine import integrate
from frontal.dynamics.layout import P_T
from frontal.dynamics.models import extended as E
from frontal.analysis.orbits import MapContext, periodic_orbit
from frontal.dynamics.params import BENCHMARK

OMEGA = 20.0


def _states(n, seed):
    """Random states around the benchmark cycle's (lengths, angles and rates), both wide and odd."""
    rng = np.random.default_rng(seed)
    base = np.array([0.85, 0.1, 0.05, 0.8, -0.1, 0.1, -0.5, 1.0, 0.3, 2.0])
    scale = np.array([0.1, 0.4, 0.4, 0.1, 0.4, 0.5, 2.0, 3.0, 1.0, 4.0])
    return base + scale * rng.standard_normal((n, 10))


@pytest.fixture(scope="module")
def packed():
    out = []
    for control in (None, True, {"swing_pd_double_support": True}):
        ctx = MapContext.build(BENCHMARK, "extended", OMEGA, control=control)
        out.append(ctx.p)
    return out


@pytest.mark.parametrize("phase", [E.SS, E.DS])
def test_fast_solve_matches_general_kkt(phase, packed):
    """Accelerations (7) and ground forces (4) of both routes agree to 1e-11 (relative)."""
    for p in packed:
        for k, y in enumerate(_states(60, 10 + phase)):
            t = 0.37 * k / 60 * p[P_T]
            a, la = E.solve(phase, t, y, 0.2, p)
            b, lb = E.solve_reference(phase, t, y, 0.2, p)
            assert np.allclose(a, b, rtol=1e-11, atol=1e-11 * (1 + np.max(np.abs(b))))
            assert np.allclose(la, lb, rtol=1e-11, atol=1e-11 * (1 + np.max(np.abs(lb))))
            if phase == E.SS:
                assert la[2] == 0.0 and la[3] == 0.0
            dy_a = np.empty(10)
            dy_b = np.empty(10)
            E.rhs(phase, t, y, 0.2, p, dy_a)
            E.rhs_reference(phase, t, y, 0.2, p, dy_b)
            assert np.allclose(dy_a, dy_b, rtol=1e-11, atol=1e-11 * (1 + np.max(np.abs(dy_b))))
            g_a = np.empty(4)
            g_b = np.empty(4)
            E.guards(phase, t, y, 0.2, p, g_a)
            E.guards_reference(phase, t, y, 0.2, p, g_b)
            assert np.allclose(g_a, g_b, rtol=1e-10, atol=1e-9)


def test_locked_variant_matches(packed):
    """The LOCKED variant (hip PDs on the joint angles) goes through the same fast route."""
    ctx = MapContext.build(BENCHMARK, "extended", OMEGA)
    p = ctx.p.copy()
    from frontal.dynamics.layout import P_VARIANT

    p[P_VARIANT] = E.LOCKED
    for phase in (E.SS, E.DS):
        for y in _states(20, 3):
            a, la = E.solve(phase, 0.05, y, 0.0, p)
            b, lb = E.solve_reference(phase, 0.05, y, 0.0, p)
            assert np.allclose(a, b, rtol=1e-11, atol=1e-11 * (1 + np.max(np.abs(b))))
            assert np.allclose(la, lb, rtol=1e-11, atol=1e-11 * (1 + np.max(np.abs(lb))))


def test_touchdown_reset_matches(packed):
    """The touchdown reset (impact, then the leading foot's force check) agrees on both routes."""
    p = packed[0]
    for y in _states(30, 7):
        ya, yb = y.copy(), y.copy()
        ra = E.reset(E.SS, 0, 0.1, ya, 0.0, p)
        rb = E.reset_reference(E.SS, 0, 0.1, yb, 0.0, p)
        assert ra == rb
        assert np.allclose(ya, yb, rtol=0, atol=1e-12)


def test_half_stride_matches_general_route():
    """One Poincare map from the benchmark cycle: the engine with the general solve gives the
    same state (to 1e-9), times and events as the engine with the fast route."""
    r = periodic_orbit(BENCHMARK, "extended", OMEGA)
    assert r.exists
    ctx = MapContext.build(BENCHMARK, "extended", OMEGA)
    fast = ctx.flow(r.state)
    args = (np.asarray(r.state, dtype=float), 0, ctx.psi0, ctx.p, 0.0, 0.5 * ctx.period,
            ctx.rtol, ctx.atol, 1, False, 100000)
    ref = integrate(E.rhs_reference, E.guards_reference, E.reset_reference, *args)
    assert fast[4] == ref[4] == 0                      # status
    assert fast[5:7] == ref[5:7] == (1, 1)             # one touchdown, one stance switch
    assert np.max(np.abs(fast[0] - ref[0])) < 1e-9
    ev_f, ev_r = fast[13][:fast[15]], ref[13][:ref[15]]
    assert np.max(np.abs(ev_f - ev_r)) < 1e-9           # touchdown and liftoff instants
    assert np.max(np.abs(fast[0] - r.state)) < 1e-7     # and it is the cycle


def test_generated_extended_eom_is_current():
    """frontal/dynamics/models/_eom_extended.py is what the sympy derivation writes (about 20 s of sympy)."""
    from pathlib import Path

    from frontal.dynamics.derive_extended import generate

    path = Path(__file__).resolve().parent.parent / "frontal/dynamics/models/_eom_extended.py"
    assert path.read_text() == generate()
