"""The computations behind the book's chapters (one function per study).

Chapters stay short: each calls one function here through
:func:`frontal.cache.cached`, so the full-size results are computed once
(``recompute=True``) and read back from ``data/`` afterwards. Every function
takes its grid as arguments; :data:`GRIDS` holds the full-size and quick
grids the chapters use.

All frequencies are in rad/s, lengths in m, masses in kg, stiffness in N/m.
"""
from __future__ import annotations

import itertools
import math

import numpy as np
import pandas as pd

from . import predict
from .params import BENCHMARK, ModelParams
from .search import min_hip_width, min_stride_frequency

MODELS = ("fixed_hip", "fixed_ankle")


# --------------------------------------------------------------------------
# running many searches
# --------------------------------------------------------------------------
def derived_columns(df: pd.DataFrame) -> pd.DataFrame:
    """Add omega_n, l_eq, rho, omega_p, k_hat and the paper's predictions to a sweep table."""
    df = df.copy()
    ps = [ModelParams.from_dict({k: row[k] for k in ModelParams.__dataclass_fields__})
          for row in df.to_dict("records")]
    df["omega_n"] = [p.natural_frequency for p in ps]
    df["l_eq"] = [p.equilibrium_length for p in ps]
    df["rho"] = [p.rho for p in ps]
    df["omega_p"] = [p.pendulum_frequency for p in ps]
    df["k_hat"] = [p.dimensionless_stiffness for p in ps]
    df["omega_pred"] = [predict.min_stride_frequency(p) for p in ps]
    df["w_min_eq3"] = [predict.min_hip_width(p) for p in ps]
    if "omega_min" in df:
        df["omega_hat"] = df["omega_min"] / np.sqrt(9.81 / np.hypot(df.leg_length, df.rho))
    return df


def run_min_frequency(params_list, model, progress=False, **kw) -> pd.DataFrame:
    """One row per parameter set: its fields and ``min_stride_frequency(...).to_dict()``.

    Uses :func:`frontal.sweep.sweep` when it is available (parallel,
    checkpointed), else a plain loop with the same output.
    """
    params_list = list(params_list)
    try:
        from .sweep import sweep
    except ImportError:
        sweep = None
    if sweep is not None:
        df = sweep(params_list, model, progress=progress, **kw)
    else:
        rows = []
        for p in params_list:
            r = min_stride_frequency(p, model, **kw)
            rows.append({**p.to_dict(), **r.to_dict()})
        df = pd.DataFrame(rows)
    df["model"] = model if isinstance(model, str) else model.name
    return derived_columns(df)


def grid(base: ModelParams, **axes) -> list[ModelParams]:
    """Cartesian product of parameter values, e.g. ``grid(p, mass=[50, 60], stiffness=[8e3])``."""
    names = list(axes)
    return [base.replace(**dict(zip(names, vals)))
            for vals in itertools.product(*(axes[n] for n in names))]


def sweep_models(params_list, models=MODELS, resolution=0.01) -> pd.DataFrame:
    """:func:`run_min_frequency` for each model, stacked."""
    return pd.concat([run_min_frequency(params_list, m, resolution=resolution) for m in models],
                     ignore_index=True)


# --------------------------------------------------------------------------
# chapter 2: a cycle and its branch
# --------------------------------------------------------------------------
def branches(params: ModelParams = BENCHMARK, models=MODELS) -> pd.DataFrame:
    """Largest multiplier along the continuation branch, for each model (Fig. 'mu vs omega')."""
    out = []
    for m in models:
        r = min_stride_frequency(params, m)
        b = r.branch.copy()
        b["model"] = m
        b["omega_min"] = r.omega
        b["upper_edge"] = r.upper_edge
        b["crossing"] = r.crossing
        out.append(b)
    return pd.concat(out, ignore_index=True)


# --------------------------------------------------------------------------
# chapters 3, 4, 6: one-parameter sweeps
# --------------------------------------------------------------------------
def one_parameter_sweep(base: ModelParams, field: str, values, curves: dict,
                        models=MODELS, resolution=0.01) -> pd.DataFrame:
    """omega_s,min against ``field`` for several curves.

    ``curves`` maps a curve label to a dict of parameter changes applied to
    ``base`` (for example ``{"k = 10 kN/m": {"stiffness": 1e4}}``).
    """
    frames = []
    for label, changes in curves.items():
        ps = [base.replace(**{**changes, field: v}) for v in values]
        df = sweep_models(ps, models, resolution)
        df["curve"] = label
        frames.append(df)
    return pd.concat(frames, ignore_index=True)


def doubling_effect(df: pd.DataFrame, field: str = "stiffness") -> pd.DataFrame:
    """Relative rise of omega_s,min when ``field`` doubles, from a sweep table.

    For every value v with 2 v also on the grid (same model and curve):
    rise = omega_min(2 v) / omega_min(v) - 1 (in %).
    """
    rows = []
    for (model, curve), g in df.groupby(["model", "curve"]):
        s = g.set_index(field)["omega_min"]
        for v in s.index:
            w = 2 * v
            hit = [u for u in s.index if math.isclose(u, w, rel_tol=1e-9)]
            if hit and np.isfinite(s[v]) and np.isfinite(s[hit[0]]):
                rows.append({"model": model, "curve": curve, field: v, f"{field}_x2": w,
                             "omega_low": s[v], "omega_high": s[hit[0]],
                             "rise_pct": 100 * (s[hit[0]] / s[v] - 1)})
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------
# chapter 5: hip width and its threshold
# --------------------------------------------------------------------------
def hip_width_sweep(base: ModelParams, widths, omega_ns, models=MODELS,
                    resolution=1e-4) -> pd.DataFrame:
    """omega_s,min against hip width at several natural frequencies (Fig. 6a,b).

    omega_n is set through the mass at the base stiffness
    (:meth:`ModelParams.with_natural_frequency`, ``keep="stiffness"``). The
    fine ``resolution`` (rad/s) resolves the paper's 0.04 % sensitivities.
    """
    frames = []
    for wn in omega_ns:
        b = base.with_natural_frequency(wn, keep="stiffness")
        df = sweep_models([b.replace(hip_width=w) for w in widths], models, resolution)
        df["omega_n_target"] = wn
        df["curve"] = f"ω_n = {wn:g} rad/s"
        frames.append(df)
    return pd.concat(frames, ignore_index=True)


def width_sensitivity(df: pd.DataFrame, pairs=((0.36, 0.34), (0.54, 0.52))) -> pd.DataFrame:
    """Rise of omega_s,min (%) when the hip width drops from w1 to w2 (paper: 3 %, 0.1 %, ...)."""
    rows = []
    for (model, wn), g in df.groupby(["model", "omega_n_target"]):
        s = g.set_index(g.hip_width.round(6))["omega_min"]
        for w1, w2 in pairs:
            a, b = s.get(round(w1, 6), np.nan), s.get(round(w2, 6), np.nan)
            rows.append({"model": model, "omega_n": wn, "w_from": w1, "w_to": w2,
                         "omega_from": a, "omega_to": b, "rise_pct": 100 * (b / a - 1)})
    return pd.DataFrame(rows)


def threshold_widths(base: ModelParams, leg_lengths, omega_ns, models=("fixed_hip",),
                     lo=0.01, hi=1.5, resolution=1e-3) -> pd.DataFrame:
    """Computed threshold hip width (bisection, :func:`frontal.search.min_hip_width`).

    One row per (model, l0, omega_n) with w_min, rho_min = w_min/2, l_eq,
    sqrt(l_eq)/rho_min (paper Fig. 7) and eq. 3's prediction.
    """
    rows = []
    for model, l0, wn in itertools.product(models, leg_lengths, omega_ns):
        p = base.replace(leg_length=l0).with_natural_frequency(wn, keep="stiffness")
        w = min_hip_width(p, model, lo=lo, hi=hi, resolution=resolution)
        rows.append({"model": model, "leg_length": l0, "omega_n": p.natural_frequency,
                     "mass": p.mass, "stiffness": p.stiffness, "l_eq": p.equilibrium_length,
                     "w_min": w, "rho_min": w / 2,
                     "sqrt_leq_over_rho": math.sqrt(p.equilibrium_length) / (w / 2),
                     "w_min_eq3": predict.min_hip_width(p)})
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------
# chapters 7, 8: random models (Table I)
# --------------------------------------------------------------------------
TABLE_I = {"mass": (50.0, 100.0), "stiffness": (6e3, 20e3), "leg_length": (0.7, 1.2),
           "omega_n": (8.0, 20.0)}
"""The paper's ranges (Table I; omega_n from the text)."""


def draw_models(n: int, seed: int, ranges=TABLE_I, base: ModelParams = BENCHMARK):
    """``n`` random (m, k, l0) as in the paper: draw omega_n and k, m = k / omega_n².

    Draws are rejected until m lies in its range (the paper keeps m in
    50–100 kg). Returns a list of ModelParams with the base hip width
    (replaced later by one above the computed threshold).
    """
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        wn = rng.uniform(*ranges["omega_n"])
        k = rng.uniform(*ranges["stiffness"])
        m = k / wn ** 2
        l0 = rng.uniform(*ranges["leg_length"])
        if ranges["mass"][0] <= m <= ranges["mass"][1]:
            out.append(base.replace(mass=m, stiffness=k, leg_length=l0))
    return out, rng


def random_models(n: int = 50, seed: int = 1, margin=(1.1, 1.3), models=MODELS,
                  threshold_model="fixed_hip", resolution=0.01) -> pd.DataFrame:
    """The Table I cohort: random models with a hip width above the computed threshold.

    For each model the threshold width w_thr of ``threshold_model`` is
    computed by bisection (resolution 1 mm); the hip width is then
    w = f w_thr with f drawn uniformly from ``margin`` (default 1.1–1.3, i.e.
    10–30 % above this implementation's threshold, not above eq. 3's). Then
    omega_s,min is computed for every model in ``models``.
    """
    ps, rng = draw_models(n, seed)
    final = []
    thr = []
    for p in ps:
        w_thr = min_hip_width(p, threshold_model, lo=0.01, hi=2.0, resolution=1e-3)
        thr.append(w_thr)
        f = rng.uniform(*margin)
        final.append(p.replace(hip_width=f * w_thr) if math.isfinite(w_thr) else p)
    frames = []
    for m in models:
        df = run_min_frequency(final, m, resolution=resolution)
        df["w_threshold"] = thr
        df["index"] = range(len(final))
        frames.append(df)
    out = pd.concat(frames, ignore_index=True)
    out["seed"] = seed
    return out


def same_natural_frequency(base: ModelParams, omega_ns, masses, models=MODELS,
                           resolution=1e-3) -> pd.DataFrame:
    """omega_s,min for equal omega_n reached by different (m, k) (Fig. 8b, claim C11)."""
    frames = []
    for wn in omega_ns:
        ps = [base.replace(mass=m, stiffness=m * wn ** 2) for m in masses]
        df = sweep_models(ps, models, resolution)
        df["omega_n_target"] = wn
        frames.append(df)
    return pd.concat(frames, ignore_index=True)


# --------------------------------------------------------------------------
# chapter 9: conventions the paper leaves open
# --------------------------------------------------------------------------
VARIANTS = {
    "baseline": {},
    "swing fraction 0.3": {"swing_fraction": 0.3},
    "swing fraction 0.5": {"swing_fraction": 0.5},
    "sinusoid profile": {"profile": "sinusoid"},
    "damping ratio 0.05": {"damping_ratio": 0.05},
    "damping ratio 0.2": {"damping_ratio": 0.2},
    "retraction 0.1 l0": {"retraction": 0.1},
    "retraction 0.3 l0": {"retraction": 0.3},
    "torso offset 0": {"torso_offset": 0.0},
    "torso offset 0.1 m": {"torso_offset": 0.1},
    "torso offset 0.3 m": {"torso_offset": 0.3},
}
"""One change at a time from the baseline conventions (MODEL_NOTES)."""


def convention_sensitivity(base: ModelParams, variants=VARIANTS, omega_ns=(11.0, 16.0),
                           models=MODELS, thresholds=True) -> pd.DataFrame:
    """omega_s,min (both models) and the fixed-hip threshold width under each variant."""
    rows = []
    for name, changes in variants.items():
        for wn in omega_ns:
            p = base.replace(**changes).with_natural_frequency(wn, keep="stiffness")
            for m in models:
                r = min_stride_frequency(p, m)
                rows.append({"variant": name, "model": m, "omega_n": wn,
                             "hip_width": p.hip_width, **{f: getattr(p, f) for f in changes},
                             "omega_min": r.omega, "crossing": r.crossing,
                             "upper_edge": r.upper_edge, "reason": r.reason,
                             "omega_pred": predict.min_stride_frequency(p),
                             "w_threshold": (min_hip_width(p, m, lo=0.01, hi=1.5,
                                                           resolution=2e-3)
                                             if thresholds and m == "fixed_hip" else np.nan)})
    return pd.DataFrame(rows)
