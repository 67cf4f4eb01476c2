"""The linear theory about the swaying reference (frontal.analysis.linear_sway): it is the
upright theory with its terms off, and with them on it meets the full model's multipliers."""
import numpy as np
import pytest

from frontal import BENCHMARK, periodic_orbit
from frontal.analysis import linear as L
from frontal.analysis import linear_sway as LS
from frontal.analysis.orbits import map_inputs
from frontal.dynamics.models import rigid

MODELS = ["fixed_hip", "fixed_ankle"]


def match_error(a, b):
    """Largest distance between two multiplier sets, paired nearest-first."""
    b = list(b)
    err = 0.0
    for x in a:
        j = int(np.argmin([abs(x - y) for y in b]))
        err = max(err, abs(x - b.pop(j)))
    return err


def three(params, model, omega):
    """Upright theory, swaying theory and the nonlinear cycle (started from the reference)."""
    up = L.linear_multipliers(params, model, omega)
    sw = LS.sway_multipliers(params, model, omega)
    orb = periodic_orbit(params, model, omega, guess=list(sw.reference), describe_orbit=False)
    assert up.exists and sw.exists and orb.exists
    return up, sw, orb


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("omega, control", [(20.0, None), (16.0, None), (18.0, {"kp": 200.0})])
def test_without_its_terms_it_is_the_upright_theory(model, omega, control):
    up = L.linear_multipliers(BENCHMARK, model, omega, control=control)
    none = LS.sway_multipliers(BENCHMARK, model, omega, terms=(), control=control)
    np.testing.assert_allclose(none.monodromy, up.monodromy, atol=1e-8)
    z = up.reference
    np.testing.assert_allclose(none.reference[[0, 2, 4]], z, atol=1e-7)  # two Newton solves
    # ... while every term on moves the lateral multiplier (the sway is not negligible)
    full = LS.sway_multipliers(BENCHMARK, model, omega, control=control)
    assert match_error(full.multipliers, up.multipliers) > 1e-3


@pytest.mark.parametrize("model", MODELS)
def test_tilted_touchdown_terms_match_the_engine(model):
    """The touchdown guard's gradient and the impact's Jacobian at a tilted state equal
    finite differences of the engine's own guard and reset."""
    _, _, p = map_inputs(BENCHMARK, model, 18.0)
    x = np.array([0.86, 0.03, -0.2, 0.4, 0.8])
    gx = np.empty(5)
    Rx = np.empty(25)
    LS._tilted(0, int(p[LS.P_VARIANT]), x, p, gx)
    LS._tilted(1, int(p[LS.P_VARIANT]), x, p, Rx)

    def foot(y):
        g = np.empty(4)
        rigid.guards(0, 0.0, y, 0.3, p, g)
        return g[0]

    def impact(y):
        y = y.copy()
        rigid.reset(0, 0, 0.0, y, 0.3, p)
        return y

    h = 1e-6
    for j in range(5):
        e = np.zeros(5)
        e[j] = h
        assert gx[j] == pytest.approx((foot(x + e) - foot(x - e)) / (2 * h), abs=1e-8)
        col = (impact(x + e) - impact(x - e)) / (2 * h)
        np.testing.assert_allclose(Rx.reshape(5, 5)[:, j], col, atol=1e-8)


@pytest.mark.parametrize("model", MODELS)
def test_agrees_with_the_nonlinear_multipliers_as_the_sway_vanishes(model):
    """Two methods: the swaying theory and the full model's Poincare map. The swaying
    theory's error is second order in the sway, like the upright theory's, but with a
    constant smaller by more than an order of magnitude; the reference's touchdown tilt is
    the true cycle's."""
    errs, ups, sways = [], [], []
    for w in (0.1, 0.05, 0.025):
        up, sw, orb = three(BENCHMARK.replace(hip_width=w), model, 20.0)
        errs.append(match_error(sw.multipliers, orb.multipliers))
        ups.append(match_error(up.multipliers, orb.multipliers))
        sways.append(L.sway_amplitude(orb))
        assert abs(sw.durations["theta_td"]) == pytest.approx(sways[-1], rel=0.01)
    assert errs[0] > errs[1] > errs[2]
    assert errs[0] / errs[2] > 10          # second order: halving the sway twice gives ~16
    for e, u in zip(errs, ups):
        assert e < u / 20


def test_lands_on_the_fixed_hip_edge_at_the_benchmark():
    """Where the upright theory's fixed-hip lateral multiplier is past -1 but the full
    model's is not (16 rad/s), the swaying theory agrees with the full model."""
    up, sw, orb = three(BENCHMARK, "fixed_hip", 16.0)
    assert orb.stable and not up.stable
    assert sw.stable
    assert abs(sw.multipliers[0] - orb.multipliers[0]) < 1e-4
    assert abs(up.multipliers[0] - orb.multipliers[0]) > 1e-2


def test_terms_are_checked():
    with pytest.raises(ValueError, match="terms"):
        LS.sway_multipliers(BENCHMARK, "fixed_hip", 20.0, terms=("gravity",))
    with pytest.raises(ValueError, match="guess"):
        LS.sway_multipliers(BENCHMARK, "fixed_hip", 20.0, guess=[0.85, 0.0, 0.0])
    with pytest.raises(ValueError, match="model"):
        LS.sway_multipliers(BENCHMARK, "extended", 20.0)
    with pytest.raises(ValueError, match="ablate"):
        L.linear_min_stride_frequency(BENCHMARK, "fixed_hip", terms=(), ablate=("timing",))
