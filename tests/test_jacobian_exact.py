"""The rigid models' exact df/dy (``rigid.jac``) and the variational equations built on it."""
import jacobian_checks as jc
import numpy as np
import pytest

import frontal.analysis.orbits as O
from frontal import BENCHMARK
from frontal.analysis.orbits import MapContext, periodic_orbit
from frontal.dynamics.layout import P_B, P_K, P_KD_ST, P_KP_ST, P_T
from frontal.dynamics.models import _engine_rigid, rigid

MODELS = ["fixed_hip", "fixed_ankle"]
CONTROLS = {"passive": None, "pd": {"kp": 150.0, "kd": 30.0}}
DAMPING = {"damped": BENCHMARK, "undamped": BENCHMARK.replace(damping_ratio=0.0)}


def _p(model, control, damping):
    p = MapContext.build(DAMPING[damping], model, 20.0, control=CONTROLS[control]).p
    # the cases are what they say they are
    assert (p[P_B] > 0) == (damping == "damped")
    assert (p[P_KP_ST] > 0 and p[P_KD_ST] > 0) == (control == "pd")
    return p


def _states(phase, n=40, seed=0):
    """States near walking ones (l ~ 0.85 m, tilt ~0.1 rad), times all over the stride."""
    rng = np.random.default_rng(seed + phase)
    for _ in range(n):
        y = np.array([0.85, 0.0, 0.0, 0.0, 0.8]) + rng.normal(0.0, [0.05, 0.15, 0.4, 0.8, 0.05])
        if phase == rigid.DS:
            y[3] = 0.0
        yield y, rng.uniform(0.0, 1.0), float(rng.choice([0.0, 0.5]))


def _rhs(phase, t, y, psi, p):
    return jc.rhs(rigid, 5, phase, t, y, psi, p)


def _central(phase, t, y, psi, p, rel=1e-5):
    return jc.central(rigid, 5, phase, t, y, psi, p, rel)


def _jac(phase, t, y, psi, p):
    return jc.jac(rigid, 5, phase, t, y, psi, p)


@pytest.mark.parametrize("damping", list(DAMPING))
@pytest.mark.parametrize("control", list(CONTROLS))
@pytest.mark.parametrize("phase", [rigid.SS, rigid.DS])
@pytest.mark.parametrize("model", MODELS)
def test_jac_equals_central_differences_of_rhs(model, phase, control, damping):
    p = _p(model, control, damping)
    worst = 0.0
    for y, u, psi in _states(phase):
        t = u * p[P_T]
        A = _jac(phase, t, y, psi, p)
        A_fd = _central(phase, t, y, psi, p)
        assert np.all(np.isfinite(A))
        worst = max(worst, float(np.max(np.abs(A - A_fd) / (1.0 + np.abs(A_fd)))))
    # central differences at 1e-5 are good to ~1e-9 here; a wrong sign or a
    # missing term (gains, damping, dM, dh) is larger than 1e-3
    assert worst < 1e-6


@pytest.mark.parametrize("model", MODELS)
def test_jac_swing_leg_and_frozen_tilt_entries(model):
    """Entries fixed by the structure: the swing-leg rate -k/b (0 without damping),
    the frozen tilt in double support, the kinematic rows."""
    y, t, psi = np.array([0.86, 0.1, 0.2, -0.3, 0.81]), 0.05, 0.0
    for damping in DAMPING:
        p = _p(model, "pd", damping)
        A = _jac(rigid.SS, t, y, psi, p)
        k, b = p[P_K], p[P_B]
        assert A[4, 4] == (-k / b if b > 0 else 0.0)
        assert np.array_equal(A[0], [0, 0, 1, 0, 0]) and np.array_equal(A[1], [0, 0, 0, 1, 0])
        assert np.all(A[2:4, 4] == 0.0)  # the swing leg does not act on the body
        D = _jac(rigid.DS, t, y, psi, p)
        assert np.all(D[[1, 3]] == 0.0) and np.all(D[:, 3] == 0.0)
        assert np.array_equal(D[4], [0, 0, 1, 0, 0])
        assert D[2, 4] == pytest.approx(-k / p[0])  # the leading leg's spring on the body


@pytest.mark.parametrize("model", MODELS)
def test_variational_rhs_is_f_and_A_phi(model):
    """The engine's allocation-free variational rhs (A built in place) gives [f, A Phi]."""
    p = _p(model, "pd", "damped")
    rng = np.random.default_rng(3)
    for phase in (rigid.SS, rigid.DS):
        for y, u, psi in _states(phase, n=5):
            t = u * p[P_T]
            Phi = rng.normal(size=(5, 5))
            ya = np.concatenate([y, Phi.ravel()])
            dya = np.full(30, np.nan)
            _engine_rigid.var_rhs(phase, t, ya, psi, p, dya)
            assert np.array_equal(dya[:5], _rhs(phase, t, y, psi, p))
            A = _jac(phase, t, y, psi, p)
            np.testing.assert_allclose(dya[5:].reshape(5, 5), A @ Phi, rtol=1e-12, atol=1e-12)
            assert np.array_equal(ya[5:], Phi.ravel())  # the input is left alone


@pytest.mark.parametrize("model,omega", [("fixed_hip", 20.0), ("fixed_ankle", 20.0)])
def test_controlled_variational_jacobian_agrees_with_finite_differences(model, omega):
    control = CONTROLS["pd"]
    r = periodic_orbit(BENCHMARK, model, omega, control=control, jacobian="variational")
    assert r.exists
    ctx = MapContext.build(BENCHMARK, model, omega, control=control, rtol=1e-12, atol=1e-14)
    J_var = O.jacobian_variational(ctx, r.state)
    errs = []
    for step in (1e-2, 1e-3, 1e-4):
        old = O.FD_STEP
        O.FD_STEP = step
        try:
            errs.append(np.max(np.abs(O.jacobian_fd(ctx, r.state, central=True) - J_var)))
        finally:
            O.FD_STEP = old
    assert errs[1] < errs[0] and errs[2] < errs[1]
    assert errs[2] < 1e-6
