"""The released foot: scuffing is ignored until it has risen above the clearance h_c.

book/conventions.md ("Contact"): a released foot (the trailing foot after liftoff) can
touch down only after it has first cleared h_c; each cycle reports its deepest scuff;
a released foot still below h_c at the Poincare section is not a walking cycle.
"""
import numpy as np
import pytest

from frontal import periodic_orbit
from frontal.analysis.orbits import MapContext
from frontal.dynamics import status as st
from frontal.dynamics.layout import CLEARANCE, P_HC
from frontal.dynamics.params import BENCHMARK
from frontal.book.studies_extended import PARAM_SETS

LIGHT_SOFT = PARAM_SETS["light_soft"]
ACTIVE = {"fixed_hip": {"kp": 150.0}, "fixed_ankle": {"kp": 300.0}, "extended": True}


@pytest.mark.parametrize("model", ["fixed_hip", "fixed_ankle", "extended"])
def test_clearance_is_a_control_option_with_a_checked_range(model):
    ctx = MapContext.build(BENCHMARK, model, 20.0)
    assert ctx.p[P_HC] == CLEARANCE == 1e-3
    ctx = MapContext.build(BENCHMARK, model, 20.0, control={"clearance": 2e-4})
    assert ctx.p[P_HC] == 2e-4
    passive = MapContext.build(BENCHMARK, model, 20.0).p
    alone = ctx.p.copy()
    alone[P_HC] = CLEARANCE
    assert np.array_equal(alone, passive)  # the clearance alone leaves the robot passive
    for bad in (0.0, -1e-3, 0.06, float("nan")):
        with pytest.raises(ValueError, match="clearance"):
            MapContext.build(BENCHMARK, model, 20.0, control={"clearance": bad})


@pytest.mark.parametrize("model", ["fixed_hip", "fixed_ankle", "extended"])
def test_a_half_stride_passes_through_the_clearance_phase(model):
    """Touchdown (kind 1), liftoff (2) into phase 2, clearance (3) back to phase 0, in order;
    the clearance event does not move the state."""
    r = periodic_orbit(BENCHMARK, model, 20.0, describe_orbit=False)
    assert r.exists
    ctx = MapContext.build(BENCHMARK, model, 20.0)
    out = ctx.flow(r.state, record=True)
    kinds = list(out[14][:out[15]])
    assert kinds == [1, 2, 3]
    ph, y, t = out[10][:out[12]], out[9][:out[12]], out[8][:out[12]]
    i = next(i for i in range(1, len(ph)) if ph[i - 1] == 2 and ph[i] == 0)
    assert t[i] == t[i - 1] and np.array_equal(y[i], y[i - 1])
    assert 0 < r.margins["clearance_before_section"].value < r.margins[
        "liftoff_before_section"].value


@pytest.mark.parametrize("model", ["fixed_hip", "extended"])
def test_variational_reset_at_the_clearance_is_the_identity(model):
    """The saltation matrix of the clearance event is I: the sensitivities carry over."""
    from frontal.dynamics.models import _engine_extended, _engine_rigid

    eng = _engine_rigid if model == "fixed_hip" else _engine_extended
    ctx = MapContext.build(BENCHMARK, model, 20.0)
    r = periodic_orbit(BENCHMARK, model, 20.0, describe_orbit=False)
    n = r.state.size
    rng = np.random.default_rng(1)
    phi = rng.normal(size=(n, n))
    ya = np.concatenate([r.state, phi.ravel()])
    before = ya.copy()
    new_phase, kind, status = eng.var_reset(2, 3, 0.01, ya, ctx.psi0, ctx.p)
    assert (new_phase, kind, status) == (0, 3, st.OK)
    assert np.array_equal(ya, before)


@pytest.mark.parametrize("model", ["fixed_hip", "fixed_ankle", "extended"])
def test_cycle_does_not_depend_on_the_clearance_where_the_foot_rises_at_once(model):
    """Where the released foot rises from liftoff on, h_c only says when touchdown is armed:
    the fixed point and its multipliers are the same for h_c = 1 mm and 0.1 mm (to solver
    precision), and the Jacobian through the extra event agrees."""
    a = periodic_orbit(BENCHMARK, model, 20.0, describe_orbit=False)
    b = periodic_orbit(BENCHMARK, model, 20.0, guess=a.state, describe_orbit=False,
                       control={"clearance": 1e-4})
    assert a.exists and b.exists
    assert np.allclose(a.state, b.state, rtol=0, atol=1e-7)
    assert np.allclose(np.sort(np.abs(a.multipliers)), np.sort(np.abs(b.multipliers)),
                       atol=1e-6)
    # the lower clearance is reached earlier, so longer before the section
    assert b.margins["clearance_before_section"].value > \
        a.margins["clearance_before_section"].value > 0


def test_a_foot_still_below_the_clearance_at_the_section_is_not_a_walking_cycle():
    ctx = MapContext.build(BENCHMARK, "fixed_hip", 20.0)
    r = periodic_orbit(BENCHMARK, "fixed_hip", 20.0, describe_orbit=False)
    assert ctx(r.state)[1] == st.OK
    ctx.p[P_HC] = 1.0  # 1 m: never reached (bypasses the option's range on purpose)
    assert ctx(r.state)[1] == st.NOT_CLEARED
    assert st.SHORT[st.NOT_CLEARED] == "not_cleared"
    from frontal.analysis import margins as mg
    assert mg.STATUS_MARGINS[st.NOT_CLEARED] == ("clearance_before_section",)
    assert "swing_lift" not in mg.NAMES


def _height_samples(ctx, x, n=4000):
    """The released foot's lowest height between liftoff and clearance, by brute force:
    flows from the liftoff state to n evenly spaced times."""
    from frontal.analysis.margins import _released_height

    out = ctx.flow(x, record=True)
    ph, t, y, psi = out[10][:out[12]], out[8][:out[12]], out[9][:out[12]], out[11][:out[12]]
    i_lo = next(i for i in range(1, len(ph)) if ph[i - 1] == 1 and ph[i] == 2)
    i_cl = next(i for i in range(i_lo + 1, len(ph)) if ph[i - 1] == 2 and ph[i] == 0)
    ts = np.linspace(t[i_lo], t[i_cl], n)
    return min(_released_height(ctx, y[i_lo], t[i_lo], psi[i_lo], tq) for tq in ts)


def test_scuff_depth_of_the_extended_model_with_stance_pd():
    """Light-soft set, 17.2 rad/s, stance PD on: the released foot starts downwards and dips
    below the ground by a fraction of a micrometre; the reported depth is the dip's bottom
    on the dense output (brute-force sampling agrees) and converges with rtol."""
    depths = []
    guess = None
    for rtol in (1e-10, 1e-12):
        r = periodic_orbit(LIGHT_SOFT, "extended", 17.2, control=True, rtol=rtol,
                           atol=rtol * 1e-2, guess=guess, describe_orbit=False)
        assert r.exists
        guess = r.state
        depths.append(r.scuff_depth)
        if rtol == 1e-10:
            ctx = MapContext.build(LIGHT_SOFT, "extended", 17.2, control=True, rtol=rtol,
                                   atol=rtol * 1e-2)
            brute = _height_samples(ctx, r.state)
            assert brute < 0
            assert r.scuff_depth == pytest.approx(-brute, rel=1e-2)
    assert 1e-10 < depths[0] < 1e-6
    assert depths[1] == pytest.approx(depths[0], rel=1e-2)


def test_scuff_depth_is_zero_where_the_released_foot_rises_at_once():
    r = periodic_orbit(BENCHMARK, "fixed_hip", 20.0, describe_orbit=False)
    assert r.scuff_depth == 0.0
    assert r.to_dict()["scuff_depth"] == 0.0


@pytest.mark.parametrize("name,active", [("benchmark", False), ("benchmark", True),
                                         ("light_soft", False), ("light_soft", True)])
def test_extended_min_frequency_converges_as_the_tolerance_tightens(name, active):
    """The acceptance of the released-foot rule: the extended model's omega_s,min and the
    kind of its lower edge agree across rtol 1e-8 ... 1e-12 to 0.01 rad/s (benchmark and
    light-soft sets, passive and with the paper's stance PDs)."""
    from frontal import min_stride_frequency
    from frontal.book.studies_edges import TOLERANCE_AGREEMENT, TOLERANCES

    params = BENCHMARK if name == "benchmark" else LIGHT_SOFT
    res = [min_stride_frequency(params, "extended", control=ACTIVE["extended"] if active
                                else None, rtol=rtol, atol=rtol * 1e-2)
           for rtol in TOLERANCES]
    omegas = [r.omega for r in res]
    kinds = {r.edge.kind for r in res}
    assert all(np.isfinite(omegas)) and len(kinds) == 1, (omegas, kinds)
    assert max(omegas) - min(omegas) <= TOLERANCE_AGREEMENT, omegas
    assert "solver_failure" not in kinds
    assert TOLERANCE_AGREEMENT == 0.01 and TOLERANCES == (1e-8, 1e-9, 1e-10, 1e-11, 1e-12)
