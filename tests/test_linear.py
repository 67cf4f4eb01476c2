"""The linear lateral theory (frontal.analysis.linear): derivation, numerics, and agreement with the full model."""
from pathlib import Path

import numpy as np
import pytest

from frontal import BENCHMARK, periodic_orbit
from frontal.analysis import linear as L
from frontal.dynamics.models import rigid
from frontal.analysis.orbits import map_inputs

ROOT = Path(__file__).resolve().parent.parent
MODELS = ["fixed_hip", "fixed_ankle"]


def match_error(a, b):
    """Largest distance between two multiplier sets, paired nearest-first."""
    b = list(b)
    err = 0.0
    for x in a:
        j = int(np.argmin([abs(x - y) for y in b]))
        err = max(err, abs(x - b.pop(j)))
    return err


def nonlinear_at_reference(params, model, omega):
    lin = L.linear_multipliers(params, model, omega)
    z = lin.reference
    orb = periodic_orbit(params, model, omega, guess=[z[0], 0.0, z[1], 0.0, z[2]])
    assert lin.exists and orb.exists
    return lin, orb


def test_generated_linear_eom_is_current():
    from frontal.analysis.derive_linear import generate

    assert (ROOT / "frontal/analysis/_linear_eom.py").read_text() == generate()


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("control", [None, {"kp": 200.0}])
def test_symbolic_jacobians_equal_finite_differences_of_the_engine(model, control):
    """A_ss, f_ss, A_ds and the touchdown-guard gradient at zero tilt match the engine's
    own right-hand side and guards, differentiated numerically."""
    params = BENCHMARK.replace(damping_ratio=0.15)
    _, _, p = map_inputs(params, model, 17.0, control)
    psi, t = 0.3, 0.011
    x = np.array([0.84, 0.0, -0.07, 0.0, 0.76])
    buf25, buf5 = np.empty(25), np.empty(5)
    for phase, which_A, which_f in ((0, L.W_A_SS, L.W_F_SS), (1, L.W_A_DS, L.W_F_DS)):
        y = x.copy()
        L._full(phase, t, np.array([y[0], y[2], y[4]]), psi, p, which_A, buf25)
        A = buf25.reshape(5, 5)
        L._full(phase, t, np.array([y[0], y[2], y[4]]), psi, p, which_f, buf5)

        def f(v):
            dy = np.empty(5)
            rigid.rhs(phase, t, v, psi, p, dy)
            return dy

        np.testing.assert_allclose(buf5, f(y), rtol=1e-12, atol=1e-12)
        for j in range(5):
            if phase == 1 and j == 3:  # double support has no tilt rate
                continue
            e = np.zeros(5)
            e[j] = 1e-6
            fd = (f(y + e) - f(y - e)) / 2e-6
            np.testing.assert_allclose(A[:, j], fd, rtol=1e-6, atol=1e-5)
    g = np.empty(4)

    def foot(v):
        rigid.guards(0, t, v, psi, p, g)
        return g[0]

    L._full(0, t, np.array([x[0], x[2], x[4]]), psi, p, L.W_G_TD, buf5)
    fd = [(foot(x + e) - foot(x - e)) / 2e-7 for e in np.eye(5) * 1e-7]
    np.testing.assert_allclose(buf5, fd, atol=1e-7)
    assert buf5[1] == pytest.approx(-2 * params.rho if model == "fixed_hip" else 2 * params.rho)


@pytest.mark.parametrize("model", MODELS)
def test_linear_multipliers_converge_to_nonlinear_as_sway_vanishes(model):
    """Narrowing the hips removes the gravity torque that makes the cycle sway; the upright
    gait becomes the true cycle and the linear multipliers become the nonlinear ones,
    with an error of second order in the sway amplitude (the mirror symmetry cancels the
    first-order term)."""
    errs, sways = [], []
    for w in (0.1, 0.05, 0.025):
        lin, orb = nonlinear_at_reference(BENCHMARK.replace(hip_width=w), model, 20.0)
        errs.append(match_error(lin.multipliers, orb.multipliers))
        sways.append(L.sway_amplitude(orb))
    assert sways[0] > sways[1] > sways[2] > 0
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 0.25 * sways[2]  # well below the sway itself (rad)
    # halving the sway twice divides the error by about 16 (second order), not 4 (first order)
    assert errs[0] / errs[2] > 10


@pytest.mark.parametrize("model, tol", [("fixed_hip", 1e-2), ("fixed_ankle", 0.1)])
def test_linear_theory_reproduces_benchmark_multipliers(model, tol):
    """At the benchmark (w = 0.45 m, omega_s = 20 rad/s) the vertical (complex) pair agrees
    closely; the lateral multiplier within ``tol`` (the fixed-ankle cycle sways by ~4 deg)."""
    lin, orb = nonlinear_at_reference(BENCHMARK, model, 20.0)
    assert match_error(lin.multipliers, orb.multipliers) < tol
    pair_lin = [m for m in lin.multipliers if abs(m.imag) > 1e-6]
    pair_nl = [m for m in orb.multipliers if abs(m.imag) > 1e-6]
    assert len(pair_lin) == len(pair_nl) == 2
    assert match_error(pair_lin, pair_nl) < 0.5 * tol


def test_monodromy_converges_with_steps():
    a = L.linear_multipliers(BENCHMARK, "fixed_ankle", 15.2, steps=200).monodromy
    b = L.linear_multipliers(BENCHMARK, "fixed_ankle", 15.2, steps=2000).monodromy
    np.testing.assert_allclose(a, b, atol=1e-6)


def test_upright_gait_is_one_motion_for_both_models():
    """With the tilt held at zero M11 = m and h1 = m g in both models: the same hopper."""
    za = L.linear_multipliers(BENCHMARK, "fixed_hip", 18.0).reference
    zb = L.linear_multipliers(BENCHMARK.replace(hip_width=0.3), "fixed_ankle", 18.0).reference
    np.testing.assert_allclose(za, zb, atol=1e-9)


def test_linear_min_frequency_is_a_stability_edge():
    r = L.linear_min_stride_frequency(BENCHMARK, "fixed_ankle")
    assert r.found and r.bands
    lo, hi = r.bands[0]
    above = L.linear_multipliers(BENCHMARK, "fixed_ankle", lo + 0.02)
    below = L.linear_multipliers(BENCHMARK, "fixed_ankle", lo - 0.02)
    assert above.stable and not below.stable
    assert below.crossing == "flip"
    assert r.omega <= r.first_band_edge


def test_bad_input_names_the_parameter():
    with pytest.raises(ValueError, match="model"):
        L.linear_multipliers(BENCHMARK, "extended", 20.0)
    with pytest.raises(ValueError, match="steps"):
        L.linear_multipliers(BENCHMARK, "fixed_hip", 20.0, steps=10)
    with pytest.raises(ValueError, match="omega"):
        L.linear_multipliers(BENCHMARK, "fixed_hip", -1.0)
    with pytest.raises(ValueError, match="resolution"):
        L.linear_min_stride_frequency(BENCHMARK, "fixed_hip", resolution=0)


def test_bounce_resonance_is_where_the_pair_meets_the_negative_axis():
    wb = L.bounce_resonance(BENCHMARK, step=0.5)
    above, _ = L.vertical_multipliers(BENCHMARK, wb + 0.05)
    below, _ = L.vertical_multipliers(BENCHMARK, wb - 0.05)
    assert abs(above[0].imag) > 1e-3                       # complex pair above
    assert abs(below[0].imag) < 1e-9 and below[0].real < 0 and below[1].real < 0
    # the bounce is the tilt-free hopper: it does not depend on the hip width
    assert L.bounce_resonance(BENCHMARK.replace(hip_width=0.3), step=0.5) == pytest.approx(wb, abs=0.02)


def test_ablations_change_what_they_should():
    """At 20 rad/s the fixed-ankle cycle is stable in the theory; removing the timing or the
    coupling term destabilises it, freezing the tilt stiffness barely matters."""
    full = L.linear_multipliers(BENCHMARK, "fixed_ankle", 20.0)
    assert full.stable
    for term in ("timing", "coupling"):
        assert not L.linear_multipliers(BENCHMARK, "fixed_ankle", 20.0, ablate=(term,)).stable
    frozen = L.linear_multipliers(BENCHMARK, "fixed_ankle", 20.0, ablate=("modulation",))
    assert abs(frozen.max_multiplier - full.max_multiplier) < 0.02
    assert frozen.durations["tilt_stiffness"] > 0  # inverted pendulum: destabilising stiffness
    with pytest.raises(ValueError, match="ablate"):
        L.linear_multipliers(BENCHMARK, "fixed_ankle", 20.0, ablate=("gravity",))
