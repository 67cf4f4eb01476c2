"""Cached computations and claim assessments for the chapters
"Comparison with the extended model" (C14, C15) and "Active stance control"
(C16-C19). The comparisons themselves are :mod:`frontal.book.studies_extended`.

Verdicts use ``omega_min``, the lower edge of the lowest stable band on the
followed branch; :func:`first_band_frame` gives the same table under the
first-band rule (the first band met on the way down), so the chapters can say which
verdicts depend on the rule.
"""
from __future__ import annotations

import functools
import math

import numpy as np
import pandas as pd

from . import claims as C
from .cache import cached
from ..dynamics.params import BENCHMARK
from ..analysis.search import min_stride_frequency
from .studies_extended import ACTIVE_CONTROL, PARAM_SETS, compare_models

GAIN_FACTORS = (0.5, 1.0, 2.0, 4.0, 8.0)
"""Multiples of the paper's gains for the gain sweep (C19); 1 = the paper's."""


def _sets(quick):
    return dict(list(PARAM_SETS.items())[:1]) if quick else PARAM_SETS


def _compare_one(item, active=False, all_bands=True) -> dict:
    name, params = item
    df = compare_models({name: params}, active=active, all_bands=all_bands)
    return {"rows": df.to_dict("records")}


def comparison_study(active=False, recompute=False, quick=False, executor=None):
    """omega_s,min of the three models for the five sets, passive or active.

    One task per parameter set on :func:`frontal.analysis.sweeps.map_points` (all cores).
    """
    from ..analysis.sweeps import map_points

    sets = _sets(quick)
    p = {"sets": {k: v.to_dict() for k, v in sets.items()}, "active": bool(active),
         "all_bands": not quick}
    key = "compare_active" if active else "compare_passive"

    def compute():
        func = functools.partial(_compare_one, active=active, all_bands=not quick)
        out = map_points(func, list(sets.items()), executor=executor, progress=False,
                         key=lambda it: it[0])
        rows = [r for rs in out["rows"] for r in rs]
        return pd.DataFrame(rows)

    return cached(key, p, compute, recompute=recompute, quick=quick)


def _gain_point(item) -> dict:
    model, f = item
    r = min_stride_frequency(BENCHMARK, model, control=gain_control(model, f))
    return {"model": model, "factor": f, "omega_min": r.omega, "crossing": r.crossing,
            "reason": r.reason, "upper_edge": r.upper_edge, "found": r.found,
            **_edge_cols(r)}


def _edge_cols(r) -> dict:
    d = r.to_dict()
    return {k: d[k] for k in ("edge_kind", "edge_event", "edge_omega", "edge_value", "n_bands",
                              "omega_min_first_band", "bands", "branch_end",
                              "branch_end_event") if k in d}


def gain_study(recompute=False, quick=False, models=("fixed_hip", "fixed_ankle", "extended"),
               executor=None):
    """omega_s,min at the benchmark set against multiples of the paper's stance gains."""
    from ..analysis.sweeps import map_points

    factors = (1.0, 4.0) if quick else GAIN_FACTORS
    models = ("fixed_hip", "fixed_ankle") if quick else models

    def compute():
        items = [(m, f) for m in models for f in factors]
        out = map_points(_gain_point, items, executor=executor, progress=False)
        return out[["model", "factor", "omega_min", "crossing", "reason", "upper_edge",
                    "found", "edge_kind", "edge_event", "n_bands", "omega_min_first_band",
                    "bands", "branch_end", "branch_end_event"]]

    return cached("gain_sweep", {"factors": list(factors), "models": list(models)}, compute,
                  recompute=recompute, quick=quick)


def gain_control(model, factor):
    """The paper's stance gains scaled by ``factor``; K_D from damping ratio 0.1 each time.

    Extended model: stance ankle 150 and stance hip 300 N m/rad scaled, swing hip
    kept at 500 N m/rad (it places the foot; the paper raises only stance gains).
    """
    if model == "extended":
        return {"kp_ankle": 150.0 * factor, "kp_hip": 300.0 * factor, "kp_swing": 500.0}
    return {"kp": ACTIVE_CONTROL[model]["kp"] * factor}


# ------------------------------------------- C18 against the integrator tolerance
C18_TOLERANCES = (1e-9, 1e-10, 1e-11, 1e-12)
"""Integrator rtol values of :func:`c18_tolerance_study` (atol = rtol / 100); 1e-10 is the default."""


def tolerance_row(params, model, control, rtol) -> dict:
    """One search at integrator tolerance ``rtol`` (atol = rtol / 100): ``rtol``,
    ``omega_min``, the kind and event of its edge, the bands, the deepest scuff of the
    released foot along the branch and over its stable cycles (m) and the maps it took."""
    r = min_stride_frequency(params, model, control=control, rtol=rtol, atol=rtol * 1e-2)
    return {"rtol": rtol, "omega_min": r.omega, "edge_kind": r.edge.kind if r.edge else "",
            "edge_event": (r.edge.event or "") if r.edge else "", "bands": r.bands_text(),
            "n_bands": r.n_bands, "scuff_depth_max": r.scuff_depth_max,
            "scuff_depth_max_stable": r.scuff_depth_max_stable, "nmaps": r.nmaps}


def _c18_point(item) -> dict:
    rtol, name, model = item
    return {"set": name, "model": model,
            **tolerance_row(PARAM_SETS[name], model, ACTIVE_CONTROL[model], rtol)}


def c18_tolerance_study(recompute=False, quick=False, executor=None):
    """The active comparison of claim C18 (every set, the three models with the paper's stance
    PDs) at the integrator tolerances :data:`C18_TOLERANCES`: one row per (rtol, set, model)
    with omega_s,min and the kind and event of its edge. :func:`c18_by_tolerance` gives the
    claim's number and verdict at each tolerance."""
    from ..analysis.sweeps import map_points

    tols = C18_TOLERANCES[:2] if quick else C18_TOLERANCES
    items = [(t, n, m) for t in tols for n in _sets(quick)
             for m in ("fixed_hip", "fixed_ankle", "extended")]

    def compute():
        out = map_points(_c18_point, items, executor=executor, progress=False)
        return out[["rtol", "set", "model", "omega_min", "edge_kind", "edge_event",
                    "scuff_depth_max", "scuff_depth_max_stable", "nmaps"]]

    return cached("c18_tolerance", {"rtol": list(tols), "atol": "rtol / 100",
                                    "sets": list(_sets(quick))}, compute,
                  recompute=recompute, quick=quick)


def c18_by_tolerance(df: pd.DataFrame) -> pd.DataFrame:
    """Per rtol of a :func:`c18_tolerance_study` table: C18's number (median over the sets of
    1 - extended / fixed hip, %, both controlled), whether the extended model stays above the
    fixed ankle in every set, the verdict under the ledger's criterion, and how many of the
    extended model's edges are grazing edges."""
    rows = []
    for rtol, g in df.groupby("rtol", sort=False):
        med, short, v = c18_verdict(g)
        ext = g[g.model == "extended"]
        rows.append({"rtol": float(rtol), "median_pct": med, "above_fixed_ankle": short,
                     "verdict": v, "grazing_edges": int((ext.edge_kind == "grazing").sum()),
                     "sets": int(len(ext))})
    return pd.DataFrame(rows).sort_values("rtol", ascending=False, ignore_index=True)


# ---------------------------------------------------------------- claims
def c18_verdict(active: pd.DataFrame):
    """``(median, short, verdict)`` of claim C18 from an active comparison (columns ``set``,
    ``model``, ``omega_min``): the median over the sets of 1 - extended / fixed hip (%),
    whether the extended model is above the fixed ankle in every set, and the verdict
    (reproduced within 10-20 % and above the fixed ankle in every set)."""
    a_ext = active[active.model == "extended"].set_index("set").omega_min
    a_fh = active[active.model == "fixed_hip"].set_index("set").omega_min
    a_fa = active[active.model == "fixed_ankle"].set_index("set").omega_min
    rel = ((1 - a_ext / a_fh) * 100).dropna()
    med = float(rel.median()) if len(rel) else math.nan
    short = bool(((a_ext - a_fa).dropna() > 0).all()) if len(rel) else False
    v = C.in_range(med, 10, 20) if short else ("partly" if C.in_range(med, 10, 20) != "not"
                                               else "not")
    return med, short, v


def first_band_frame(df):
    """``df`` with ``omega_min`` (and ``crossing``, ``upper_edge``) taken from the first
    stable band met on the way down instead of the lowest band."""
    out = df.copy()
    if "omega_min_first" in out:
        out["omega_min"] = out["omega_min_first"]
        for c in ("crossing", "upper_edge", "edge_kind", "edge_event"):
            if f"{c}_first" in out:
                out[c] = out[f"{c}_first"]
    return out


def _rel(df, model, ref):
    a = df[df.model == model].set_index("set").omega_min
    b = df[df.model == ref].set_index("set").omega_min
    return (a / b - 1).dropna()


def assess_passive(df) -> list:
    """C14 (fixed ankle vs fixed hip within 1 %), C15 (extended close to both)."""
    rows = []
    rel = _rel(df, "fixed_ankle", "fixed_hip")
    worst = float(rel.abs().max()) * 100 if len(rel) else math.nan
    v = ("reproduced" if worst < 1 else "partly" if worst < 5 else "not") if len(rel) else "not"
    rows.append(C._row("C14", f"max |fixed ankle / fixed hip − 1| = {C.fmt(worst)} % over "
                       f"{len(rel)} sets", f"{C.fmt(worst - 1)} points above 1 %", v,
                       "reproduced < 1 %, partly < 5 %"))
    e1 = _rel(df, "extended", "fixed_hip").abs() * 100
    e2 = _rel(df, "extended", "fixed_ankle").abs() * 100
    worst = float(max(e1.max(), e2.max())) if len(e1) and len(e2) else math.nan
    v = ("reproduced" if worst <= 5 else "partly" if worst <= 20 else "not") \
        if math.isfinite(worst) else "not"
    rows.append(C._row("C15", f"extended vs simple models: up to {C.fmt(worst)} % apart "
                       f"({len(e1)} sets)", f"{C.fmt(worst)} %", v,
                       "'closely aligned' read as reproduced <= 5 %, partly <= 20 %"))
    return rows


def assess_active(passive, active, gains=None) -> list:
    rows = []

    def change(model):
        p = passive[passive.model == model].set_index("set").omega_min
        a = active[active.model == model].set_index("set").omega_min
        return (a / p - 1).dropna() * 100

    ch = change("fixed_hip")
    worst = float(ch.abs().max()) if len(ch) else math.nan
    rows.append(C._row("C16", f"fixed hip, K_P = 150: change {C.fmt(float(ch.median()))} % "
                       f"(max |change| {C.fmt(worst)} %, {len(ch)} sets)", f"{C.fmt(worst)} %",
                       "reproduced" if worst < 1 else ("partly" if worst < 5 else "not"),
                       "reproduced if |change| < 1 % for every set, partly < 5 %"))
    ca = change("fixed_ankle")
    med = float(-ca.median()) if len(ca) else math.nan
    rows.append(C._row("C17", f"fixed ankle, K_P = 300: ω_s,min {C.fmt(med)} % lower (median, "
                       f"{len(ca)} sets)", f"{C.fmt(med - 85)} points vs 85 %",
                       C.in_range(med, 75, 95), "reproduced within 75–95 % lower"))
    med, short, v = c18_verdict(active)
    rows.append(C._row("C18", f"extended active {C.fmt(med)} % below active fixed hip (median); "
                       f"{'above' if short else 'not always above'} active fixed ankle",
                       f"{C.fmt(med - 15)} points vs 15 %", v,
                       "reproduced within 10–20 % and above the fixed ankle in every set"))
    if gains is not None and len(gains):
        hi = gains[gains.factor > 2.0]
        base = gains[gains.factor == 1.0].set_index("model").omega_min
        worse = [(not r.found) or (r.omega_min > base.get(r.model, np.inf) + 0.01)
                 for r in hi.itertuples()]
        frac = 100 * float(np.mean(worse)) if worse else math.nan
        v = "reproduced" if frac >= 50 else ("partly" if frac > 0 else "not")
        rows.append(C._row("C19", f"{C.fmt(frac)} % of (model, gain > 2× paper) cases worse "
                           "than at the paper's gain or without a stable cycle",
                           "—", v, "'often' read as at least half of the cases"))
    return rows


LEG_MASS_OFFSETS = (0.15, 0.3, 0.45, 0.6)
"""l_m (m) values for the extended model's leg-mass position study (default 0.3 m)."""


def _offset_point(lm) -> dict:
    r = min_stride_frequency(BENCHMARK.replace(leg_mass_offset=lm), "extended")
    return {"leg_mass_offset": lm, "omega_min": r.omega, "crossing": r.crossing,
            "reason": r.reason, "upper_edge": r.upper_edge, **_edge_cols(r)}


def leg_mass_offset_study(recompute=False, quick=False, executor=None):
    """Extended model: omega_s,min at the benchmark set against the leg-mass offset l_m."""
    from ..analysis.sweeps import map_points

    offsets = (0.3,) if quick else LEG_MASS_OFFSETS

    def compute():
        out = map_points(_offset_point, list(offsets), executor=executor, progress=False)
        return out[["leg_mass_offset", "omega_min", "crossing", "reason", "upper_edge",
                    "edge_kind", "edge_event", "n_bands", "omega_min_first_band", "bands"]]

    return cached("leg_mass_offset", {"offsets": list(offsets)}, compute,
                  recompute=recompute, quick=quick)
