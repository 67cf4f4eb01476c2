"""Spot check of the committed results: a few rows of every committed table recomputed.

Rows are chosen deterministically (the first and the middle eligible row,
cheap models first) and compared with the committed value within the
resolution of the search that produced it. A committed table without a check
here fails the test, so a new study cannot skip it.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from frontal import BENCHMARK, ModelParams
from frontal.book.cache import DATA_DIR
from frontal.analysis.orbits import periodic_orbit
from frontal.analysis.search import min_stride_frequency

MULTIPLIER_TOL = 1e-6
"""|max|mu|| of one orbit solved afresh (Newton residual 1e-10)."""

FIELDS = list(ModelParams.__dataclass_fields__)


def _table(key):
    meta = json.loads((DATA_DIR / f"{key}.json").read_text())
    return pd.read_csv(DATA_DIR / f"{key}.csv"), meta


def _picks(df):
    """First and middle row (deterministic)."""
    if not len(df):
        return df
    return df.iloc[sorted({0, len(df) // 2})]


def _same_edge(ours, theirs, resolution):
    if not math.isfinite(theirs):
        assert not math.isfinite(ours), (ours, theirs)
        return
    assert abs(ours - theirs) <= resolution * 1.0001 + 1e-9, (ours, theirs, resolution)


def _sweep_rows(key):
    df, meta = _table(key)
    res = float(meta["parameters"].get("resolution", 0.01))
    ok = df[df.model.isin(["fixed_hip", "fixed_ankle"]) & df.ok.astype(bool)
            & (df.crossing != "none") & np.isfinite(df.omega_min)]
    for _, row in _picks(ok).iterrows():
        p = ModelParams(**{f: (row[f] if f == "profile" else float(row[f])) for f in FIELDS})
        r = min_stride_frequency(p, row.model, resolution=res)
        _same_edge(r.omega, float(row.omega_min), max(res, row.bracket_high - row.bracket_low))
    return len(_picks(ok))


def _map_rows(key):
    from frontal.analysis.maps import with_value

    df, meta = _table(key)
    name = next(c for c in df.columns if c not in ("omega", "max_multiplier", "stable",
                                                    "dominant", "status", "reason"))
    model = meta["parameters"]["model"]
    values = sorted(df[name].unique())
    picks = [values[0], values[len(values) // 2]] if model != "extended" else [values[0]]
    base = ModelParams(**meta["parameters"]["base"])
    for v in picks:
        # the top frequency of a column is solved from scratch (later ones continue from it)
        row = df[df[name] == v].sort_values("omega").iloc[-1]
        r = periodic_orbit(with_value(base, name, float(v)), model, float(row.omega),
                           describe_orbit=False)
        assert int(r.status) == int(row.status), (key, v, r.status, row.status)
        if r.exists:
            assert abs(r.max_multiplier - row.max_multiplier) <= MULTIPLIER_TOL
    return len(picks)


def _branches(key):
    df, _ = _table(key)
    n = 0
    for model, g in df.groupby("model"):
        top = g.sort_values("omega").iloc[-1]
        r = periodic_orbit(BENCHMARK, model, float(top.omega), describe_orbit=False)
        assert abs(r.max_multiplier - top.max_multiplier) <= MULTIPLIER_TOL
        _same_edge(min_stride_frequency(BENCHMARK, model).omega, float(g.omega_min.iloc[0]),
                   0.01)
        n += 1
    return n


def _thresholds(key):
    from frontal.book.studies import threshold_widths

    df, meta = _table(key)
    prm = meta["parameters"]
    base = ModelParams(**prm["base"])
    row = df[np.isfinite(df.w_min) & (df.model == "fixed_hip")].iloc[0]
    hi = prm["hi"][row.model] if isinstance(prm["hi"], dict) else prm["hi"]
    ours = threshold_widths(base, [float(row.leg_length)], [float(row.omega_n)],
                            models=(row.model,), hi=hi, resolution=prm["resolution"])
    _same_edge(float(ours.w_min.iloc[0]), float(row.w_min), prm["resolution"])
    return 1


def _conventions(key):
    from frontal.book.studies import SWEEP_BASE

    df, _ = _table(key)
    rows = df[(df.variant == "baseline") & np.isfinite(df.omega_min)]
    for _, row in _picks(rows).iterrows():
        p = SWEEP_BASE.with_natural_frequency(float(row.omega_n), keep="stiffness").replace(
            hip_width=float(row.hip_width))
        _same_edge(min_stride_frequency(p, row.model).omega, float(row.omega_min), 0.01)
    return len(_picks(rows))


def _compare(key):
    from frontal.book.studies_extended import ACTIVE_CONTROL

    df, meta = _table(key)
    active = bool(meta["parameters"]["active"])
    first = df.set.iloc[0]
    rows = df[(df.set == first) & df.model.isin(["fixed_hip", "fixed_ankle"])]
    for _, row in rows.iterrows():
        p = ModelParams(**meta["parameters"]["sets"][first])
        r = min_stride_frequency(p, row.model,
                                 control=ACTIVE_CONTROL[row.model] if active else None)
        _same_edge(r.omega, float(row.omega_min), 0.01)
    return len(rows)


def _gains(key):
    from frontal.book.studies_compare import _gain_point

    df, _ = _table(key)
    rows = _picks(df[df.model.isin(["fixed_hip", "fixed_ankle"])])
    for _, row in rows.iterrows():
        _same_edge(_gain_point((row.model, float(row.factor)))["omega_min"],
                   float(row.omega_min), 0.01)
    return len(rows)


def _leg_mass_offset(key):
    from frontal.book.studies_compare import _offset_point

    df, _ = _table(key)
    row = df.iloc[0]  # extended model: one row
    _same_edge(_offset_point(float(row.leg_mass_offset))["omega_min"], float(row.omega_min), 0.01)
    return 1


def _design(key):
    from frontal.analysis.design import band_summary

    df, _ = _table(key)
    row = df[df.model == "fixed_hip"].iloc[0]
    p = ModelParams(**{f: float(row[f]) for f in ("mass", "stiffness", "leg_length",
                                                   "hip_width")})
    ours = band_summary(p, "fixed_hip")
    _same_edge(ours["omega_min"], float(row.omega_min), 0.01)
    return 1


def _linear_rows(key):
    """Linear and nonlinear multipliers of one row per model, recomputed (chapter 16)."""
    from frontal.book.studies_linear import compare_at

    df, meta = _table(key)
    params = ModelParams(**meta["parameters"]["params"]) if "params" in meta["parameters"] \
        else BENCHMARK
    n = 0
    for model, g in df.groupby("model"):
        row = g[np.isfinite(g.lin_max) & np.isfinite(g.nl_max)].iloc[0]
        p = params.replace(hip_width=float(row.hip_width)) if "hip_width" in row else params
        ours, _ = compare_at(p, model, float(row.omega))
        assert abs(ours["lin_max"] - row.lin_max) <= MULTIPLIER_TOL, (key, model, ours["lin_max"])
        assert abs(ours["nl_max"] - row.nl_max) <= MULTIPLIER_TOL, (key, model, ours["nl_max"])
        n += 1
    return n


def _linear_edges(key):
    """The linear omega_s,min of one model of the table, recomputed (chapter 16)."""
    from frontal.analysis.linear import linear_min_stride_frequency

    df, _ = _table(key)
    rows = df[np.isfinite(df.omega_lin)]
    row = rows.iloc[0]
    p = ModelParams(**{**BENCHMARK.__dict__,
                       **{f: float(row[f]) for f in ("mass", "stiffness", "leg_length",
                                                      "hip_width") if f in row}})
    if "mass" not in row:  # the scaling grid: omega_n through the mass at the base stiffness
        p = BENCHMARK.replace(leg_length=float(row.leg_length), hip_width=float(row.hip_width))
        p = p.replace(mass=p.stiffness / float(row.omega_n) ** 2)
    _same_edge(linear_min_stride_frequency(p, row.model).omega, float(row.omega_lin), 0.01)
    return 1


def _sway_edges(key):
    """The swaying theory's fixed-hip omega_s,min of one cohort model, recomputed (chapter 16)."""
    from frontal.analysis.linear import linear_min_stride_frequency
    from frontal.analysis.linear_sway import ALL_TERMS

    df, _ = _table(key)
    nl, _ = _table("random_models_seed1")
    row = df[(df.model == "fixed_hip") & np.isfinite(df.omega_all)].iloc[0]
    rec = nl[(nl.model == row.model) & (nl["index"] == row["index"])].iloc[0]
    p = ModelParams.from_dict({k: rec[k] for k in ModelParams.__dataclass_fields__})
    _same_edge(linear_min_stride_frequency(p, row.model, terms=ALL_TERMS).omega,
               float(row.omega_all), 0.01)
    return 1


def _sway_rows(key):
    """The swaying theory's lateral multiplier of one row per model, recomputed (chapter 16)."""
    from frontal.analysis.linear_sway import sway_multipliers
    from frontal.book.studies_linear import lateral_multiplier

    df, _ = _table(key)
    n = 0
    for model, g in df.groupby("model"):
        row = g[np.isfinite(g.sway_lateral)].iloc[0]
        r = sway_multipliers(BENCHMARK.replace(hip_width=float(row.hip_width)), model,
                             float(row.omega))
        assert abs(lateral_multiplier(r.multipliers).real - row.sway_lateral) <= MULTIPLIER_TOL, \
            (key, model)
        n += 1
    return n


def _why_gains(key):
    from frontal.book.studies_why import _far_gain_point

    df, meta = _table(key)
    params = ModelParams(**meta["parameters"]["params"])
    rows = _picks(df[df.model.isin(["fixed_hip", "fixed_ankle"])])
    for _, row in rows.iterrows():
        ours = _far_gain_point((row.model, float(row.factor), params))
        _same_edge(ours["omega_min"], float(row.omega_min), 0.01)
    return len(rows)


def _edge_margins(key):
    """The edge (omega and kind) of the first two cases, searched again (chapter 14)."""
    df, meta = _table(key)
    n = 0
    for case in meta["parameters"]["cases"][:2]:
        row = df[df.case == case["case"]].iloc[0]
        r = min_stride_frequency(ModelParams(**case["params"]), case["model"])
        _same_edge(r.omega, float(row.omega_min), 0.01)
        assert r.edge.kind == row.edge_kind, (case["case"], r.edge.kind, row.edge_kind)
        n += 1
    return n


def _why_inverse(key):
    """The baseline set's C3 number (fixed hip, k 7 -> 14 kN/m at w = 0.54 m), searched again."""
    df, _ = _table(key)
    row = df[(df.set == "baseline") & (df.rule == "lowest")
             & (df.feature == "C3_fixed_hip")].iloc[0]
    s = BENCHMARK.replace(hip_width=0.54, mass=80.0)
    a, b = (min_stride_frequency(s.replace(stiffness=k), "fixed_hip").omega for k in (7e3, 14e3))
    ours = 100 * (b / a - 1)
    # both edges within 0.01 rad/s: the rise within 100 * 0.01 (1/a + b/a^2)
    assert abs(ours - float(row.value)) <= 100 * 0.01 * (1 / a + b / a ** 2) + 1e-9, \
        (ours, row.value)
    return 1


def _liftoff_tangency(key):
    """The search's edge and the cycle followed up from 16.0 rad/s, recomputed (chapter 14)."""
    from frontal.book.studies_edges import _follow_sheet

    df, meta = _table(key)
    prm = meta["parameters"]
    r = min_stride_frequency(BENCHMARK, "extended")
    lost = [e for e in r.special_points if e.kind == "grazing"
            and e.event == "trailing_force_dip"]
    assert lost and lost[0].kind == df.edge_kind.iloc[0] and lost[0].event == df.edge_event.iloc[0]
    _same_edge(lost[0].omega, float(df.edge_omega.iloc[0]), 0.01)
    rows, end = _follow_sheet(BENCHMARK, *prm["below"], prm["steps"], 15.5)
    below = df[df.sheet == "from below"].sort_values("omega")
    assert abs(end - float(below.lost_at.iloc[0])) <= 1.0001 * prm["steps"][1], (end, below.lost_at)
    for ours, theirs in ((rows[0], below.iloc[0]), (rows[-1], below.iloc[-1])):
        assert abs(ours["omega"] - theirs.omega) < 1e-9
        assert abs(ours["max_multiplier"] - theirs.max_multiplier) <= 1e-4 * theirs.max_multiplier
        assert abs(ours["liftoff_rate"] - theirs.liftoff_rate) <= 1e-3 * abs(theirs.liftoff_rate)
    return 2


def _edge_tolerance(key):
    """Two rows (the first and the middle) searched again at their tolerance (chapter 14)."""
    from frontal.book.studies_edges import TOLERANCE_CASES, _tolerance_point

    df, _ = _table(key)
    cases = {c: (n, m, a) for c, n, m, a in TOLERANCE_CASES}
    rows = _picks(df)
    for _, row in rows.iterrows():
        ours = _tolerance_point((row.case, *cases[row.case], float(row.rtol)))
        _same_edge(ours["omega_min"], float(row.omega_min), 0.01)
        assert ours["edge_kind"] == row.edge_kind, (row.case, row.rtol, ours["edge_kind"])
    return len(rows)


def _sampling(key):
    """A benchmark search and a cohort search, as run and refined, searched again (chapter 14)."""
    from frontal.book.studies_edges import _sampling_point

    df, meta = _table(key)
    prm = meta["parameters"]
    fields = list(ModelParams.__dataclass_fields__)
    srch = df[df.row == "search"]
    picks = [srch[(srch.case == "benchmark") & (srch.model == "fixed_hip")].iloc[0]]
    coh = srch[srch.case.str.startswith("cohort")]
    if len(coh):
        picks.append(coh.iloc[len(coh) // 2])
    cohort = {(int(c[0]), c[1]): dict(zip(fields, c[2:])) for c in prm["cohort"]}
    for row in picks:
        p = (dict(BENCHMARK.__dict__) if row["index"] < 0
             else cohort[(int(row["index"]), row.model)])
        ours = _sampling_point((row.case, row.model, int(row.max_step_factor), int(row["index"]),
                                p, False))
        _same_edge(ours["omega_min"], float(row.omega_min), 0.01)
        _same_edge(ours["omega_min_refined"], float(row.omega_min_refined), 0.01)
        assert (ours["n_bands"], ours["n_bands_refined"]) == (row.n_bands, row.n_bands_refined)
        assert ours["n_unresolved"] > 0 if row.n_unresolved > 0 else ours["n_unresolved"] == 0
    return len(picks)


def _c18_tolerance(key):
    """Two rows (the first and the middle) searched again at their tolerance (chapter 10)."""
    from frontal.book.studies_compare import _c18_point

    df, _ = _table(key)
    rows = _picks(df)
    for _, row in rows.iterrows():
        ours = _c18_point((float(row.rtol), row.set, row.model))
        _same_edge(ours["omega_min"], float(row.omega_min), 0.01)
        assert ours["edge_kind"] == row.edge_kind, (row.set, row.model, row.rtol)
    return len(rows)


def _bounce_chart(key):
    """omega_b / omega_n of two grid points recomputed (chapter 8)."""
    from frontal import predict
    from frontal.book.studies_predict import robot_with_groups

    df, _ = _table(key)
    rows = _picks(df[np.isfinite(df.ratio)])
    for _, row in rows.iterrows():
        r = predict.bounce_resonance(robot_with_groups(float(row.retraction_over_sag),
                                                       float(row.damping_ratio),
                                                       float(row.swing_fraction)))
        assert abs(r.ratio - row.ratio) <= 2e-5, (row.retraction_over_sag, r.ratio, row.ratio)
    return len(rows)


def _bounce_width(key):
    """omega_b and omega_s,min of two rows of the width study recomputed (chapter 8)."""
    from frontal import predict

    df, _ = _table(key)
    rows = _picks(df[np.isfinite(df.omega_min)])
    for _, row in rows.iterrows():
        p = BENCHMARK.replace(**{f: float(row[f]) for f in ("mass", "stiffness", "leg_length",
                                                             "hip_width")})
        assert abs(predict.bounce_resonance(p).omega - row.omega_b) <= 1e-3
        _same_edge(min_stride_frequency(p, row.model).omega, float(row.omega_min), 0.01)
    return len(rows)


def _stance_friction(key):
    """One stance (the first set and control in the table) computed again (chapter 9): the
    numbers the book shows from it (how long before liftoff and after touchdown the needed
    coefficient exceeds 1, its median) agree. The recorded points themselves may sit 1e-7 s
    apart, since the orbit is solved to the map's noise, not bit for bit."""
    from frontal.book.studies_extended import _friction_point, friction_table

    df, _ = _table(key)
    row = df.iloc[0]
    ours = _friction_point((row.set, bool(row.stance_pd)))
    theirs = df[(df.set == row.set) & (df.stance_pd == row.stance_pd)]
    a, b = friction_table(ours), friction_table(theirs)
    assert len(a) == len(b) == 1
    for col, tol in (("stance_s", 1e-6), ("before_liftoff_ms", 1e-3), ("after_touchdown_ms", 1e-3),
                     ("mu_median", 1e-5)):
        assert abs(float(a[col].iloc[0]) - float(b[col].iloc[0])) <= tol, (col, a[col], b[col])
    return 1


def _robustness(key):
    """The first and the middle solve of the robustness study searched again (chapter 15)."""
    from frontal.book.studies_robust import _point, item_key, items

    df, _ = _table(key)
    by_key = {item_key(it): it for it in items()}
    rows = _picks(df)
    for _, row in rows.iterrows():
        ours = _point(by_key[(row.group, row.variant, row["name"], row.model, bool(row.active))])
        if "w_min" in ours:  # a threshold bisection (resolution 1e-3 m)
            _same_edge(ours["w_min"], float(row.w_min), 1e-3)
            continue
        _same_edge(ours["omega_min"], float(row.omega_min), 0.01)
        _same_edge(ours["omega_min_first"], float(row.omega_min_first), 0.01)
    return len(rows)


CHECKS = {
    **{k: _sweep_rows for k in ("mass_sweep", "inertia_sweep", "stiffness_sweep",
                                "leg_length_sweep", "hip_width_sweep", "random_models_seed1",
                                "random_models_seed2", "same_natural_frequency")},
    **{k: _map_rows for k in ("map_fixed_hip_hip_width", "map_fixed_hip_natural_frequency",
                              "map_fixed_ankle_hip_width", "map_fixed_ankle_natural_frequency",
                              "map_extended_hip_width")},
    "branches": _branches, "threshold_widths": _thresholds,
    "threshold_widths_models": _thresholds, "conventions": _conventions,
    "compare_passive": _compare, "compare_active": _compare, "gain_sweep": _gains,
    "leg_mass_offset": _leg_mass_offset, "design": _design,
    "linear_branches": _linear_rows, "linear_convergence": _linear_rows,
    "linear_cohort_seed1": _linear_edges, "linear_scaling": _linear_edges,
    "linear_sway_cohort_seed1": _sway_edges, "linear_sway_convergence": _sway_rows,
    "why_gains": _why_gains, "edge_margins": _edge_margins, "why_inverse": _why_inverse,
    "liftoff_tangency": _liftoff_tangency, "edge_tolerance": _edge_tolerance,
    "sampling": _sampling, "c18_tolerance": _c18_tolerance,
    "bounce_chart": _bounce_chart, "bounce_width_seed1": _bounce_width,
    "stance_friction": _stance_friction, "robustness": _robustness,
}

COMMITTED = sorted(p.stem for p in Path(DATA_DIR).glob("*.json") if not p.stem.endswith(".quick"))


def test_every_committed_table_has_a_spot_check():
    assert sorted(set(COMMITTED) - set(CHECKS)) == []


@pytest.mark.parametrize("key", COMMITTED)
def test_spot_check(key):
    if key not in CHECKS:
        pytest.fail(f"no spot check for {key}")
    assert CHECKS[key](key) >= 1, f"{key}: no eligible row to recompute"
