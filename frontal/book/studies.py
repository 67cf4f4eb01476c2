"""The computations behind the book's chapters (one function per study).

Chapters stay short: each calls one function here through
:func:`frontal.book.cache.cached`, so the full-size results are computed once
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

from ..analysis import predict
from ..dynamics.params import BENCHMARK, ModelParams
from ..analysis.search import min_hip_width, min_stride_frequency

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

    Uses :func:`frontal.analysis.sweeps.sweep` when it is available (parallel,
    checkpointed), else a plain loop with the same output.
    """
    params_list = list(params_list)
    try:
        from ..analysis.sweeps import sweep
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
        b["edge_kind"] = r.edge.kind if r.edge else ""
        b["edge_event"] = (r.edge.event or "") if r.edge else ""
        out.append(b)
    return pd.concat(out, ignore_index=True)


# --------------------------------------------------------------------------
# chapters 3, 4, 6: one-parameter sweeps
# --------------------------------------------------------------------------
def one_parameter_sweep(base: ModelParams, field: str, values, curves: dict,
                        models=MODELS, resolution=0.01) -> pd.DataFrame:
    """omega_s,min against ``field`` for several curves.

    ``curves`` maps a curve label to a dict of parameter changes applied to
    ``base`` (for example ``{"k = 10 kN/m": {"stiffness": 1e4}}``); a
    ``"_models"`` entry restricts that curve to some models.
    """
    frames = []
    for label, changes in curves.items():
        changes = dict(changes)
        only = changes.pop("_models", None)
        ps = [base.replace(**{**changes, field: v}) for v in values]
        df = sweep_models(ps, [m for m in models if only is None or m in only], resolution)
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
                rows.append({"model": model, "curve": curve, "hip_width": g.hip_width.iloc[0],
                             field: v, f"{field}_x2": w,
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
    """Computed threshold hip width (bisection, :func:`frontal.analysis.search.min_hip_width`).

    One row per (model, l0, omega_n) with w_min, rho_min = w_min/2, l_eq,
    sqrt(l_eq)/rho_min (paper Fig. 7) and eq. 3's prediction.
    """
    items = []
    for model, l0, wn in itertools.product(models, leg_lengths, omega_ns):
        p = base.replace(leg_length=l0).with_natural_frequency(wn, keep="stiffness")
        items.append((p, model, lo, hi, resolution))
    rows = map_thresholds(items)
    out = []
    for (p, model, *_), w in zip(items, rows):
        out.append({"model": model, "leg_length": p.leg_length, "omega_n": p.natural_frequency,
                    "mass": p.mass, "stiffness": p.stiffness, "l_eq": p.equilibrium_length,
                    "w_min": w, "rho_min": w / 2,
                    "sqrt_leq_over_rho": math.sqrt(p.equilibrium_length) / (w / 2),
                    "w_min_eq3": predict.min_hip_width(p)})
    return pd.DataFrame(out)


def _threshold_task(item) -> dict:
    p, model, lo, hi, resolution = item
    return {"w_min": min_hip_width(p, model, lo=lo, hi=hi, resolution=resolution)}


def map_thresholds(items) -> list[float]:
    """:func:`frontal.analysis.search.min_hip_width` for many ``(params, model, lo, hi, resolution)``.

    Runs on :func:`frontal.analysis.sweeps.map_points` (all cores) when available.
    """
    items = list(items)
    try:
        from ..analysis.sweeps import map_points
    except ImportError:
        return [_threshold_task(it)["w_min"] for it in items]
    df = map_points(_threshold_task, items, progress=False,
                    key=lambda it: (tuple(sorted(it[0].to_dict().items())),) + tuple(it[1:]))
    return [float(v) for v in df["w_min"]]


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
    thr = map_thresholds([(p, threshold_model, 0.01, 2.0, 1e-3) for p in ps])
    final = []
    for p, w_thr in zip(ps, thr):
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
# chapter 11: conventions the paper leaves open
# --------------------------------------------------------------------------
VARIANTS = {
    "baseline": {"_models": ("fixed_hip", "fixed_ankle", "extended")},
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
    "extended: swing PD on in double support": {
        "_models": ("extended",), "_control": {"swing_pd_double_support": True}},
}
"""One change at a time from the baseline conventions. A variant is a dict of
:class:`ModelParams` changes; the keys ``_models`` (models to run instead of
both simple ones) and ``_control`` (the ``control`` option of the search) are
not parameters. The baseline also runs the extended model (its swing-hip PD
switched off at touchdown), the reference of the last variant."""


REF_FACTOR = 1.3
"""Conventions table: the largest |mu| is compared at the branch's orbit nearest
omega = 1.3 (omega_n + omega_p)."""


def _multiplier_near(r, omega) -> tuple:
    """(omega, largest |mu|) of the branch's accepted orbit nearest ``omega`` (rad/s)."""
    b = r.branch[r.branch.accepted] if len(r.branch) else r.branch
    if not len(b):
        return math.nan, math.nan
    i = (b.omega - omega).abs().idxmin()
    return float(b.loc[i, "omega"]), float(b.loc[i, "max_multiplier"])


def convention_sensitivity(base: ModelParams, variants=VARIANTS, omega_ns=(11.0, 16.0),
                           models=MODELS, thresholds=True, widths=None) -> pd.DataFrame:
    """omega_s,min (both models) and the fixed-hip threshold width under each variant.

    ``widths`` optionally maps a model to the hip width (m) it runs at.
    """
    rows = []
    widths = widths or {}
    for name, spec in variants.items():
        changes = {k: v for k, v in spec.items() if not k.startswith("_")}
        control = spec.get("_control")
        for wn in omega_ns:
            p0 = base.replace(**changes).with_natural_frequency(wn, keep="stiffness")
            for m in spec.get("_models", models):
                p = p0.replace(hip_width=widths.get(m, p0.hip_width))
                try:
                    r = min_stride_frequency(p, m, control=control)
                    d = r.to_dict()
                    res = {"omega_min": r.omega, "crossing": r.crossing,
                           "upper_edge": r.upper_edge, "reason": r.reason,
                           **{k: d[k] for k in ("edge_kind", "edge_event", "n_bands",
                                                "omega_min_first_band", "bands")},
                           }
                    om_ref, mu_ref = _multiplier_near(
                        r, REF_FACTOR * predict.min_stride_frequency(p))
                    res.update(omega_ref=om_ref, max_multiplier_ref=mu_ref)
                except Exception as exc:  # noqa: BLE001 - keep the point, say why
                    res = {"omega_min": math.nan, "crossing": "error", "upper_edge": math.nan,
                           "reason": f"error: {type(exc).__name__}: {exc}"}
                rows.append({"variant": name, "model": m, "omega_n": wn,
                             "hip_width": p.hip_width, **{f: getattr(p, f) for f in changes},
                             **res,
                             "omega_pred": predict.min_stride_frequency(p),
                             "w_threshold": np.nan, "_params": p})
    if thresholds:
        idx = [i for i, r in enumerate(rows) if r["model"] == "fixed_hip"]
        ws = map_thresholds([(rows[i]["_params"], "fixed_hip", 0.01, 1.5, 2e-3) for i in idx])
        for i, w in zip(idx, ws):
            rows[i]["w_threshold"] = w
    for r in rows:
        del r["_params"]
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------
# chapter entry points: grids (full / quick) + cache
# --------------------------------------------------------------------------
NARROW_WIDTH = 0.36
"""Extra fixed-ankle curves of the one-parameter sweeps use this width (m): at
0.54 m the fixed-ankle stable band ends where the cycle is lost rather than
at a multiplier crossing (chapter 5), while at 0.36 m it ends at a flip, as
in the fixed-hip model. The fixed hip has no stable cycle at 0.36 m for
omega_n below about 14 rad/s."""


def _with_narrow(curves: dict) -> dict:
    """``curves`` plus a fixed-ankle-only copy of each at :data:`NARROW_WIDTH`."""
    out = dict(curves)
    for label, ch in curves.items():
        out[f"{label}, w = {NARROW_WIDTH:g} m"] = {**ch, "hip_width": NARROW_WIDTH,
                                                  "_models": ["fixed_ankle"]}
    return out


SWEEP_BASE = BENCHMARK.replace(hip_width=0.54)
"""Base of the one-parameter sweeps (chapters 3, 4, 6): the benchmark with
w = 0.54 m, the top of the paper's width range. The paper does not give the
widths of its sweeps; 0.45 m lies below this implementation's fixed-hip
threshold for omega_n <= 10.5 rad/s (chapter 5), which would leave holes in
the mass and stiffness sweeps."""

THRESHOLD_HI = {"fixed_hip": 1.5, "fixed_ankle": 0.6}
"""Upper bracket of the threshold bisection (m). The fixed-ankle model loses
its stable cycle again at very wide hips (chapter 5), so its bracket stops
just above the paper's width range."""


def censor(df: pd.DataFrame) -> pd.DataFrame:
    """Treat a band that reaches the bottom of the scan as having no measured edge.

    :func:`frontal.analysis.search.min_stride_frequency` reports ``crossing == "none"``
    ("stable down to omega_min") with ``omega`` at the lower end of its scan
    (0.2 x omega_max); that number is a bound, not an edge. Such rows keep it in
    ``omega_min_bound`` and get ``omega_min = nan`` and ``censored = True``.
    """
    if "crossing" not in df or "omega_min" not in df or "censored" in df:
        return df
    df = df.copy()
    cen = (df.crossing == "none") & np.isfinite(df.omega_min)
    df["censored"] = cen
    df["omega_min_bound"] = df.omega_min.where(cen)
    df.loc[cen, "omega_min"] = np.nan
    if "omega_hat" in df:
        df.loc[cen, "omega_hat"] = np.nan
    return df


def _cached(key, params, compute, recompute, quick):
    from .cache import cached

    entry = cached(key, params, compute, recompute=recompute, quick=quick)
    entry.frame = censor(entry.frame)
    return entry


def mass_study(recompute=False, quick=False):
    """Chapter 3: omega_s,min vs mass (Fig. 3) and with/without torso inertia (Fig. 4)."""
    masses = [50.0, 75.0, 100.0] if quick else [float(m) for m in range(50, 101, 5)]
    curves = {f"k = {k / 1e3:g} kN/m": {"stiffness": k} for k in (8e3, 10e3, 14e3)}
    if quick:
        curves = dict(list(curves.items())[1:2])
    curves = _with_narrow(curves)
    p = {"base": SWEEP_BASE, "masses": masses, "curves": curves, "models": MODELS}
    mass = _cached("mass_sweep", p, lambda: one_parameter_sweep(
        SWEEP_BASE, "mass", masses, curves), recompute, quick)
    icurves = _with_narrow({"no inertia (r_g = 0)": {"gyration_radius": 0.0},
                            "r_g = 0.3 m": {"gyration_radius": 0.3}})
    pi = {"base": SWEEP_BASE, "masses": masses, "curves": icurves, "models": MODELS}
    inertia = _cached("inertia_sweep", pi, lambda: one_parameter_sweep(
        SWEEP_BASE, "mass", masses, icurves), recompute, quick)
    return {"mass": mass, "inertia": inertia}


def stiffness_study(recompute=False, quick=False):
    """Chapter 4: omega_s,min vs leg stiffness 6–20 kN/m (Fig. 5)."""
    ks = [6e3, 12e3, 20e3] if quick else [float(k) for k in range(6000, 20001, 1000)]
    curves = {f"m = {m:g} kg": {"mass": m} for m in (60.0, 80.0, 100.0)}
    if quick:
        curves = dict(list(curves.items())[1:2])
    curves = _with_narrow(curves)
    p = {"base": SWEEP_BASE, "stiffness": ks, "curves": curves, "models": MODELS}
    return {"stiffness": _cached("stiffness_sweep", p, lambda: one_parameter_sweep(
        SWEEP_BASE, "stiffness", ks, curves), recompute, quick)}


def hip_width_study(recompute=False, quick=False):
    """Chapter 5: omega_s,min vs hip width (Fig. 6a,b) and the threshold width (Fig. 7)."""
    widths = ([0.34, 0.36, 0.52, 0.54] if quick
              else [round(0.18 + 0.02 * i, 2) for i in range(19)])
    omega_ns = [11.0, 14.0]
    p = {"base": BENCHMARK, "widths": widths, "omega_ns": omega_ns, "models": MODELS,
         "resolution": 1e-4}
    sweep = _cached("hip_width_sweep", p, lambda: hip_width_sweep(
        BENCHMARK, widths, omega_ns), recompute, quick)
    l0s = [0.7, 1.2] if quick else [0.7, 0.825, 0.95, 1.075, 1.2]
    wns = [10.0, 16.0] if quick else [8.0, 10.0, 12.0, 14.0, 16.0, 18.0, 20.0]
    pt = {"base": BENCHMARK, "leg_lengths": l0s, "omega_ns": wns, "resolution": 1e-3,
          "hi": THRESHOLD_HI["fixed_hip"]}
    thr = _cached("threshold_widths", pt, lambda: threshold_widths(
        BENCHMARK, l0s, wns, models=("fixed_hip",), hi=THRESHOLD_HI["fixed_hip"]),
        recompute, quick)
    wns_a = [10.0, 16.0] if quick else [8.0, 11.0, 14.0, 17.0, 20.0]
    pa = {"base": BENCHMARK, "leg_lengths": [0.9], "omega_ns": wns_a, "resolution": 1e-3,
          "hi": THRESHOLD_HI}

    def both():
        return pd.concat([threshold_widths(BENCHMARK, [0.9], wns_a, models=(m,),
                                           hi=THRESHOLD_HI[m]) for m in MODELS],
                         ignore_index=True)

    thr_both = _cached("threshold_widths_models", pa, both, recompute, quick)
    return {"sweep": sweep, "thresholds": thr, "thresholds_models": thr_both}


def leg_length_study(recompute=False, quick=False):
    """Chapter 6: omega_s,min vs l0 (Fig. 6c,d)."""
    l0s = [0.7, 0.95, 1.2] if quick else [round(0.7 + 0.05 * i, 2) for i in range(11)]
    curves = {"m = 80 kg, k = 10 kN/m": {"mass": 80.0, "stiffness": 10e3},
              "m = 60 kg, k = 14 kN/m": {"mass": 60.0, "stiffness": 14e3},
              "m = 100 kg, k = 8 kN/m": {"mass": 100.0, "stiffness": 8e3}}
    if quick:
        curves = dict(list(curves.items())[:1])
    curves = _with_narrow(curves)
    p = {"base": SWEEP_BASE, "leg_lengths": l0s, "curves": curves, "models": MODELS}
    return {"leg_length": _cached("leg_length_sweep", p, lambda: one_parameter_sweep(
        SWEEP_BASE, "leg_length", l0s, curves), recompute, quick)}


RANDOM_MARGIN = (1.1, 1.3)
"""Hip width of the random models: 1.1–1.3 x this implementation's fixed-hip threshold."""


def random_study(n_models=50, seed=1, recompute=False, quick=False):
    """Chapters 7–8: the Table I cohort (``n_models`` random models)."""
    p = {"n": n_models, "seed": seed, "margin": RANDOM_MARGIN, "ranges": TABLE_I,
         "models": MODELS, "base": BENCHMARK}
    return _cached(f"random_models_seed{seed}", p, lambda: random_models(
        n_models, seed, margin=RANDOM_MARGIN), recompute, quick)


def same_omega_study(recompute=False, quick=False):
    """Chapter 7: equal omega_n from different (m, k) (Fig. 8b)."""
    masses = [50.0, 100.0] if quick else [50.0, 60.0, 70.0, 80.0, 90.0, 100.0]
    wns = [12.0] if quick else [10.0, 12.0, 14.0]
    p = {"base": SWEEP_BASE, "masses": masses, "omega_ns": wns, "models": MODELS,
         "resolution": 1e-3}
    return _cached("same_natural_frequency", p, lambda: same_natural_frequency(
        SWEEP_BASE, wns, masses), recompute, quick)


def convention_study(recompute=False, quick=False):
    """Chapter 11: the conventions the paper leaves open."""
    variants = ({"baseline": {}, "sinusoid profile": VARIANTS["sinusoid profile"]} if quick
                else VARIANTS)  # quick: the two simple models only
    wns = (14.0,) if quick else (11.0, 16.0)
    widths = {"fixed_hip": SWEEP_BASE.hip_width, "fixed_ankle": NARROW_WIDTH}
    p = {"base": SWEEP_BASE, "variants": variants, "omega_ns": list(wns), "models": MODELS,
         "widths": widths}
    return _cached("conventions", p, lambda: convention_sensitivity(
        SWEEP_BASE, variants, wns, widths=widths), recompute, quick)


def branch_study(recompute=False, quick=False):
    """Chapter 2: the continuation branches at the benchmark."""
    p = {"params": BENCHMARK, "models": MODELS}
    return _cached("branches", p, lambda: branches(BENCHMARK), recompute, quick)


def min_width_on_grid(df: pd.DataFrame, model: str, omega_n: float) -> float:
    """Narrowest width of a hip-width sweep with a stable cycle (nan if none)."""
    g = df[(df.model == model) & np.isclose(df.omega_n_target, omega_n)]
    g = g[np.isfinite(g.omega_min)]
    return float(g.hip_width.min()) if len(g) else math.nan
