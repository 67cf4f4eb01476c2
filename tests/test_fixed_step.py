"""The fixed-step pieces both linear theories share (frontal.analysis._fixed_step)."""
import math

import numpy as np

from frontal.analysis._fixed_step import fixed_point, make_steps
from frontal.dynamics import status as st
from frontal.dynamics._jit import njit


@njit(cache=False)
def _osc(phase, t, y, psi, p, with_phi, flags, a31, dy, work):
    dy[0] = y[1]
    dy[1] = -p[0] * y[0]


@njit(cache=False)
def _osc_guards(phase, t, y, psi, p, flags, g):
    g[0] = y[0]   # position crosses zero (from above)
    g[1] = 1.0


_rk4, _locate, _ = make_steps(_osc, _osc_guards, 1)


def _run(n, w=2.0, T=1.0):
    y, out, p = np.array([1.0, 0.0]), np.empty(2), np.array([w * w])
    h = T / n
    for i in range(n):
        _rk4(0, i * h, y, h, 0.0, p, False, 0, 0.0, out)
        y = out.copy()
    return y


def test_rk4_is_fourth_order():
    exact = np.array([math.cos(2.0), -2.0 * math.sin(2.0)])
    e1, e2 = (np.max(np.abs(_run(n) - exact)) for n in (20, 40))
    assert 14.0 < e1 / e2 < 18.0  # 2^4 = 16


def test_locate_finds_the_zero_within_a_step():
    p = np.array([4.0])  # cos(2 t) crosses zero at t = pi / 4
    t0, h = 0.7, 0.2
    y0 = np.array([math.cos(2 * t0), -2 * math.sin(2 * t0)])
    s = _locate(0, t0, y0, h, 0.0, p, 0, 0.0, 0)
    assert abs(t0 + s - math.pi / 4) < 1e-6  # the RK4 substep's error, not the locator's


def test_fixed_point_converges_and_reports_failure():
    A = np.array([[0.5, 0.2], [-0.1, 0.3]])
    c = np.array([1.0, -2.0])
    z, s, res = fixed_point(lambda x: (A @ x + c, st.OK), np.zeros(2), 1e-12)
    assert s == st.OK and res < 1e-12
    assert np.allclose(z, np.linalg.solve(np.eye(2) - A, c), atol=1e-11)
    z, s, res = fixed_point(lambda x: (x, st.FLIGHT), np.zeros(2), 1e-12)
    assert s == st.FLIGHT and res == math.inf
