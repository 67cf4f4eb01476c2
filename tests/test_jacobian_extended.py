"""The extended model's exact df/dy (``extended.jac``) and the variational route built on it."""
import jacobian_checks as jc
import numpy as np
import pytest

import frontal.analysis.orbits as O
from frontal import BENCHMARK
from frontal.analysis.orbits import MapContext, periodic_orbit
from frontal.dynamics.layout import P_KP_ANK, P_SWING_DS, P_VARIANT
from frontal.dynamics.models import _engine_extended, extended

OMEGA = 20.0
CONTROLS = {"passive": None, "active": {"kp_ankle": 150.0}, "swing_pd_ds": {"swing_pd_double_support": True}}


def _ctx(control):
    ctx = MapContext.build(BENCHMARK, "extended", OMEGA, control=CONTROLS[control])
    # the cases are what they say they are
    assert (ctx.p[P_KP_ANK] > 0) == (control == "active")
    assert (ctx.p[P_SWING_DS] > 0) == (control == "swing_pd_ds")
    return ctx


@pytest.fixture(scope="module")
def cycles():
    """Recorded states of one stride of each control's cycle: (t, y, phase, psi, p)."""
    out = {}
    for control in CONTROLS:
        ctx = _ctx(control)
        r = periodic_orbit(BENCHMARK, "extended", OMEGA, control=CONTROLS[control],
                           multipliers=False)
        assert r.exists
        rec = ctx.flow(r.state, record=True)
        n = int(rec[12])
        out[control] = (np.asarray(rec[8])[:n], np.asarray(rec[9])[:n], np.asarray(rec[10])[:n],
                        np.asarray(rec[11])[:n], ctx.p)
    return out


def _states(cycle, phase, n=30, seed=0):
    """Recorded states of ``phase`` on the cycle, perturbed (5 mm, 0.02 rad, 5 % of the rates)."""
    t, Y, ph, psi, p = cycle
    idx = np.flatnonzero(ph == phase)
    assert idx.size > 0
    rng = np.random.default_rng(seed + phase)
    for i in rng.choice(idx, size=n):
        y = Y[i] + rng.normal(0.0, [5e-3, 0.02, 0.02, 5e-3, 0.02] + [0.05] * 5)
        y[5:] += 0.05 * rng.normal(size=5) * np.abs(Y[i, 5:])
        yield t[i], y, psi[i]


def _rhs(phase, t, y, psi, p):
    return jc.rhs(extended, 10, phase, t, y, psi, p)


def _central(phase, t, y, psi, p, rel=1e-6):
    return jc.central(extended, 10, phase, t, y, psi, p, rel)


def _jac(phase, t, y, psi, p):
    return jc.jac(extended, 10, phase, t, y, psi, p)


@pytest.mark.parametrize("control", list(CONTROLS) + ["locked"])
@pytest.mark.parametrize("phase", [extended.SS, extended.DS])
def test_jac_equals_central_differences_of_rhs(cycles, phase, control):
    if control == "locked":  # PDs on the hip joint angles (the reduction check's variant)
        cycle = cycles["active"]
        p = cycle[4].copy()
        p[P_VARIANT] = extended.LOCKED
    else:
        cycle = cycles[control]
        p = cycle[4]
    worst = 0.0
    for t, y, psi in _states(cycle, phase):
        A = _jac(phase, t, y, psi, p)
        A_fd = _central(phase, t, y, psi, p)
        assert np.all(np.isfinite(A))
        worst = max(worst, float(np.max(np.abs(A - A_fd) / (1.0 + np.abs(A_fd)))))
    # central differences at 1e-6 are good to ~1e-8 here (entries reach ~1e4);
    # a missing term (a gain, the damping, dM, dh, the constraint) is far larger
    assert worst < 1e-6


def test_jac_structure():
    """The kinematic rows; the swing PD's columns switched off in double support by default."""
    ctx = _ctx("passive")
    y = np.array([0.86, 0.02, 0.01, 0.77, -0.04, 0.03, -0.6, -3.6, -4.2, -4.1])
    for phase in (extended.SS, extended.DS):
        A = _jac(phase, 0.01, y, 0.0, ctx.p)
        assert np.array_equal(A[:5], np.hstack([np.zeros((5, 5)), np.eye(5)]))
    A = np.zeros((10, 10))
    extended._force_jac(extended.DS, ctx.p, A)
    assert np.all(A[9] == 0.0)  # the leading leg is passive in double support
    extended._force_jac(extended.SS, ctx.p, A)
    assert A[9, 4] == -ctx.p[extended.P_KP_SW]


def test_variational_rhs_is_f_and_A_phi(cycles):
    """The engine's variational rhs is the exact one and gives [f, A Phi]."""
    t, Y, ph, psi, p = cycles["passive"]
    rng = np.random.default_rng(3)
    for i in rng.choice(len(t), size=6):
        phase = int(ph[i])
        Phi = rng.normal(size=(10, 10))
        ya = np.concatenate([Y[i], Phi.ravel()])
        dya = np.full(110, np.nan)
        _engine_extended.var_rhs(phase, t[i], ya, psi[i], p, dya)
        assert np.array_equal(dya[:10], _rhs(phase, t[i], Y[i], psi[i], p))
        A = _jac(phase, t[i], Y[i], psi[i], p)
        np.testing.assert_allclose(dya[10:].reshape(10, 10), A @ Phi, rtol=1e-12, atol=1e-9)
        assert np.array_equal(ya[10:], Phi.ravel())  # the input is left alone


@pytest.mark.parametrize("control", ["passive", "active"])
def test_variational_jacobian_agrees_with_finite_differences_of_the_map(control):
    r = periodic_orbit(BENCHMARK, "extended", OMEGA, control=CONTROLS[control],
                       multipliers=False)
    assert r.exists
    ctx = MapContext.build(BENCHMARK, "extended", OMEGA, control=CONTROLS[control],
                           rtol=1e-12, atol=1e-14)
    J_var = O.jacobian_variational(ctx, r.state)
    errs = []
    for step in (1e-3, 3e-4, 1e-4):  # larger steps leave the walking-cycle region
        old = O.FD_STEP
        O.FD_STEP = step
        try:
            errs.append(np.max(np.abs(O.jacobian_fd(ctx, r.state) - J_var)))
        finally:
            O.FD_STEP = old
    assert errs[1] < errs[0] and errs[2] < errs[1]
    assert errs[2] < 1e-6
