"""Exact (variational) Poincare Jacobian of the extended model against finite differences."""
import numpy as np
import pytest

import frontal.analysis.orbits as O
from frontal import BENCHMARK
from frontal.analysis.orbits import MapContext, periodic_orbit


@pytest.fixture(scope="module")
def orbit():
    r = periodic_orbit(BENCHMARK, "extended", 28.0, jacobian="variational")
    assert r.exists
    return r


def test_extended_variational_agrees_with_finite_differences(orbit):
    ctx = MapContext.build(BENCHMARK, "extended", 28.0, rtol=1e-12, atol=1e-14)
    J_var = O.jacobian_variational(ctx, orbit.state)
    assert J_var is not None
    errs = []
    for step in (1e-3, 3e-4, 1e-4):  # larger steps leave the walking-cycle region
        old = O.FD_STEP
        O.FD_STEP = step
        try:
            errs.append(np.max(np.abs(O.jacobian_fd(ctx, orbit.state) - J_var)))
        finally:
            O.FD_STEP = old
    assert errs[1] < errs[0] and errs[2] < errs[1]
    assert errs[2] < 1e-6  # the Jacobian's entries reach ~10 here


def test_extended_variational_multipliers_do_not_move_with_tolerance(orbit):
    tight = periodic_orbit(BENCHMARK, "extended", 28.0, guess=orbit.state,
                           jacobian="variational", rtol=1e-12, atol=1e-13)
    assert np.max(np.abs(tight.jacobian - orbit.jacobian)) < 1e-6
