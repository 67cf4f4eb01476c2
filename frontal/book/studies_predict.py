"""Chapter 8: the bounce's resonance edge omega_b as a predictor of omega_s,min.

Two computations, each cached under ``data/`` through
:func:`frontal.book.studies._cached`:

* ``bounce_chart``: omega_b / omega_n of the upright bounce over its
  dimensionless groups (:func:`frontal.analysis.predict.bounce_groups`):
  the retraction depth against the static sag D = Delta k / (m g), the
  damping ratio zeta and the swing fraction s; every point is computed for
  three robots with the same groups but different leg length, stiffness and
  hip width, so the table also shows how far l0 and rho drop out;
* ``bounce_width``: the computed omega_s,min of both simple models against
  omega_b as the hip width moves from just above each model's threshold
  width to wide hips, on robots of the random cohort (chapter 7).

Frequencies in rad/s, lengths in m.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..analysis import predict
from ..dynamics.params import BENCHMARK, GRAVITY, ModelParams

MODELS = ("fixed_hip", "fixed_ankle")

CHART_ROBOTS = ({"leg_length": 0.9, "stiffness": 10_000.0, "hip_width": 0.45},
                {"leg_length": 0.7, "stiffness": 6_000.0, "hip_width": 0.2},
                {"leg_length": 1.2, "stiffness": 20_000.0, "hip_width": 0.8})
"""Three bodies that realise each point of the chart (the first is the benchmark's)."""


def robot_with_groups(D: float, damping_ratio=0.1, swing_fraction=0.4, leg_length=0.9,
                      stiffness=10_000.0, hip_width=0.45, base: ModelParams = BENCHMARK):
    """A robot whose retraction depth is ``D`` times its static sag.

    The retraction stays ``base.retraction`` x l0 (the paper's 0.2 l0); omega_n
    is chosen so that Delta k / (m g) = D, i.e. omega_n^2 = D g / Delta, and
    the mass follows from the stiffness.
    """
    p = base.replace(leg_length=leg_length, hip_width=hip_width, damping_ratio=damping_ratio,
                     swing_fraction=swing_fraction)
    wn = math.sqrt(D * GRAVITY / p.retraction_depth)
    return p.replace(stiffness=stiffness, mass=stiffness / wn ** 2)


def bounce_chart(Ds, dampings, swing_fractions, robots=CHART_ROBOTS) -> pd.DataFrame:
    """omega_b / omega_n on a (D, zeta, s) grid, each point for every body in ``robots``.

    Columns: the groups, ``ratio`` (the first robot's omega_b / omega_n),
    ``ratio_spread`` (largest minus smallest ratio over the robots: how far
    l0, k and rho drop out), ``multiplier`` (the double real bounce
    multiplier at omega_b), ``reason`` and the first robot's omega_n, omega_b.
    """
    rows = []
    for z in dampings:
        for s in swing_fractions:
            for D in Ds:
                res = [predict.bounce_resonance(robot_with_groups(float(D), z, s, **rb))
                       for rb in robots]
                ratios = [r.ratio for r in res]
                r0 = res[0]
                rows.append({"retraction_over_sag": float(D), "damping_ratio": float(z),
                             "swing_fraction": float(s), "ratio": r0.ratio,
                             "ratio_spread": float(np.ptp(ratios)) if r0.found else math.nan,
                             "multiplier": r0.multiplier, "reason": r0.reason,
                             "omega_n": r0.natural_frequency, "omega_b": r0.omega})
    return pd.DataFrame(rows)


def chart_fit(chart: pd.DataFrame, damping_ratio=0.1, swing_fraction=0.4, d_range=None) -> dict:
    """One-line fit omega_b / omega_n = a + b ln D on one curve of the chart.

    ``d_range`` (lo, hi) restricts D. Returns a, b, the largest and the rms
    relative error of the fit (-) and the D range used.
    """
    g = chart[np.isclose(chart.damping_ratio, damping_ratio)
              & np.isclose(chart.swing_fraction, swing_fraction) & np.isfinite(chart.ratio)]
    if d_range is not None:
        g = g[(g.retraction_over_sag >= d_range[0]) & (g.retraction_over_sag <= d_range[1])]
    x, y = np.log(g.retraction_over_sag.to_numpy()), g.ratio.to_numpy()
    if len(x) < 3:
        return {"a": math.nan, "b": math.nan, "max_error": math.nan, "rms_error": math.nan,
                "d_low": math.nan, "d_high": math.nan, "n": len(x)}
    b, a = np.polyfit(x, y, 1)
    rel = (a + b * x) / y - 1
    return {"a": float(a), "b": float(b), "max_error": float(np.max(np.abs(rel))),
            "rms_error": float(np.sqrt(np.mean(rel ** 2))), "d_low": float(np.exp(x.min())),
            "d_high": float(np.exp(x.max())), "n": int(len(x))}


WIDTH_FACTORS = (1.02, 1.05, 1.1, 1.2, 1.35, 1.6, 2.0)
"""Hip widths of the width study, as multiples of each model's threshold width."""


def bounce_width(robots, thresholds, factors=WIDTH_FACTORS, models=MODELS) -> pd.DataFrame:
    """omega_s,min against omega_b as the hip width grows from its threshold.

    ``thresholds`` are the robots' fixed-hip threshold widths (the cohort's,
    chapter 7). The fixed-ankle threshold, below the fixed-hip one, is
    computed by bisection between 0.01 m and it
    (:func:`frontal.analysis.search.min_hip_width`, 2 mm). Then omega_s,min
    at w = f w_thr for each f in ``factors``. omega_b does not depend on the
    hip width: one value per robot. Columns: ``index`` (the robot),
    ``model``, ``w_threshold``, ``width_factor`` (w / w_thr), ``hip_width``,
    ``omega_min`` (lowest band), ``omega_min_first_band``, ``crossing``,
    ``omega_b``, ``ratio`` (omega_s,min / omega_b), ``ratio_first_band`` and
    the robot's mass, stiffness, leg length, omega_n.
    """
    from .studies import map_thresholds, run_min_frequency

    robots = list(robots)
    bounce = [predict.bounce_resonance(p).omega for p in robots]
    frames = []
    for m in models:
        if m == "fixed_hip":
            thr = [float(w) for w in thresholds]
        else:
            thr = map_thresholds([(p, m, 0.01, float(w), 2e-3) for p, w in zip(robots, thresholds)])
        items, meta = [], []
        for i, (p, w) in enumerate(zip(robots, thr)):
            if not math.isfinite(w):
                continue
            for f in factors:
                items.append(p.replace(hip_width=f * w))
                meta.append({"index": i, "w_threshold": w, "width_factor": float(f),
                             "omega_b": bounce[i]})
        if not items:
            continue
        df = run_min_frequency(items, m)
        if "omega_min_first_band" not in df:
            df["omega_min_first_band"] = df.omega_min
        keep = df[["model", "mass", "stiffness", "leg_length", "hip_width", "omega_n",
                   "omega_min", "omega_min_first_band", "crossing"]].reset_index(drop=True)
        frames.append(pd.concat([pd.DataFrame(meta), keep], axis=1))
    out = pd.concat(frames, ignore_index=True)
    out["ratio"] = out.omega_min / out.omega_b
    out["ratio_first_band"] = out.omega_min_first_band / out.omega_b
    return out


def width_fit(width: pd.DataFrame, model: str, column="ratio_first_band") -> dict:
    """Least-squares fit omega_s,min / omega_b = a + b ln(w / w_thr - 1) on the width study.

    Returns a, b and the largest and rms relative error of the fit (-) over
    every robot and width of ``model``.
    """
    g = width[(width.model == model) & np.isfinite(width[column])]
    x, y = np.log(g.width_factor.to_numpy() - 1.0), g[column].to_numpy()
    b, a = np.polyfit(x, y, 1)
    rel = (a + b * x) / y - 1
    return {"a": float(a), "b": float(b), "max_error": float(np.max(np.abs(rel))),
            "rms_error": float(np.sqrt(np.mean(rel ** 2))), "n": int(len(x))}


# --------------------------------------------------------------------------
# cached studies (chapter 8)
# --------------------------------------------------------------------------
CHART_D = tuple(float(x) for x in np.round(np.geomspace(1.05, 10.0, 19), 4))
"""Retraction depth over static sag of the chart: the paper's ranges give D from
about 0.9 (l0 = 0.7 m, omega_n = 8 rad/s) to 9.8 (1.2 m, 20 rad/s); below D = 1 the
swing foot does not clear the ground at mid-swing, so no upright gait exists."""


def bounce_chart_study(recompute=False, quick=False):
    """omega_b / omega_n over (D, zeta, s), each point realised by three bodies."""
    from .studies import _cached

    Ds = CHART_D[::6] if quick else CHART_D
    zs = (0.1,) if quick else (0.05, 0.1, 0.2)
    ss = (0.4,) if quick else (0.3, 0.4, 0.5)
    p = {"D": list(Ds), "damping_ratio": list(zs), "swing_fraction": list(ss),
         "robots": list(CHART_ROBOTS), "base": BENCHMARK}
    return _cached("bounce_chart", p, lambda: bounce_chart(Ds, zs, ss), recompute, quick)


def bounce_width_study(n_models=50, seed=1, n_robots=8, recompute=False, quick=False):
    """omega_s,min / omega_b from each model's threshold width to wide hips, on the first
    ``n_robots`` robots of the random cohort (chapter 7's, read from its cache)."""
    from .studies import _cached, random_study

    n = min(n_robots, 3) if quick else n_robots
    factors = (1.05, 1.5) if quick else WIDTH_FACTORS
    nl = random_study(n_models=n_models, seed=seed, recompute=False, quick=quick).frame
    fields = list(ModelParams.__dataclass_fields__)
    recs = nl[nl.model == "fixed_hip"].sort_values("index").head(n).to_dict("records")
    robots = [ModelParams.from_dict({k: r[k] for k in fields}) for r in recs]
    thr = [float(r["w_threshold"]) for r in recs]
    p = {"robots": [r.to_dict() for r in robots], "thresholds": thr, "factors": list(factors),
         "models": MODELS}
    return _cached(f"bounce_width_seed{seed}", p, lambda: bounce_width(robots, thr, factors),
                   recompute, quick)


# --------------------------------------------------------------------------
# predictors against the computed omega_s,min (chapter 8)
# --------------------------------------------------------------------------
def with_bounce(frame: pd.DataFrame) -> pd.DataFrame:
    """``frame`` (a random-cohort table) with ``omega_b``, each robot's bounce resonance edge.

    The bounce does not depend on the model: one root find per robot (``index``).
    """
    fields = list(ModelParams.__dataclass_fields__)
    first = frame.drop_duplicates("index")
    wb = {rec["index"]: predict.bounce_resonance(
        ModelParams.from_dict({k: rec[k] for k in fields})).omega
        for rec in first.to_dict("records")}
    return frame.assign(omega_b=frame["index"].map(wb))


def predictor_accuracy(cohort: pd.DataFrame, fresh: pd.DataFrame, predictors: dict,
                       models=MODELS, alpha: float = 0.05) -> pd.DataFrame:
    """How well each predictor column foretells the computed omega_s,min.

    ``cohort`` and ``fresh`` have columns ``model``, ``omega_min`` (the computed
    value) and one column per key of ``predictors`` (column -> label). One row
    per model and predictor:

    * ``r2_cohort``, ``r2_fresh``: 1 - SS_res / SS_tot of the prediction as it
      stands (no refit), on each set;
    * ``median_miss_*``, ``largest_miss_*``: median of computed - predicted and
      the largest |computed - predicted| (rad/s); ``median_rel_miss_*`` the
      median of |computed - predicted| / computed (-);
    * ``pi_inside``, ``n_fresh``: how many fresh robots lie inside the
      ``1 - alpha`` prediction interval of the OLS line computed = alpha0 +
      beta predicted fitted on the cohort (:func:`frontal.book.regression.fit`);
      ``pi_halfwidth`` the median half width of that interval at the fresh
      robots (rad/s), ``slope`` and ``intercept`` the line's.
    """
    from .regression import fit

    def r2(y, x):
        ss = float(np.sum((y - y.mean()) ** 2))
        return 1.0 - float(np.sum((y - x) ** 2)) / ss if ss > 0 else math.nan

    rows = []
    for m in models:
        c, f = cohort[cohort.model == m], fresh[fresh.model == m]
        for col, label in predictors.items():
            cc = c[np.isfinite(c[col]) & np.isfinite(c.omega_min)]
            ff = f[np.isfinite(f[col]) & np.isfinite(f.omega_min)]
            row = {"model": m, "predictor": label, "column": col}
            for name, d in (("cohort", cc), ("fresh", ff)):
                y, x = d.omega_min.to_numpy(), d[col].to_numpy()
                miss = y - x
                row[f"r2_{name}"] = r2(y, x) if len(d) > 1 else math.nan
                row[f"median_miss_{name}"] = float(np.median(miss)) if len(d) else math.nan
                row[f"largest_miss_{name}"] = float(np.max(np.abs(miss))) if len(d) else math.nan
                row[f"median_rel_miss_{name}"] = (float(np.median(np.abs(miss) / y))
                                                  if len(d) else math.nan)
            if len(cc) >= 3 and len(ff):
                line = fit(cc[col], cc.omega_min, alpha=alpha)
                row["pi_inside"] = int(line.inside_band(ff[col], ff.omega_min).sum())
                band = line.predict(ff[col])
                row["pi_halfwidth"] = float(np.median(band.pi_high - band.pi_low) / 2)
                row["slope"], row["intercept"] = line.slope, line.intercept
            else:
                row.update(pi_inside=0, pi_halfwidth=math.nan, slope=math.nan, intercept=math.nan)
            row["n_cohort"], row["n_fresh"] = int(len(cc)), int(len(ff))
            rows.append(row)
    return pd.DataFrame(rows)
