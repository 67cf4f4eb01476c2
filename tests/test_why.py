"""Mechanisms behind the ledger's disagreements (frontal.book.studies_why) and the why column."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from frontal import BENCHMARK, GRAVITY
from frontal.book import claims
from frontal.book import studies_why as W


# ---------------------------------------------------------------- torque balance
@pytest.mark.parametrize("model", ["fixed_hip", "fixed_ankle"])
def test_upright_gravity_torque_is_m_g_rho(model):
    # the body's mass sits rho to the side of the stance joint in both models
    p = BENCHMARK
    tau = W.gravity_torque(p, model, 0.0)
    assert abs(abs(tau) - p.mass * GRAVITY * p.rho) < 1e-3 * p.mass * GRAVITY * p.rho


def test_toppling_stiffness_from_the_lagrangian():
    p = BENCHMARK.replace(torso_offset=0.25)
    fh = W.torque_balance(p, "fixed_hip", 150.0)
    fa = W.torque_balance(p, "fixed_ankle", 300.0)
    mg = p.mass * GRAVITY
    assert fh["toppling_stiffness"] == pytest.approx(mg * (p.equilibrium_length + 0.25), rel=1e-4)
    assert fa["toppling_stiffness"] == pytest.approx(mg * 0.25, rel=1e-4)


def test_static_tilt_balances_gravity_and_hold_gain_holds():
    p = BENCHMARK
    tb = W.torque_balance(p, "fixed_ankle", 300.0)
    a = tb["static_tilt"]
    assert 0 < a < math.radians(60)
    # K_P a equals the gravity torque towards the swing side at that tilt
    assert 300.0 * a == pytest.approx(-W.gravity_torque(p, "fixed_ankle", -a), rel=1e-6)
    strong = W.torque_balance(p, "fixed_ankle", 1.01 * tb["kp_hold"])
    assert strong["static_tilt"] <= tb["tilt_tol"]
    # the fixed-hip ankle PD of the paper is weaker than the toppling stiffness: no static stance
    assert math.isnan(W.torque_balance(p, "fixed_hip", 150.0)["static_tilt"])
    with pytest.raises(ValueError, match="kp"):
        W.torque_balance(p, "fixed_hip", -1.0)


def test_hip_pd_that_holds_stance_lowers_fixed_ankle_frequency():
    # a stance-hip PD too weak to hold single-leg stance barely moves omega_s,min;
    # one that holds it within 5 degrees lowers it by more than a quarter
    from frontal import min_stride_frequency

    p = BENCHMARK
    tb = W.torque_balance(p, "fixed_ankle", 300.0)
    passive = min_stride_frequency(p, "fixed_ankle").omega
    weak = min_stride_frequency(p, "fixed_ankle", control={"kp": 300.0}).omega
    strong = min_stride_frequency(p, "fixed_ankle", control={"kp": 1.5 * tb["kp_hold"]},
                                  omega_min=1.0).omega
    assert abs(weak / passive - 1) < 0.05
    assert strong < 0.75 * passive


# ---------------------------------------------------------------- eq. 5 decomposition
def _cohort(n, seed, s=1.3, i=0.1, noise=0.0):
    rng = np.random.default_rng(seed)
    wn = rng.uniform(8, 20, n)
    wp = rng.uniform(2.8, 3.8, n)
    y = s * wn + i * wp + noise * rng.standard_normal(n)
    k_hat = (wn / wp) ** 2
    return pd.DataFrame({"model": "fixed_hip", "omega_n": wn, "omega_p": wp, "k_hat": k_hat,
                         "omega_min": y, "omega_hat": y / wp, "omega_pred": wn + wp,
                         "index": range(n)})


def test_eq5_decomposition_recovers_known_coefficients():
    d = W.eq5_decomposition(_cohort(40, 1), _cohort(10, 2))
    assert d["s"] == pytest.approx(1.3, abs=1e-9)
    assert d["i"] == pytest.approx(0.1, abs=1e-8)
    per = d["per_model"]
    # eq. 5's error is exactly the slope part plus the omega_p part when the fit is exact
    assert np.allclose(per.slope_part + per.omega_p_part, per.eq5_error, atol=1e-8)
    assert np.allclose(per.residual_part, 0, atol=1e-8)
    assert d["slope_part_mean"] < 0 < d["omega_p_part_mean"]


def test_refit_prediction_interval_covers_fresh_models():
    d = W.eq5_decomposition(_cohort(60, 3, noise=0.2), _cohort(30, 4, noise=0.2))
    # a 95 % prediction interval of a correct model covers most fresh points
    assert d["inside_pi"] >= 24
    assert d["pi_halfwidth"] > 0


# ---------------------------------------------------------------- helpers
def test_residual_normalisation():
    assert W.residual("C4_narrow", 4.5) == pytest.approx(1.0)   # factor 1.5 above 3 %
    assert W.residual("C4_narrow", 2.0) == pytest.approx(-1.0)  # factor 1.5 below
    assert W.residual("C14", 0.02) == pytest.approx(2.0)        # 2 % against 1 %
    assert W.residual("C17", -85.0) == 0.0
    assert W.residual("C8_11", float("nan")) == W.MISSING_RESIDUAL


def test_gain_for_change_interpolates_in_log_gain():
    g = pd.DataFrame({"model": "m", "factor": [0.0, 1.0, 4.0, 16.0],
                      "omega_min": [10.0, 9.9, 9.0, 5.0]})
    f = W.gain_for_change(g, "m", -10.0)
    assert f == pytest.approx(4.0)
    f30 = W.gain_for_change(g, "m", -30.0)
    assert 4.0 < f30 < 16.0
    assert math.isnan(W.gain_for_change(g, "m", -85.0))


def test_power_law_of_width_pairs():
    ratio = np.array([1.05, 1.1, 1.2, 1.4])
    pairs = pd.DataFrame({"omega_n": 11.0, "ratio": ratio, "rise_pct": 0.3 * (ratio - 1) ** -0.8})
    A, a = W.power_law(pairs, 11.0)
    assert a == pytest.approx(-0.8) and A == pytest.approx(0.3)
    assert W.rise_at_ratio(pairs, 11.0, 1.3) == pytest.approx(0.3 * 0.3 ** -0.8)
    assert math.isnan(W.rise_at_ratio(pairs, 11.0, 0.9))


def test_edge_kind_from_old_and_new_tables():
    old = pd.DataFrame({"crossing": ["flip", "complex", "lost", "flip"],
                        "omega_min": [1.0, 2.0, 3.0, np.nan]})
    assert list(W.edge_kind(old)) == ["flip", "torus", "lost", "none found"]
    new = old.assign(edge_kind=["flip", "torus", "grazing", "flip"])
    assert list(W.edge_kind(new)) == ["flip", "torus", "grazing", "none found"]
    assert W.kinds_text(["flip", "grazing", "flip"]) == "flip ×2, grazing ×1"


# ---------------------------------------------------------------- the why column
def test_why_rows_cover_every_not_and_partly_verdict():
    led = pd.DataFrame({"id": ["C1", "C4", "C17", "C7"],
                        "verdict": ["reproduced", "not", "partly", "not yet computed"]})
    rows = W.why_rows(led, {"C4": ("because", "width")})
    assert [r["id"] for r in rows] == ["C4", "C17"]
    assert rows[0]["section"] == W.SECTIONS["width"]
    assert rows[1]["why"]  # a sentence even without a computed mechanism


def test_why_column_joins_the_ledger(tmp_path):
    claims.record([claims.row("C4", "x", "y", "not", "z"),
                   claims.row("C1", "x", "y", "reproduced", "z")], "05_hip_width",
                  directory=tmp_path)
    claims.record_why([{"id": "C4", "verdict": "not", "why": "threshold too high",
                        "section": "why-width"}], directory=tmp_path)
    led = claims.ledger(directory=tmp_path).set_index("id")
    assert led.loc["C4", "why"] == "threshold too high"
    assert led.loc["C4", "why_link"] == "15_disagreements.html#why-width"
    assert led.loc["C1", "why"] == ""
    # a sentence written for an older verdict is not shown
    claims.record([claims.row("C4", "x", "y", "partly", "z")], "05_hip_width", directory=tmp_path)
    assert claims.ledger(directory=tmp_path).set_index("id").loc["C4", "why"] == ""
    with pytest.raises(ValueError, match="unknown claim"):
        claims.record_why([{"id": "C99", "verdict": "not", "why": "w", "section": "s"}],
                          directory=tmp_path)
    with pytest.raises(ValueError, match="sentence"):
        claims.record_why([{"id": "C4", "verdict": "not", "why": " ", "section": "s"}],
                          directory=tmp_path)


# ---------------------------------------------------------------- inverse reproduction
def test_every_feature_is_computed_from_the_tasks_of_a_set():
    # the solves one convention set asks for are exactly what the claim numbers read
    fresh = [BENCHMARK.replace(mass=70.0), BENCHMARK.replace(leg_length=1.0),
             BENCHMARK.replace(stiffness=12e3)]
    tasks = W._tasks({"swing_fraction": 0.5}, fresh, with_extended=True)
    names = [t[0] for t in tasks]
    assert len(names) == len(set(names))
    # each task's parameters carry the convention
    assert all(t[3].swing_fraction == 0.5 for t in tasks)
    res = {n: 10.0 + i for i, n in enumerate(names)}
    res["threshold_11"], res["threshold_14"] = 0.4, 0.3
    res["extended_0.3:first"] = 20.0
    nums = W.claim_numbers(res, [15.0, 15.0, 15.0])
    assert set(nums) == {f[0] for f in W.FEATURES}
    assert all(np.isfinite(v) for v in nums.values())
    # the first-band rule reads the extended model's first band
    assert W.claim_numbers(res, [15.0] * 3, rule="first")["C15"] == pytest.approx(
        20.0 / res["bench_fixed_hip"] - 1)
    # and every search's first band when it differs from the lowest one
    res["bench_fixed_ankle:first"] = 2 * res["bench_fixed_ankle"]
    assert W.claim_numbers(res, [15.0] * 3, rule="first")["C14"] == pytest.approx(
        2 * res["bench_fixed_ankle"] / res["bench_fixed_hip"] - 1)
    assert W.claim_numbers(res, [15.0] * 3)["C14"] == pytest.approx(
        res["bench_fixed_ankle"] / res["bench_fixed_hip"] - 1)


def _long(set_name, vals, stage=1):
    return [{"set": set_name, "stage": stage, "rule": "lowest", "extended": W.BASE_EXT,
             "feature": f, "claim": W._FEATURE[f][1], "paper": W._FEATURE[f][2], "value": v,
             "residual": W.residual(f, v)} for f, v in vals.items()]


def test_inverse_summary_finds_joint_best_and_tensions():
    base = {"C4_wide": 0.4, "C14": 0.02, "C17": -1.0}
    a = {"C4_wide": 0.1, "C14": 0.03, "C17": -1.0}    # fixes C4, worsens C14
    b = {"C4_wide": 0.3, "C14": 0.005, "C17": -1.0}   # fixes C14, helps C4 a little
    df = pd.DataFrame(_long("baseline", base) + _long("A", a) + _long("B", b))
    s = W.inverse_summary(df)
    assert s["joint"]["set"] == "B"
    pc = s["per_claim"].set_index("claim")
    assert pc.loc["C4", "best_set"] == "A" and bool(pc.loc["C4", "met"])
    assert pc.loc["C14", "best_set"] == "B" and bool(pc.loc["C14", "met"])
    assert not bool(pc.loc["C17", "met"])
    t = s["tension"].set_index("change")
    assert "C4" in t.loc["A", "improves"] and "C14" in t.loc["A", "worsens"]


def test_a_failing_solve_becomes_a_missing_number():
    # an invalid bracket raises inside the task; the set keeps a nan, not an exception
    res = {}
    W._collect(res, [("s", "threshold_11", "threshold", "fixed_hip", BENCHMARK,
                      {"lo": 0.5, "hi": 0.1})], "serial")
    assert math.isnan(res["s"]["threshold_11"])
    nums = W.claim_numbers(res["s"], [15.0])
    assert math.isnan(nums["C8_11"]) and W.residual("C8_11", nums["C8_11"]) == W.MISSING_RESIDUAL


def test_largest_step_finds_the_band_switch():
    g = pd.DataFrame({"mass": [50, 60, 70, 80, 90], "omega_min": [16.0, 15.5, 15.1, 7.3, 7.1],
                      "edge_kind": ["flip", "flip", "flip", "grazing", "grazing"]})
    st = W.largest_step(g, "mass")
    assert (st["x0"], st["x1"], st["k0"], st["k1"]) == (70, 80, "flip", "grazing")
    assert st["rel"] == pytest.approx(100 * (15.1 - 7.3) / 15.1)
    # a smooth decreasing, curved curve passes the C1 test; the jump fails it
    smooth = g.assign(omega_min=[20.0, 17.0, 15.0, 13.8, 13.2], edge_kind="flip", model="m", curve="a")
    assert W.why_mass(smooth).startswith("Every curve")
    assert "jumps 15.10 → 7.30" in W.why_mass(g.assign(model="m", curve="b"))


def test_c18_clause_says_whether_the_verdict_depends_on_the_tolerance():
    from frontal.book.studies_why import _c18_tolerance_clause

    tol = pd.DataFrame({"rtol": [1e-9, 1e-10, 1e-12], "median_pct": [1.9, -8.5, -16.4],
                        "verdict": ["not", "not", "not"]})
    same = _c18_tolerance_clause(tol)
    assert "from rtol 1e-9 to 1e-12" in same and "+1.9 % to -16.4 %" in same
    assert '"not" at every one' in same
    tol.loc[0, "verdict"] = "partly"
    changed = _c18_tolerance_clause(tol)
    assert "the verdict changes (partly at 1e-9, not at 1e-10, not at 1e-12)" in changed
    assert _c18_tolerance_clause(None) == "" and _c18_tolerance_clause(tol.iloc[:1]) == ""
    flat = tol.assign(median_pct=[7.47, 7.48, 7.47], verdict="partly")
    text = _c18_tolerance_clause(flat)
    assert "does not depend on the integrator tolerance" in text and "+7.5 %" in text
    assert "0.01 percentage points" in text


def test_a_stated_sentence_stops_when_its_comparison_fails():
    """The chapter's own why sentences carry the comparisons they state; one that the data
    no longer support raises instead of reaching the ledger."""
    s = W.stated("the threshold 0.42 m is above 0.36 m", threshold_above=0.42 > 0.36)
    assert str(s).startswith("the threshold") and s.checks == {"threshold_above": True}
    with pytest.raises(ValueError, match="threshold_above"):
        W.stated("the threshold 0.30 m is above 0.36 m", threshold_above=0.30 > 0.36)
    with pytest.raises(TypeError):
        W.stated("a sentence that states nothing")


def test_stated_sentence_is_the_why_and_generated_text_its_evidence(tmp_path):
    led = claims.ledger(directory=tmp_path)
    led["verdict"] = ["not"] * len(led)
    texts = {"C4": ("generated: threshold 0.424 m; pairs ...", "width")}
    said = {"C4": W.stated("Our threshold lies above the narrow pair.", above=True)}
    rows = {r["id"]: r for r in W.why_rows(led, texts, said)}
    assert rows["C4"]["why"] == "Our threshold lies above the narrow pair."
    assert rows["C4"]["evidence"].startswith("generated") and "above: holds" in rows["C4"]["checks"]
    assert rows["C5"]["evidence"] == ""  # no sentence of its own: the generated one is the why


def test_recorded_why_sentences_still_hold():
    """Every sentence the chapter wrote for the ledger was recorded with the comparisons it
    states, and all of them held for the data it was generated from."""
    w = claims.load_why()
    own = w[w.evidence.astype(str) != ""]
    for r in own.itertuples():
        assert r.checks, f"{r.id}: a written why sentence without its comparisons"
        assert "fails" not in r.checks, f"{r.id}: {r.checks}"


def test_a_quick_run_drops_a_sentence_its_grid_does_not_bear_out():
    assert W.stated("above", strict=False, above=False) is None
    assert str(W.stated("above", strict=False, above=True)) == "above"


# ---------------------------------------------------------------- the six sentences' checks
# Each of the chapter's own why sentences for C1, C2, C6, C9, C15 and C18 states
# directions and comparisons; these are computed by the *_numbers helpers. Each check
# holds on data built like the committed studies and fails when the data flip.
def _mass_curve(curve, ys, kinds):
    return pd.DataFrame({"model": "fixed_ankle", "curve": curve, "mass": [50, 60, 70, 80, 90],
                         "omega_min": ys, "edge_kind": kinds})


def test_c1_checks_follow_the_mass_curves():
    smooth = _mass_curve("a", [20.0, 17.0, 15.0, 13.8, 13.2], ["flip"] * 5)
    jump = _mass_curve("b", [16.0, 15.5, 15.1, 7.3, 7.1], ["flip"] * 3 + ["grazing"] * 2)
    n = W.mass_numbers(pd.concat([smooth, jump]))
    assert n["n_curves"] == 2 and n["n_rough"] == 1 and n["jump_max"] > 50
    assert all(n["checks"].values())
    # a rising curve breaks "every curve falls"
    rising = _mass_curve("c", [10.0, 11.0, 12.5, 14.5, 17.0], ["flip"] * 5)
    assert not W.mass_numbers(pd.concat([smooth, jump, rising]))["checks"]["every_curve_falls"]
    # a jump inside one kind of edge breaks "jumps where the edge changes"
    same_edge = jump.assign(edge_kind="flip")
    assert not W.mass_numbers(same_edge)["checks"]["rough_curves_jump_at_an_edge_change"]


def _inertia(model, w, without, with_, k_without, k_with):
    masses = [50, 75, 100]
    a = pd.DataFrame({"model": model, "hip_width": w, "gyration_radius": 0.0, "mass": masses,
                      "omega_min": without, "edge_kind": k_without})
    b = a.assign(gyration_radius=0.3, omega_min=with_, edge_kind=k_with)
    return pd.concat([a, b])


def test_c2_checks_follow_the_inertia_rows():
    fh = _inertia("fixed_hip", 0.54, [16.0, 15.0, 14.0], [16.001, 15.0, 14.002], "flip", "flip")
    fa = _inertia("fixed_ankle", 0.36, [15.0, 15.1, 14.0], [15.0, 7.8, 7.5], "flip", "grazing")
    n = W.inertia_numbers(pd.concat([fh, fa]))
    assert n["fixed_hip_max"] < 0.1 and n["fixed_ankle_max"] > 40
    assert all(n["checks"].values())
    # the fixed hip moving by 10 % breaks the first; a flip-to-flip move breaks the third
    fh_moves = _inertia("fixed_hip", 0.54, [16.0, 15.0, 14.0], [17.6, 15.0, 14.0], "flip", "flip")
    c = W.inertia_numbers(pd.concat([fh_moves, fa]))["checks"]
    assert not c["fixed_hip_within_small"] and not c["large_changes_not_at_a_flip"]
    fa_still = _inertia("fixed_ankle", 0.36, [15.0, 15.1, 14.0], [15.0, 15.1, 14.1], "flip", "flip")
    assert not W.inertia_numbers(pd.concat([fh, fa_still]))["checks"]["fixed_ankle_beyond_small"]


def _widths(wn, slope):
    w = np.arange(0.30, 0.551, 0.05)
    return pd.DataFrame({"model": "fixed_ankle", "omega_n_target": wn, "hip_width": w,
                         "omega_min": 12.0 + slope * (w - 0.3), "edge_kind": "flip"})


def test_c6_checks_follow_the_wide_hip_slopes():
    n = W.fixed_ankle_width_numbers(pd.concat([_widths(11.0, 20.0), _widths(14.0, 48.0)]))
    assert n["slope_low"] == pytest.approx(20.0) and n["slope_high"] == pytest.approx(48.0)
    assert all(n["checks"].values())
    # the paper's picture (wide hips need more only at the higher omega_n) breaks the first
    c = W.fixed_ankle_width_numbers(pd.concat([_widths(11.0, -5.0), _widths(14.0, 48.0)]))["checks"]
    assert not c["wide_hips_need_more_at_every_omega_n"] and c["steeper_at_the_higher_omega_n"]
    c = W.fixed_ankle_width_numbers(pd.concat([_widths(11.0, 48.0), _widths(14.0, 20.0)]))["checks"]
    assert not c["steeper_at_the_higher_omega_n"]


def _legs(curve, ys, kinds, model="fixed_hip"):
    return pd.DataFrame({"model": model, "curve": curve, "leg_length": [0.7, 0.8, 0.9, 1.0, 1.1],
                         "omega_min": ys, "edge_kind": kinds})


def test_c9_checks_follow_the_leg_length_curves():
    a = _legs("a", [14.0, 14.1, 14.2, 14.3, 14.4], ["flip"] * 5)
    b = _legs("b", [14.0, 14.2, 14.3, 14.4, 14.5], ["flip"] * 5)
    jump = _legs("c", [7.0, 7.2, 7.3, 14.6, 14.8], ["grazing"] * 3 + ["flip"] * 2, "fixed_ankle")
    n = W.leg_length_numbers(pd.concat([a, b, jump]))
    assert n["n_rising"] == 3 and n["n_large"] == 1 and n["variation_max"] > 50
    assert all(n["checks"].values())
    # a large variation along a flip edge breaks the third; falling curves break the first
    c = W.leg_length_numbers(pd.concat([a, b, jump.assign(edge_kind="flip")]))["checks"]
    assert not c["large_variations_not_at_a_flip"]
    fall = lambda df: df.assign(omega_min=df.omega_min.to_numpy()[::-1])
    c = W.leg_length_numbers(pd.concat([fall(a), fall(b), jump]))["checks"]
    assert not c["most_curves_rise"]
    assert not W.leg_length_numbers(pd.concat([a, b]))["checks"]["some_curve_varies_much"]


def _compare(values, kinds):
    rows = [{"set": s, "model": m, "omega_min": v, "edge_kind": kinds[s][j]}
            for s, vs in values.items() for j, (m, v) in
            enumerate(zip(("fixed_hip", "fixed_ankle", "extended"), vs))]
    return pd.DataFrame(rows)


def test_c15_checks_follow_the_passive_comparison():
    vals = {"benchmark": (15.4, 14.6, 14.3), "heavy_stiff": (16.7, 16.0, 19.3)}
    kinds = {"benchmark": ("flip",) * 3, "heavy_stiff": ("flip", "flip", "grazing")}
    n = W.extended_numbers(_compare(vals, kinds))
    assert n["gap_set"] == "heavy_stiff" and n["gap_model"] == "fixed_ankle"
    assert n["gap_max"] == pytest.approx(100 * (19.3 / 16.0 - 1))
    assert all(n["checks"].values())
    same = {"benchmark": ("flip",) * 3, "heavy_stiff": ("flip",) * 3}
    assert not W.extended_numbers(_compare(vals, same))["checks"]["largest_gap_where_edges_differ"]
    close = {"benchmark": (15.4, 15.3, 15.2), "heavy_stiff": (16.7, 16.6, 16.5)}
    assert not W.extended_numbers(_compare(close, kinds))["checks"]["largest_gap_beyond_5_pct"]


def test_c18_checks_follow_the_controlled_comparison():
    kinds = {s: ("flip",) * 3 for s in ("a", "b", "c")}
    passive = _compare({"a": (15.0, 14.5, 14.5), "b": (12.0, 10.0, 11.5), "c": (17.0, 19.0, 16.0)},
                       kinds)
    active = _compare({"a": (14.7, 14.4, 13.6), "b": (11.6, 9.8, 8.8), "c": (17.0, 18.9, 25.0)},
                      kinds)
    n = W.extended_active_numbers(passive, active)
    assert n["above"] == ["c"] and -15 < n["gap_median"] < 0
    assert all(n["checks"].values())
    # a median 20 % below the fixed hip (beyond the paper's 15 %) breaks the first
    far = _compare({"a": (14.7, 14.4, 11.0), "b": (11.6, 9.8, 8.8), "c": (17.0, 18.9, 25.0)}, kinds)
    assert not W.extended_active_numbers(passive, far)["checks"][
        "median_below_the_fixed_hip_short_of_15"]
    # PDs that lower the fixed hip more than the extended model break the second
    weak = _compare({"a": (13.0, 14.4, 14.4), "b": (10.0, 9.8, 11.4), "c": (15.0, 18.9, 15.9)}, kinds)
    assert not W.extended_active_numbers(passive, weak)["checks"]["pds_lower_extended_more"]
    # no set where the controlled extended model lies above the fixed hip breaks the third
    below = _compare({"a": (14.7, 14.4, 13.6), "b": (11.6, 9.8, 8.8), "c": (17.0, 18.9, 16.5)}, kinds)
    assert not W.extended_active_numbers(passive, below)["checks"]["some_set_above_the_fixed_hip"]


def test_every_disagreeing_claim_has_a_written_sentence():
    """The why column holds, for every "not" or "partly" verdict of the committed ledger, a
    sentence the chapter wrote with the comparisons it states (the generated account is
    its evidence), never the generated account in its place."""
    led = claims.ledger().set_index("id")
    w = claims.load_why().set_index("id")
    off = [c for c in led.index if led.verdict[c] in ("not", "partly")]
    assert off
    for cid in off:
        assert cid in w.index, f"{cid}: no why sentence"
        assert w.evidence[cid], f"{cid}: the generated account stands in for a written sentence"
        assert w.checks[cid] and "fails" not in w.checks[cid], f"{cid}: {w.checks[cid]}"


def test_c18_evidence_text_says_which_models_the_pds_move():
    """The generated C18 text follows the computed changes: a model whose median change
    reaches W.PD_MOVES_PCT is named as moved, and "no model" only when none does."""
    kinds = {s: ("flip",) * 3 for s in ("a", "b", "c")}
    passive = _compare({"a": (15.0, 14.5, 14.5), "b": (12.0, 10.0, 11.5), "c": (17.0, 19.0, 16.0)},
                       kinds)
    # the extended model falls by about 20 %, the simple models by about 1 %
    strong = _compare({"a": (14.85, 14.35, 11.6), "b": (11.9, 9.9, 9.2), "c": (16.8, 18.8, 12.8)},
                      kinds)
    text = W.why_extended_active(passive, strong)
    assert "move the extended model by 5 % or more" in text
    assert "fixed hip and the fixed ankle by less" in text and "no model" not in text
    # every model within 1 %: the PDs move none of them
    weak = _compare({"a": (14.9, 14.4, 14.4), "b": (11.9, 9.9, 11.4), "c": (16.9, 18.9, 15.9)},
                    kinds)
    text = W.why_extended_active(passive, weak)
    assert "move no model by 5 % or more" in text and "move the" not in text
