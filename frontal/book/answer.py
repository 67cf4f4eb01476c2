"""The book's answer in numbers: the facts that the first page states in words.

:func:`facts` reads them from the cached studies of chapters 7, 8 and 16 (it
computes nothing new): the refitted scaling of the minimum stride frequency,
how far the paper's eq. 5 is off on fresh models, and the ratio of the bounce
resonance to the natural frequency. :data:`STATEMENTS` says, per fact, the
direction or comparison that the first page's prose asserts, and
:func:`statements_hold` checks them against the numbers, so that a change of
the results that turns a sentence false is caught by the tests.
"""
from __future__ import annotations

import numpy as np

from . import studies as S
from . import studies_linear as SL
from .regression import fit
from .studies_predict import with_bounce

COHORT = {"n_models": 50, "seed": 1}
"""Chapter 7's random cohort (the paper's Table I), from which the scaling is fitted."""
VALIDATION = {"n_models": 10, "seed": 2}
"""Chapter 8's fresh models, on which eq. 5 is checked."""
QUICK_SIZES = {"n_models": 6, "n_validation": 3}
"""The cohort sizes of a quick run (chapters 7, 8 and 16 with ``quick=True``)."""
PAPER_TOLERANCE = 1.0
"""The paper's accuracy of eq. 5 on fresh models: within about 1 rad/s (rad/s)."""


def facts(quick: bool = False) -> dict:
    """The answer's numbers, read from the caches.

    Returns a dict with

    - ``a_fixed_hip``, ``c_fixed_hip`` (and ``_fixed_ankle``): the refitted
      :math:`\\omega_{s,\\min} \\approx a\\,\\omega_n + c\\,\\omega_p` of chapter 8
      (the dimensionless fit :math:`\\hat\\omega_s = a\\sqrt{\\hat k} + c` on the cohort;
      eq. 5 has a = c = 1);
    - ``maxdev_fixed_hip``, ``maxdev_fixed_ankle``: the largest
      :math:`|\\omega_n + \\omega_p - \\omega_{s,\\min}|` over the fresh models (rad/s);
    - ``paper_tolerance``: the paper's stated accuracy (rad/s);
    - ``bounce_ratio_lo``, ``bounce_ratio_hi``: the smallest and largest bounce
      resonance :math:`\\omega_b/\\omega_n` over the cohort (fixed hip; chapter 16);
    - ``bounce_edge_median_fixed_hip`` (and ``_fixed_ankle``): the median of
      :math:`\\omega_{s,\\min} - \\omega_b` over the cohort models whose edge is a flip (rad/s);
    - ``bmaxdev_fixed_hip``, ``bmaxdev_fixed_ankle``: the largest
      :math:`|\\omega_b - \\omega_{s,\\min}|` over the fresh models, with
      :math:`\\omega_b` from :func:`frontal.analysis.predict.bounce_resonance` (rad/s), and
      ``bmedrel_fixed_hip`` (and ``_fixed_ankle``) its median relative miss (-).
    """
    n, nv = ((QUICK_SIZES["n_models"], QUICK_SIZES["n_validation"]) if quick
             else (COHORT["n_models"], VALIDATION["n_models"]))
    rm = S.random_study(n_models=n, seed=COHORT["seed"], quick=quick).frame
    val = with_bounce(S.random_study(n_models=nv, seed=VALIDATION["seed"], quick=quick).frame)
    co = SL.cohort_study(n_models=n, seed=COHORT["seed"], quick=quick).frame
    out = {"paper_tolerance": PAPER_TOLERANCE}
    for m in ("fixed_hip", "fixed_ankle"):
        g = rm[rm.model == m]
        f = fit(np.sqrt(g.k_hat), g.omega_hat)
        out[f"a_{m}"], out[f"c_{m}"] = float(f.slope), float(f.intercept)
        v = val[val.model == m]
        out[f"maxdev_{m}"] = float((v.omega_pred - v.omega_min).abs().max())
        out[f"bmaxdev_{m}"] = float((v.omega_b - v.omega_min).abs().max())
        out[f"bmedrel_{m}"] = float(((v.omega_b - v.omega_min).abs() / v.omega_min).median())
        c = co[co.model == m].dropna(subset=["omega_bounce", "omega_nl_first_band"])
        out[f"bounce_edge_median_{m}"] = float((c.omega_nl_first_band - c.omega_bounce).median())
    b = co[co.model == "fixed_hip"].dropna(subset=["omega_bounce"])
    ratio = b.omega_bounce / b.omega_n
    out["bounce_ratio_lo"], out["bounce_ratio_hi"] = float(ratio.min()), float(ratio.max())
    return out


STATEMENTS = {
    "eq5_fails": ("eq. 5 misses the computed value by more than the paper's 1 rad/s on "
                  "fresh robots, for both simple models",
                  lambda f: min(f["maxdev_fixed_hip"], f["maxdev_fixed_ankle"]) > f["paper_tolerance"]),
    "ankle_worse": ("eq. 5 is further off for the fixed ankle than for the fixed hip",
                    lambda f: f["maxdev_fixed_ankle"] > f["maxdev_fixed_hip"]),
    "scaling": ("the minimum stride frequency grows faster than the natural frequency "
                "(a > 1) and much less than one-for-one with the pendulum frequency (c < 1), "
                "fixed hip",
                lambda f: f["a_fixed_hip"] > 1 and f["c_fixed_hip"] < 1),
    "bounce_above_natural": ("the bounce resonance lies above the natural frequency "
                             "(ratio above 1 for every cohort model)",
                             lambda f: f["bounce_ratio_lo"] > 1 and f["bounce_ratio_hi"] >= f["bounce_ratio_lo"]),
    "bounce_beats_eq5": ("the derived predictor omega_b misses the fresh robots by less than "
                         "eq. 5 does, for both simple models",
                         lambda f: f["bmaxdev_fixed_hip"] < f["maxdev_fixed_hip"]
                         and f["bmaxdev_fixed_ankle"] < f["maxdev_fixed_ankle"]),
    "ankle_below_bounce": ("the fixed-ankle edge lies below omega_b (median over the cohort's "
                           "flip edges)",
                           lambda f: f["bounce_edge_median_fixed_ankle"] < 0),
    "edge_at_bounce": ("the fixed-hip edge sits at the bounce resonance: over the cohort the "
                       "median of omega_s,min - omega_b is smaller than the paper's 1 rad/s",
                       lambda f: abs(f["bounce_edge_median_fixed_hip"]) < f["paper_tolerance"]),
}
"""``{name: (what the first page says, check on the dict of :func:`facts`)}``."""


def statements_hold(f: dict) -> dict:
    """``{name: bool}``: whether each of :data:`STATEMENTS` holds for the facts ``f``."""
    return {k: bool(check(f)) for k, (_text, check) in STATEMENTS.items()}
