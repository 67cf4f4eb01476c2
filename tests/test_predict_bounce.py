"""The bounce's resonance edge omega_b (frontal.predict.bounce_resonance) and its uses."""
import json
import math
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from frontal import BENCHMARK, GRAVITY, predict
from frontal.analysis import linear as L
from frontal.book import studies_predict as SP


@pytest.fixture(scope="module")
def bench():
    return predict.bounce_resonance(BENCHMARK)


def _pair_is_complex(mu):
    return abs(mu[0].imag) > 1e-6


def _fd_bounce(params, omega, h=1e-4):
    """Bounce multipliers by central differences of the upright gait's map (step h: the map
    carries event-location noise of ~1e-11, so much smaller steps amplify it)."""
    from frontal.analysis.orbits import map_inputs, section_psi0

    z, status, _ = L.upright_gait(params, omega)
    assert status == 0
    _, _, p = map_inputs(params, "fixed_hip", omega)
    psi0 = section_psi0(params)
    J = np.empty((3, 3))
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        a = L.half_stride(z + e, p, psi0, L.DEFAULT_STEPS, False)[0]
        b = L.half_stride(z - e, p, psi0, L.DEFAULT_STEPS, False)[0]
        J[:, j] = (a - b) / (2 * h)
    mu = np.linalg.eigvals(J)
    return mu[np.argsort(-np.abs(mu))], z, J


def test_omega_b_is_where_the_bounce_multipliers_meet_the_negative_real_axis(bench):
    # the linear theory's own bounce multipliers (finite differences of the upright map)
    assert bench.found and bench.bracket[0] <= bench.omega <= bench.bracket[1]
    above = _fd_bounce(BENCHMARK, bench.omega + 0.02)[0]
    below = _fd_bounce(BENCHMARK, bench.omega - 0.02)[0]
    assert _pair_is_complex(above)
    assert not _pair_is_complex(below) and below[0].real < 0 and below[1].real < 0
    # at the edge the pair is a double real multiplier
    assert bench.multiplier < 0
    mu, _, status = L.upright_bounce(BENCHMARK, bench.omega)
    assert status == 0 and abs(mu[0] - mu[1]) < 0.02 and abs(mu[0].real - bench.multiplier) < 0.01


def test_exact_bounce_jacobian_matches_finite_differences():
    for om in (20.0, 17.0, 15.0):
        exact, z, status = L.upright_bounce(BENCHMARK, om)
        fd, zf, _ = _fd_bounce(BENCHMARK, om)
        assert status == 0
        assert np.max(np.abs(z - zf)) < 1e-8
        assert np.max(np.abs(np.sort_complex(exact[:2]) - np.sort_complex(fd[:2]))) < 2e-3


def test_agrees_with_the_scan_it_replaces(bench):
    old = L.bounce_resonance(BENCHMARK, step=0.5, resolution=0.01)
    assert abs(bench.omega - old) <= 0.01


def test_converges_as_the_runge_kutta_step_shrinks(bench):
    fine = predict.bounce_resonance(BENCHMARK, steps=800, xtol=1e-6)
    coarse = predict.bounce_resonance(BENCHMARK, steps=100, xtol=1e-6)
    assert abs(fine.omega - bench.omega) < 2e-4
    assert abs(fine.omega - coarse.omega) < 1e-3


def _robot(D, leg_length, stiffness, hip_width):
    return SP.robot_with_groups(D, leg_length=leg_length, stiffness=stiffness, hip_width=hip_width)


def test_same_dimensionless_groups_give_the_same_ratio():
    a = _robot(3.0, 0.9, 10_000.0, 0.45)
    b = _robot(3.0, 1.15, 17_000.0, 0.8)  # other l0, k, m, omega_n and hip width
    assert predict.bounce_groups(a)["retraction_over_sag"] == pytest.approx(3.0)
    assert predict.bounce_groups(b)["retraction_over_sag"] == pytest.approx(3.0)
    assert abs(a.natural_frequency - b.natural_frequency) > 1.0
    ra, rb = predict.bounce_resonance(a, xtol=1e-6), predict.bounce_resonance(b, xtol=1e-6)
    assert ra.ratio == pytest.approx(rb.ratio, abs=1e-6)
    # the hip width does not enter at all: same robot, other hips, same omega_b
    rc = predict.bounce_resonance(a.replace(hip_width=0.1), xtol=1e-6)
    assert rc.omega == pytest.approx(ra.omega, abs=1e-9)
    # ... while another D moves it
    rd = predict.bounce_resonance(_robot(6.0, 0.9, 10_000.0, 0.45), xtol=1e-6)
    assert abs(rd.ratio - ra.ratio) > 5e-3


def test_no_crossing_in_the_scanned_range_is_a_state(bench):
    inside = predict.bounce_resonance(BENCHMARK, omega_max=bench.omega - 0.3)
    assert not inside.found and math.isnan(inside.omega) and "already real" in inside.reason
    above = predict.bounce_resonance(BENCHMARK, omega_max=30.0, omega_min=bench.omega + 0.5)
    assert not above.found and "complex" in above.reason
    shallow = SP.robot_with_groups(0.9)  # retraction shallower than the sag: no upright gait
    none = predict.bounce_resonance(shallow)
    assert not none.found and "upright gait" in none.reason
    assert none.to_dict()["omega_b"] != none.to_dict()["omega_b"]  # nan


@pytest.mark.parametrize("kw, word", [
    ({"model": "extended"}, "model"),
    ({"model": 3}, "model"),
    ({"omega_max": -1.0}, "omega_max"),
    ({"omega_min": 40.0}, "omega_min"),
    ({"xtol": 0.0}, "xtol"),
    ({"steps": 10}, "steps"),
])
def test_bad_input_names_the_parameter(kw, word):
    with pytest.raises(ValueError, match=word):
        predict.bounce_resonance(BENCHMARK, **kw)


def test_bad_params_and_unknown_keywords():
    with pytest.raises(ValueError, match="params"):
        predict.bounce_resonance({"mass": 80})
    with pytest.raises(TypeError):
        predict.bounce_resonance(BENCHMARK, resolution=0.01)


def test_predictor_accuracy_scores_a_perfect_and_a_biased_predictor():
    rng = np.random.default_rng(0)
    x = rng.uniform(10, 20, 30)
    mk = lambda x: pd.DataFrame({"model": "fixed_hip", "omega_min": x, "exact": x,  # noqa: E731
                                 "low": x - 1.0})
    acc = SP.predictor_accuracy(mk(x), mk(x[:8] + 0.0), {"exact": "exact", "low": "low"},
                                models=["fixed_hip"]).set_index("column")
    assert acc.loc["exact", "r2_fresh"] == pytest.approx(1.0)
    assert acc.loc["exact", "largest_miss_fresh"] == pytest.approx(0.0, abs=1e-12)
    assert acc.loc["low", "median_miss_cohort"] == pytest.approx(1.0)
    assert acc.loc["low", "r2_cohort"] < 1.0
    # a constant offset is calibrated away by the cohort's line: all fresh robots inside
    assert acc.loc["low", "pi_inside"] == 8


BASE = ["--mass", "80", "--stiffness", "10000", "--leg-length", "0.9", "--hip-width", "0.45"]


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "frontal", *args], capture_output=True,
                          text=True, timeout=300)


def test_cli_predict_prints_eq5_and_omega_b(bench):
    r = _cli("predict", *BASE)
    assert r.returncode == 0, r.stderr
    assert "eq. 5" in r.stdout and "14.432" in r.stdout
    assert "omega_b" in r.stdout and f"{bench.omega:.3f}" in r.stdout
    assert "computed" not in r.stdout


def test_cli_predict_compute_json_gives_both_models():
    r = _cli("predict", *BASE, "--compute", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert set(d["computed"]) == {"fixed_hip", "fixed_ankle"}
    assert abs(d["computed"]["fixed_hip"]["omega_min"] - d["omega_b"]) < 1.0


def test_cli_predict_bad_input_is_one_line_and_exit_2():
    r = _cli("predict", "--mass", "80", "--stiffness", "-5", "--leg-length", "0.9",
             "--hip-width", "0.45")
    assert r.returncode == 2 and "stiffness" in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_width_correction_constants_are_the_cached_studys_fit():
    # the constants in the package are the least-squares fit of the committed width study
    from frontal.book.cache import DATA_DIR

    width = pd.read_csv(DATA_DIR / "bounce_width_seed1.csv")
    for m in ("fixed_hip", "fixed_ankle"):
        f = SP.width_fit(width, m)
        a, b = predict.WIDTH_CORRECTION[m]
        # to 1e-3 (0.1 % of omega_s,min): a recompute that moves the edges by their 0.01 rad/s
        # resolution leaves them valid, a changed definition of the edge does not
        assert a == pytest.approx(f["a"], abs=1e-3) and b == pytest.approx(f["b"], abs=1e-3)
        assert f["max_error"] < 0.012
        # the correction beats the bare omega_b on the same points
        g = width[width.model == m]
        bare = np.abs(g.ratio_first_band - 1).max()
        corr = np.abs(g.ratio_first_band - (a + b * np.log(g.width_factor - 1))).max()
        assert corr < 0.5 * bare


def test_width_correction_option(bench):
    r = predict.bounce_resonance(BENCHMARK, hip_threshold=BENCHMARK.hip_width / 1.2)
    assert r.width_ratio == pytest.approx(1.2)
    assert r.corrected == pytest.approx(r.omega * predict.width_correction("fixed_hip", 1.2))
    assert math.isnan(bench.corrected)
    # near the threshold the edge lies above omega_b, at wide hips below
    assert predict.width_correction("fixed_hip", 1.02) > 1 > predict.width_correction("fixed_hip", 2.0)
    with pytest.raises(ValueError, match="hip_threshold"):
        predict.bounce_resonance(BENCHMARK, hip_threshold=0.1)  # w / w_thr = 4.5
    with pytest.raises(ValueError, match="hip_threshold"):
        predict.bounce_resonance(BENCHMARK, hip_threshold=-0.3)
    with pytest.raises(ValueError, match="width_ratio"):
        predict.width_correction("fixed_ankle", 1.0)
