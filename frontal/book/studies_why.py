"""Why the paper and this reproduction disagree (chapter "Why the paper and this
reproduction disagree").

Three kinds of evidence, each computed here and cached under ``data/``:

* **Mechanisms from the committed studies** (no new solves): what ends each
  stable band in the sweeps (:func:`edge_kind`), how eq. 5's error splits into
  its ω_n slope, ω_p and residual parts (:func:`eq5_decomposition`), and how
  the fixed-hip width sensitivities move with the distance from the threshold
  (:func:`width_pairs_by_threshold`).
* **Stance-PD torque balance and a gain sweep far past the paper's gains**
  (:func:`torque_balance`, :func:`far_gain_study`): what a joint PD of a given
  K_P can hold against gravity about the stance joint, and what ω_s,min does
  when K_P grows by up to three orders of magnitude.
* **An inverse reproduction** (:func:`inverse_study`): the paper's
  quantitative claims evaluated under conventions the paper leaves open,
  one at a time and in combination, scored by a least-squares residual
  (:data:`FEATURES`). It is a study: the package's baseline never changes.

:func:`why_rows` turns this evidence into one generated sentence per claim
whose verdict is "not" or "partly", stored with
:func:`frontal.book.claims.record_why` and shown as the ledger's ``why`` column.

All frequencies in rad/s, lengths in m, torques in N m, gains in N m/rad.
"""
from __future__ import annotations

import functools
import itertools
import json
import math

import numpy as np
import pandas as pd

from . import claims as C
from .tables import power_text
from ..dynamics.params import BENCHMARK, GRAVITY, ModelParams

CHAPTER = "15_disagreements"
"""The chapter that shows the evidence (the ``why`` links point into it)."""

SECTIONS = {
    "width": "why-width", "threshold": "why-threshold", "eq5": "why-eq5",
    "fixed_ankle_width": "why-fixed-ankle-width", "stiffness": "why-stiffness",
    "sweeps": "why-sweeps", "models": "why-models", "stance_pd": "why-stance-pd",
    "ankle_pd": "why-stance-pd", "hip_pd": "why-stance-pd", "gains": "why-stance-pd",
    "extended_pd": "why-extended-pd", "inverse": "why-inverse",
}
"""MyST labels of the chapter's sections (the anchors of the ``why`` links)."""


# ---------------------------------------------------------------------------
# what ends a band
# ---------------------------------------------------------------------------
_CROSSING_KIND = {"flip": "flip", "fold": "fold", "complex": "torus", "torus": "torus",
                  "none": "scan_limit", "lost": "lost"}


def edge_kind(df: pd.DataFrame) -> pd.Series:
    """What ends each row's stable band: flip, fold, torus, grazing, fall, scan_limit, ...

    Uses the named edge (``edge_kind``) when the table has one; older tables
    only have ``crossing``, where a branch that ended without a multiplier
    crossing is ``"lost"`` (its ``reason`` says why the search stopped).
    Rows without a stable cycle are ``"none found"``.
    """
    if "edge_kind" in df:
        k = df["edge_kind"].astype(str)
    elif "crossing" in df:
        k = df["crossing"].astype(str).map(lambda c: _CROSSING_KIND.get(c, c))
    else:
        return pd.Series("unknown", index=df.index)
    if "omega_min" in df:
        found = np.isfinite(pd.to_numeric(df["omega_min"], errors="coerce"))
        if "omega_min_bound" in df:  # censored rows (stable to the scan's end)
            found = found | np.isfinite(pd.to_numeric(df["omega_min_bound"], errors="coerce"))
        k = k.where(found, "none found")
    return k


def kinds_text(kinds) -> str:
    """``"flip ×11, grazing ×4"``: the edge kinds of some rows, most common first."""
    s = pd.Series(list(kinds)).value_counts()
    return ", ".join(f"{k} ×{n}" for k, n in s.items()) if len(s) else "none"


def _num(v) -> str:
    """A number for a sentence: 3 significant digits, never in exponent form."""
    if v is None or not np.isfinite(v):
        return "n/a"
    a = abs(v)
    return f"{v:.0f}" if a >= 100 else (f"{v:.1f}" if a >= 10 else f"{v:.2g}" if a >= 0.01 else f"{v:.1g}")


def _pct(v, d=2):
    return _num(v) + " %" if v is not None and np.isfinite(v) else "n/a"


def largest_step(g: pd.DataFrame, x: str) -> dict:
    """The largest relative jump of ω_s,min between neighbouring points of a curve, with
    the edge kinds on both sides (a jump is where a lower stable band appears or goes)."""
    g = g.dropna(subset=["omega_min"]).sort_values(x)
    if len(g) < 2:
        return {}
    y = g.omega_min.to_numpy()
    r = np.abs(np.diff(y)) / y[:-1]
    i = int(np.argmax(r))
    k = edge_kind(g).to_numpy()
    return {"x0": float(g[x].iloc[i]), "x1": float(g[x].iloc[i + 1]), "y0": float(y[i]),
            "y1": float(y[i + 1]), "k0": k[i], "k1": k[i + 1], "rel": float(100 * r[i])}


def _step_text(st: dict, x: str, unit: str) -> str:
    if not st:
        return ""
    return (f"ω_s,min jumps {st['y0']:.2f} → {st['y1']:.2f} rad/s between {x} = {st['x0']:g} and "
            f"{st['x1']:g} {unit} (edge {st['k0']} → {st['k1']})")


# ---------------------------------------------------------------------------
# stance PD against gravity (C16, C17)
# ---------------------------------------------------------------------------
def gravity_torque(params: ModelParams, model: str, tilt: float) -> float:
    """Gravity torque (N m) about the stance joint at ``tilt`` (rad), leg at l_eq.

    From the model's own potential energy (the generated Lagrangian terms):
    tau_g = -dV/dtheta by central difference. Positive tilts the body
    towards the swing side (+x) for the fixed hip; for the fixed ankle the
    pelvis tilt is positive anticlockwise, so its upright torque is negative
    (the body hangs towards the swing side, clockwise).
    """
    from ..dynamics.models import _eom

    energy = {"fixed_hip": _eom.fixed_hip_energy, "fixed_ankle": _eom.fixed_ankle_energy}
    if model not in energy:
        raise ValueError(f"model must be 'fixed_hip' or 'fixed_ankle', got {model!r}")
    p = params
    h = 1e-6
    V = [energy[model](p.equilibrium_length, tilt + s, 0.0, 0.0, p.mass, GRAVITY, p.rho,
                       p.torso_offset, p.inertia)[1] for s in (h, -h)]
    return -(V[0] - V[1]) / (2 * h)


def torque_balance(params: ModelParams, model: str, kp: float, tilt_tol=math.radians(5),
                   fall=math.radians(60)) -> dict:
    """The stance-joint PD of gain ``kp`` against gravity in the upright posture.

    Returns a dict with

    ``gravity_torque``
        |tau_g| at the upright posture (N m): m g rho for both models, since
        the body's mass sits rho to the side of the stance joint.
    ``toppling_stiffness``
        d|tau_g|/d(tilt) towards the swing side (N m/rad): m g (l_eq + d) about
        the fixed-hip ankle, m g d about the fixed-ankle hip.
    ``static_tilt``
        the tilt (rad) at which K_P balances gravity in a static single-leg
        stance, ``nan`` when there is none inside the fall limit.
    ``kp_hold``
        the K_P (N m/rad) that holds the static stance within ``tilt_tol``.
    ``kp_ratio``
        kp / toppling_stiffness.
    """
    from scipy.optimize import brentq

    if kp < 0 or not math.isfinite(kp):
        raise ValueError(f"kp must be >= 0 N m/rad, got {kp!r}")
    sign = 1.0 if model == "fixed_hip" else -1.0  # tilt direction of the swing side

    def tau(a):  # gravity torque towards the swing side at a swing-side tilt a >= 0
        return sign * gravity_torque(params, model, sign * a)

    t0 = tau(0.0)
    kg = (tau(1e-4) - tau(-1e-4)) / 2e-4
    f = lambda a: kp * a - tau(a)  # noqa: E731 - restoring minus toppling
    grid = np.linspace(1e-6, fall, 400)
    vals = np.array([f(a) for a in grid])
    hit = np.nonzero(vals > 0)[0]
    static = math.nan
    if len(hit):
        i = hit[0]
        static = grid[0] if i == 0 else brentq(f, grid[i - 1], grid[i])
    return {"model": model, "kp": kp, "inertia": _stance_inertia(params, model),
            "gravity_torque": t0, "toppling_stiffness": kg, "static_tilt": static,
            "kp_hold": tau(tilt_tol) / tilt_tol, "tilt_tol": tilt_tol,
            "kp_ratio": kp / kg if kg else math.nan}


def _stance_inertia(params, model):
    from ..dynamics.models.rigid import FIXED_ANKLE, FIXED_HIP, stance_inertia

    return stance_inertia(params, FIXED_HIP if model == "fixed_hip" else FIXED_ANKLE)


PAPER_KP = {"fixed_hip": 150.0, "fixed_ankle": 300.0}
"""The paper's stance gains (N m/rad): ankle PD on the fixed hip, hip PD on the fixed ankle."""

FAR_FACTORS = (0.25, 0.5, 1.0, 2.0, 4.0, 6.0, 8.0, 16.0, 64.0, 256.0, 1024.0)
"""Multiples of the paper's stance gains in the far gain sweep."""

FAR_OMEGA_FLOOR = 1.0
"""Bottom of the far gain sweep's scan (rad/s): 85 % below the benchmark's
fixed-ankle ω_s,min is about 2.2 rad/s, below the default scan floor."""


def _far_gain_point(item) -> dict:
    from ..analysis.search import min_stride_frequency
    from .studies_compare import gain_control

    model, factor, params = item
    r = min_stride_frequency(params, model, control=gain_control(model, factor),
                             omega_min=FAR_OMEGA_FLOOR)
    d = r.to_dict()
    row = {"model": model, "factor": factor, "omega_min": r.omega, "found": r.found,
           "crossing": r.crossing, "reason": r.reason}
    for k in ("edge_kind", "edge_event", "n_bands"):
        if k in d:
            row[k] = d[k]
    return row


def far_gain_study(recompute=False, quick=False, params=BENCHMARK, executor=None):
    """ω_s,min at the benchmark set for stance gains up to 1024 x the paper's (C16, C17, C19).

    Fixed hip (ankle PD, paper 150 N m/rad) and fixed ankle (hip PD, 300),
    each with K_D from damping ratio 0.1; extended at a few factors (stance
    ankle 150 and hip 300 scaled, swing hip 500). The scan goes down to
    :data:`FAR_OMEGA_FLOOR`. The passive value is the row with factor 0.
    """
    from .studies import _cached
    from ..analysis.sweeps import map_points

    factors = (1.0, 16.0) if quick else FAR_FACTORS
    ext = () if quick else (1.0, 4.0, 16.0)
    items = ([(m, 0.0, params) for m in ("fixed_hip", "fixed_ankle")]
             + [(m, f, params) for m in ("fixed_hip", "fixed_ankle") for f in factors]
             + [("extended", f, params) for f in ext])

    def compute():
        out = map_points(_far_gain_point, items, executor=executor, progress=False,
                         key=lambda it: it[:2])
        return out.drop(columns=[c for c in ("ok", "time_s", "error") if c in out])

    p = {"params": params, "factors": list(factors), "extended": list(ext),
         "floor": FAR_OMEGA_FLOOR}
    return _cached("why_gains", p, compute, recompute, quick)


def merged_gains(near: pd.DataFrame, far: pd.DataFrame) -> pd.DataFrame:
    """The gain sweep of the active-control chapter (``near``, from
    :func:`frontal.book.studies_compare.gain_study`) with the far sweep's (``far``, from
    :func:`far_gain_study`) other gains added: a (model, factor) both computed takes the
    active-control chapter's row, so the two chapters show one value for it."""
    cols = [c for c in far.columns if c in near.columns]
    both = pd.concat([near[cols], far[cols]], ignore_index=True)
    both = both.drop_duplicates(["model", "factor"], keep="first")
    order = {m: i for i, m in enumerate(("fixed_hip", "fixed_ankle", "extended"))}
    return (both.assign(_m=both.model.map(order)).sort_values(["_m", "factor"], kind="stable")
            .drop(columns="_m").reset_index(drop=True))


def gain_for_change(gains: pd.DataFrame, model: str, change_pct: float) -> float:
    """Smallest K_P multiple at which ω_s,min has changed by ``change_pct`` (%, signed), by
    log-linear interpolation between sweep points (linear in K_P from the passive model to the
    first gain); ``nan`` when never reached."""
    g = gains[(gains.model == model)].sort_values("factor")
    base = g[g.factor == 0].omega_min
    g = g[(g.factor > 0) & np.isfinite(g.omega_min)]
    if not len(base) or not len(g):
        return math.nan
    ch = 100 * (g.omega_min.to_numpy() / float(base.iloc[0]) - 1)
    f = g.factor.to_numpy()
    s = np.sign(change_pct)
    for i in range(len(ch)):
        if s * ch[i] >= s * change_pct:
            if i == 0:  # between the passive model (0) and the first gain: linear in K_P
                return float(f[0] * change_pct / ch[0])
            a = (change_pct - ch[i - 1]) / (ch[i] - ch[i - 1])
            return float(np.exp(np.log(f[i - 1]) + a * (np.log(f[i]) - np.log(f[i - 1]))))
    return math.nan


def largest_drop(gains: pd.DataFrame, model: str) -> dict:
    """The largest fall of ω_s,min between neighbouring gains of the far gain sweep."""
    g = gains[(gains.model == model) & (gains.factor > 0)].dropna(subset=["omega_min"])
    g = g.sort_values("factor")
    if len(g) < 2:
        return {"factor_low": math.nan, "factor_high": math.nan, "drop": math.nan}
    d = -np.diff(g.omega_min.to_numpy())
    i = int(np.argmax(d))
    return {"factor_low": float(g.factor.iloc[i]), "factor_high": float(g.factor.iloc[i + 1]),
            "omega_before": float(g.omega_min.iloc[i]), "omega_after": float(g.omega_min.iloc[i + 1]),
            "drop": float(d[i])}


# ---------------------------------------------------------------------------
# eq. 5's error (C12, C13)
# ---------------------------------------------------------------------------
def eq5_decomposition(cohort: pd.DataFrame, fresh: pd.DataFrame, model="fixed_hip") -> dict:
    """Where eq. 5's error comes from, and a refit tested on a fresh cohort.

    The dimensionless fit omega_hat = s sqrt(k_hat) + i (paper eq. 4) is the
    same as omega_s,min = s omega_n + i omega_p (since sqrt(k_hat) =
    omega_n/omega_p), so eq. 5 (s = i = 1) errs on each fresh model by

        omega_n + omega_p - omega_s,min = (1 - s) omega_n + (1 - i) omega_p - e,

    with e the refit's own residual. Returns the coefficients, the mean and
    largest of each part on ``fresh``, and the refit of omega_s,min on omega_n
    (chapter 7's line) with its 95 % prediction interval applied to ``fresh``.
    """
    from .regression import fit

    g = cohort[(cohort.model == model)].dropna(subset=["omega_min"])
    v = fresh[(fresh.model == model)].dropna(subset=["omega_min"])
    f = fit(np.sqrt(g.k_hat), g.omega_hat)
    s, i = f.slope, f.intercept
    slope_part = (1 - s) * v.omega_n
    wp_part = (1 - i) * v.omega_p
    err = v.omega_pred - v.omega_min
    resid = slope_part + wp_part - err
    line = fit(g.omega_n, g.omega_min)
    pr = line.predict(v.omega_n.to_numpy())
    inside = ((v.omega_min.to_numpy() >= pr.pi_low.to_numpy())
              & (v.omega_min.to_numpy() <= pr.pi_high.to_numpy()))
    per = pd.DataFrame({"index": v["index"].to_numpy() if "index" in v else range(len(v)),
                        "omega_n": v.omega_n.to_numpy(), "omega_p": v.omega_p.to_numpy(),
                        "omega_min": v.omega_min.to_numpy(),
                        "eq5_error": err.to_numpy(), "slope_part": slope_part.to_numpy(),
                        "omega_p_part": wp_part.to_numpy(), "residual_part": -resid.to_numpy(),
                        "refit": pr["mean"].to_numpy(), "pi_low": pr.pi_low.to_numpy(),
                        "pi_high": pr.pi_high.to_numpy(), "inside_pi": inside})
    # three separate terms: omega_s,min = a omega_n + b omega_p + c
    import statsmodels.api as sm

    X = np.column_stack([g.omega_n, g.omega_p, np.ones(len(g))])
    three = sm.OLS(g.omega_min.to_numpy(), X).fit()
    a3, b3, c3 = (float(x) for x in three.params)
    se3 = [float(x) for x in three.bse]
    return {"model": model, "s": s, "i": i, "n_cohort": len(g), "n_fresh": len(v),
            "a3": a3, "b3": b3, "c3": c3, "a3_se": se3[0], "b3_se": se3[1], "c3_se": se3[2],
            "omega_p_span": (float(g.omega_p.min()), float(g.omega_p.max())),
            "slope_part_mean": float(slope_part.mean()), "omega_p_part_mean": float(wp_part.mean()),
            "residual_part_mean": float(-resid.mean()), "eq5_error_mean": float(err.mean()),
            "eq5_error_max": float(err.abs().max()) if len(err) else math.nan,
            "slope_part_range": (float(slope_part.min()), float(slope_part.max())),
            "omega_p_part_range": (float(wp_part.min()), float(wp_part.max())),
            "line_slope": line.slope, "line_intercept": line.intercept,
            "pi_halfwidth": float(np.median((pr.pi_high - pr.pi_low) / 2)),
            "refit_error_max": float(np.max(np.abs(pr["mean"].to_numpy()
                                                   - v.omega_min.to_numpy()))),
            "inside_pi": int(inside.sum()), "per_model": per}


# ---------------------------------------------------------------------------
# hip-width sensitivity and the threshold (C4, C5)
# ---------------------------------------------------------------------------
def width_pairs_by_threshold(sweep: pd.DataFrame, thresholds: dict, model="fixed_hip",
                             step=0.02) -> pd.DataFrame:
    """Rise of ω_s,min when w drops by ``step``, against the distance from the threshold.

    One row per neighbouring pair (w, w - step) of a hip-width sweep, with
    ``ratio`` = (w - step) / w_thr (this implementation's threshold at that
    ω_n) and, for comparison, the same pair's ratio to eq. 3's threshold.
    """
    from ..analysis import predict

    rows = []
    for wn, g in sweep[sweep.model == model].groupby("omega_n_target"):
        s = g.set_index(g.hip_width.round(6))["omega_min"]
        thr = thresholds.get(float(wn), math.nan)
        p = ModelParams.from_dict({k: g.iloc[0][k] for k in ModelParams.__dataclass_fields__})
        eq3 = predict.min_hip_width(p)
        for w in s.index:
            w2 = round(w - step, 6)
            if w2 in s.index and np.isfinite(s[w]) and np.isfinite(s[w2]):
                rows.append({"omega_n": float(wn), "w_from": w, "w_to": w2,
                             "rise_pct": 100 * (s[w2] / s[w] - 1), "w_threshold": thr,
                             "ratio": w2 / thr, "w_eq3": eq3, "ratio_eq3": w2 / eq3})
    return pd.DataFrame(rows)


def rise_at_ratio(pairs: pd.DataFrame, omega_n: float, ratio: float) -> float:
    """Our rise (%) at a pair whose narrower width is ``ratio`` x the threshold.

    From a power-law fit rise = A (ratio - 1)^alpha of the sweep's pairs at
    ``omega_n`` (the rise grows without bound as the pair nears the
    threshold); ``nan`` with fewer than 3 pairs or ``ratio`` <= 1.
    """
    a = power_law(pairs, omega_n)
    if a is None or ratio <= 1:
        return math.nan
    return float(a[0] * (ratio - 1) ** a[1])


def power_law(pairs: pd.DataFrame, omega_n: float):
    """(A, alpha) of rise = A (ratio - 1)^alpha over the pairs at ``omega_n``, or None."""
    g = pairs[np.isclose(pairs.omega_n, omega_n) & (pairs.rise_pct > 0) & (pairs.ratio > 1)]
    if len(g) < 3:
        return None
    b, a = np.polyfit(np.log(g.ratio - 1), np.log(g.rise_pct), 1)
    return float(np.exp(a)), float(b)


# ---------------------------------------------------------------------------
# the inverse reproduction
# ---------------------------------------------------------------------------
CONVENTION_LEVELS = {
    "swing_fraction": (0.3, 0.5),
    "profile": ("sinusoid",),
    "retraction": (0.1, 0.3),
    "damping_ratio": (0.05, 0.2),
    "torso_offset": (0.1, 0.3),
}
"""The levels searched for each open convention (baseline: swing fraction 0.4,
quintic profile, retraction 0.2 l0, damping ratio 0.1, torso offset 0.2 m).
Bounds: swing fraction 0.3–0.5 of the stride; retraction 0.1–0.3 l0 and damping
ratio 0.05–0.2 (the paper states 0.2 l0 and 0.1; searched to see what they
would do); torso offset 0.1–0.3 m (the paper states 0.2 m; d = 0 makes the
massless fixed-ankle model singular)."""

PAPER_STATED = ("retraction", "damping_ratio", "torso_offset")
"""Conventions whose values the paper states (0.2 l0, 0.1, 0.2 m); the others are open."""


def stated_changes(set_name: str) -> list:
    """The conventions the paper states that a searched set changes (from its name)."""
    return [k for k in PAPER_STATED if f"{k} =" in set_name]


BASELINE_CONVENTIONS = {"swing_fraction": 0.4, "profile": "quintic", "retraction": 0.2,
                        "damping_ratio": 0.1, "torso_offset": 0.2}

SWING_PD_DS = {"swing_pd_double_support": True}
"""Extended model: the swing-hip PD kept on through double support (baseline: off)."""

EXTENDED_OPTIONS = {"0.3": "l_m = 0.3 m", "0.15": "l_m = 0.15 m", "0.45": "l_m = 0.45 m",
                    "ds": "swing PD on in double support"}
"""The extended model's searched options (task key -> label); the first is the baseline."""
BASE_EXT = EXTENDED_OPTIONS["0.3"]

RULES = ("lowest", "first")
"""ω_s,min definitions: lower edge of the lowest stable band (baseline) or of
the first band met from above (the first-band rule). Every search reports both, so
the rule is applied to every claim number of every set at no extra cost."""

MISSING_RESIDUAL = 3.0
"""Normalised residual given to a claim number that cannot be computed under a
convention (no stable cycle where the claim needs one), and the cap on every
residual: a number more than 3 tolerances off counts as much as a missing one,
so that no single far-off number dominates the least-squares fit."""

FEATURES = [
    # id, claim, paper's value, scale kind, scale, description
    ("C3_fixed_hip", "C3", 35.0, "lin", 5.0, "rise of ω_s,min (%) when k doubles 7 → 14 kN/m, fixed hip, w = 0.54 m"),
    ("C3_fixed_ankle", "C3", 35.0, "lin", 5.0, "same, fixed ankle, w = 0.36 m"),
    ("C4_narrow", "C4", 3.0, "log", 1.5, "rise (%) for w 0.36 → 0.34 m, fixed hip, ω_n = 11 rad/s"),
    ("C4_wide", "C4", 0.1, "log", 1.5, "rise (%) for w 0.54 → 0.52 m, ω_n = 11 rad/s"),
    ("C5_narrow", "C5", 1.0, "log", 1.5, "rise (%) for w 0.36 → 0.34 m, ω_n = 14 rad/s"),
    ("C5_wide", "C5", 0.04, "log", 1.5, "rise (%) for w 0.54 → 0.52 m, ω_n = 14 rad/s"),
    ("C8_11", "C8", 0.0, "lin", 0.1, "fixed-hip threshold / eq. 3 − 1 at ω_n = 11 rad/s"),
    ("C8_14", "C8", 0.0, "lin", 0.1, "fixed-hip threshold / eq. 3 − 1 at ω_n = 14 rad/s"),
    ("C13_0", "C13", 0.0, "lin", 1.0, "eq. 5 − computed (rad/s), fresh model 1, fixed hip"),
    ("C13_1", "C13", 0.0, "lin", 1.0, "eq. 5 − computed (rad/s), fresh model 2"),
    ("C13_2", "C13", 0.0, "lin", 1.0, "eq. 5 − computed (rad/s), fresh model 3"),
    ("C14", "C14", 0.0, "lin", 0.01, "fixed ankle / fixed hip − 1, benchmark set"),
    ("C15", "C15", 0.0, "lin", 0.05, "extended / fixed hip − 1, benchmark set"),
    ("C16", "C16", 0.0, "lin", 1.0, "change of ω_s,min (%) with the ankle PD, fixed hip, benchmark"),
    ("C17", "C17", -85.0, "lin", 10.0, "change of ω_s,min (%) with the hip PD, fixed ankle, benchmark"),
]
"""The claims' numbers the inverse reproduction fits. Each residual is
normalised so that |r| <= 1 is the ledger's "reproduced": for percentages given
as a single figure, r = ln(ours/paper)/ln(1.5) (within a factor 1.5); for
ranges and zeros, r = (ours - paper)/scale."""

_FEATURE = {f[0]: f for f in FEATURES}
C13_FRESH = 3
"""How many models of the fresh cohort (seed 2) the C13 numbers use."""


def residual(feature: str, value: float) -> float:
    """Normalised residual of one claim number (see :data:`FEATURES`)."""
    _, _, paper, kind, scale, _ = _FEATURE[feature]
    if value is None or not np.isfinite(value):
        return MISSING_RESIDUAL
    if kind == "log":
        v = max(value, paper * 1e-3)
        r = math.log(v / paper) / math.log(scale)
    else:
        r = (value - paper) / scale
    return float(np.clip(r, -MISSING_RESIDUAL, MISSING_RESIDUAL))


FRESH_COHORT = {"full": 10, "quick": 3}
"""Size of the fresh cohort (seed 2) in full and quick runs, as chapter 8 draws it."""


def _fresh_models(n=C13_FRESH, quick=False):
    """The first ``n`` fixed-hip models of the fresh cohort (seed 2), as drawn in chapter 8."""
    from .studies import random_study

    size = FRESH_COHORT["quick" if quick else "full"]
    df = random_study(n_models=size, seed=2, recompute=False, quick=quick).frame
    g = df[df.model == "fixed_hip"].sort_values("index").head(n)
    return [ModelParams.from_dict({k: r[k] for k in ModelParams.__dataclass_fields__})
            for r in g.to_dict("records")]


def _tasks(conv: dict, fresh, with_extended=True, threshold_resolution=5e-3,
           omega_ns=(11.0, 14.0)):
    """The solves one convention set needs: (name, kind, model, params, extra)."""
    base = BENCHMARK.replace(**conv)
    t = []
    for wn in omega_ns:
        b = base.with_natural_frequency(wn, keep="stiffness")
        for w in (0.34, 0.36, 0.52, 0.54):
            t.append((f"width_{wn:g}_{w:g}", "search", "fixed_hip", b.replace(hip_width=w),
                      {"resolution": 1e-4}))
        t.append((f"threshold_{wn:g}", "threshold", "fixed_hip", b,
                  {"lo": 0.1, "hi": 0.9, "resolution": threshold_resolution}))
    s = base.replace(hip_width=0.54, mass=80.0)
    for k in (7e3, 14e3):
        t.append((f"k_fixed_hip_{k:g}", "search", "fixed_hip", s.replace(stiffness=k), {}))
        t.append((f"k_fixed_ankle_{k:g}", "search", "fixed_ankle",
                  s.replace(stiffness=k, hip_width=0.36), {}))
    for j, p in enumerate(fresh):
        t.append((f"fresh_{j}", "search", "fixed_hip", p.replace(**conv), {}))
    t.append(("bench_fixed_hip", "search", "fixed_hip", base, {}))
    t.append(("bench_fixed_ankle", "search", "fixed_ankle", base, {}))
    t.append(("active_fixed_hip", "search", "fixed_hip", base, {"control": {"kp": 150.0}}))
    t.append(("active_fixed_ankle", "search", "fixed_ankle", base, {"control": {"kp": 300.0}}))
    if with_extended:
        t.append(("extended_0.3", "bands", "extended", base.replace(leg_mass_offset=0.3), {}))
    return t


def _solve_task(item) -> dict:
    """One solve of the inverse reproduction (a map_points task)."""
    from ..analysis.search import min_hip_width, min_stride_frequency

    set_name, name, kind, model, params, extra = item
    row = {"set": set_name, "task": name, "kind": kind, "model": model}
    if kind == "threshold":
        row["value"] = min_hip_width(params, model, **extra)
        return row
    if kind == "bands":  # both omega_s,min rules from one search
        r = min_stride_frequency(params, model, **extra)
        d = r.to_dict()
        row["value"] = d.get("omega_min_lowest_band", r.omega)
        row["first"] = d.get("omega_min_first_band", r.omega)
        row["n_bands"] = d.get("n_bands", 1 if r.found else 0)
        row["edge"] = d.get("edge_kind", r.crossing)
        return row
    r = min_stride_frequency(params, model, **extra)
    d = r.to_dict()
    row["value"] = r.omega
    row["first"] = d.get("omega_min_first_band", r.omega)  # the other omega_s,min rule
    row["edge"] = d.get("edge_kind", r.crossing)
    return row


def claim_numbers(res: dict, fresh_pred, rule="lowest", ext="0.3") -> dict:
    """The claims' numbers (:data:`FEATURES`) from one convention set's solves."""
    def v(name):  # omega_s,min under the chosen rule (thresholds do not depend on it)
        if rule == "first" and name + ":first" in res:
            return res[name + ":first"]
        return res.get(name, math.nan)

    def rise(a, b):
        return 100 * (b / a - 1) if np.isfinite(a) and np.isfinite(b) else math.nan

    from ..analysis import predict

    out = {"C3_fixed_hip": rise(v("k_fixed_hip_7000"), v("k_fixed_hip_14000")),
           "C3_fixed_ankle": rise(v("k_fixed_ankle_7000"), v("k_fixed_ankle_14000")),
           "C4_narrow": rise(v("width_11_0.36"), v("width_11_0.34")),
           "C4_wide": rise(v("width_11_0.54"), v("width_11_0.52")),
           "C5_narrow": rise(v("width_14_0.36"), v("width_14_0.34")),
           "C5_wide": rise(v("width_14_0.54"), v("width_14_0.52"))}
    for wn in (11.0, 14.0):
        p = BENCHMARK.with_natural_frequency(wn, keep="stiffness")
        out[f"C8_{wn:g}"] = v(f"threshold_{wn:g}") / predict.min_hip_width(p) - 1
    for j, pred in enumerate(fresh_pred):
        out[f"C13_{j}"] = pred - v(f"fresh_{j}")
    fh, fa = v("bench_fixed_hip"), v("bench_fixed_ankle")
    out["C14"] = fa / fh - 1
    e = res.get(f"extended_{ext}" + ("" if rule == "lowest" else ":first"), math.nan)
    out["C15"] = e / fh - 1
    out["C16"] = rise(fh, v("active_fixed_hip"))
    out["C17"] = rise(fa, v("active_fixed_ankle"))
    return out


def _sets_stage1(quick):
    sets = {"baseline": {}}
    if quick:
        sets["profile = sinusoid"] = {"profile": "sinusoid"}
        return sets
    for k, levels in CONVENTION_LEVELS.items():
        for v in levels:
            sets[f"{k} = {v:g}" if not isinstance(v, str) else f"{k} = {v}"] = {k: v}
    return sets


def _set_name(conv: dict) -> str:
    if not conv:
        return "baseline"
    return ", ".join(f"{k} = {v:g}" if not isinstance(v, str) else f"{k} = {v}"
                     for k, v in sorted(conv.items()))


def _evaluate(sets: dict, fresh, executor, with_extended, threshold_resolution,
              omega_ns=(11.0, 14.0)):
    items = []
    for name, conv in sets.items():
        for t in _tasks(conv, fresh, with_extended, threshold_resolution, omega_ns):
            items.append((name,) + t)
    res = {}
    _collect(res, items, executor)
    return res


def _collect(res: dict, items, executor):
    """Run the solves on map_points and store value (and first band) by set and task.

    A solve that raised is stored as nan (its claim numbers then get the
    missing residual), keyed by its item, since an error row has no task name.
    """
    from ..analysis.sweeps import map_points

    out = map_points(_solve_task, items, executor=executor, progress=False,
                     key=lambda it: (it[0], it[1]))
    for it, r in zip(items, out.to_dict("records")):
        d = res.setdefault(it[0], {})
        v = r.get("value", math.nan)
        d[it[1]] = v if v is not None else math.nan
        if it[2] in ("bands", "search"):
            f = r.get("first", math.nan)
            d[it[1] + ":first"] = f if f is not None else math.nan


def _long_rows(sets, res, fresh_pred, stage, exts=("0.3",)):
    rows = []
    for name, conv in sets.items():
        for rule in RULES:
            for ext in exts:
                if ext != "0.3" and f"extended_{ext}" not in res[name]:
                    continue
                nums = claim_numbers(res[name], fresh_pred, rule, ext)
                for fid, val in nums.items():
                    f = _FEATURE[fid]
                    rows.append({"set": name, "stage": stage, "conventions": json.dumps(conv),
                                 "rule": rule, "extended": EXTENDED_OPTIONS[ext], "feature": fid,
                                 "claim": f[1], "paper": f[2], "value": val,
                                 "residual": residual(fid, val)})
    return rows


def inverse_study(recompute=False, quick=False, executor=None, top=3):
    """The inverse reproduction: the claims' numbers under the open conventions.

    Stage 1: the baseline and each convention of :data:`CONVENTION_LEVELS`
    changed on its own. Stage 2: every combination of the best level of the
    ``top`` conventions that lowered the total squared residual in stage 1.
    Stage 3: the extended model's options (:data:`EXTENDED_OPTIONS`: leg-mass
    offset, swing-hip PD kept on in double support) at the baseline and at the
    best set. The ω_s,min rule (:data:`RULES`) is applied to every search
    of every set. All solves run on :func:`frontal.analysis.sweeps.map_points`.

    Returns the cache entry of a long table: one row per (set, rule, extended
    option, feature) with the claim number and its normalised residual.
    """
    from ..analysis import predict
    from .studies import _cached

    thr_res = 2e-2 if quick else 5e-3
    p = {"levels": {k: list(v) for k, v in CONVENTION_LEVELS.items()}, "quick": bool(quick),
         "features": [f[:5] for f in FEATURES], "extended": list(EXTENDED_OPTIONS),
         "top": top, "threshold_resolution": thr_res, "fresh": C13_FRESH,
         "omega_ns": [11.0] if quick else [11.0, 14.0], "cap": MISSING_RESIDUAL,
         "rules": "all searches"}

    def compute():
        fresh = _fresh_models(C13_FRESH if not quick else 1, quick=quick)
        fresh_pred = [predict.min_stride_frequency(q) for q in fresh]
        s1 = _sets_stage1(quick)
        res = _evaluate(s1, fresh, executor, not quick, thr_res,
                        (11.0,) if quick else (11.0, 14.0))
        rows = _long_rows(s1, res, fresh_pred, 1)
        if not quick:
            df = pd.DataFrame(rows)
            ssr = (df[df.rule == "lowest"].assign(r2=lambda d: d.residual ** 2)
                   .groupby("set").r2.sum())
            base = ssr["baseline"]
            best = {}
            for k in CONVENTION_LEVELS:
                cand = {n: ssr[n] for n in ssr.index if n.startswith(k + " =")}
                n = min(cand, key=cand.get)
                if cand[n] < base:
                    best[k] = (cand[n], s1[n][k])
            keys = sorted(best, key=lambda k: best[k][0])[:top]
            s2 = {}
            for r in range(2, len(keys) + 1):
                for combo in itertools.combinations(keys, r):
                    conv = {k: best[k][1] for k in combo}
                    s2[_set_name(conv)] = conv
            if s2:
                res.update(_evaluate(s2, fresh, executor, True, thr_res))
                rows += _long_rows(s2, res, fresh_pred, 2)
            df = pd.DataFrame(rows)
            ssr = (df[df.rule == "lowest"].assign(r2=lambda d: d.residual ** 2)
                   .groupby("set").r2.sum())
            best_set = ssr.idxmin()
            conv_all = {**s1, **s2}
            s3 = {n: conv_all[n] for n in dict.fromkeys(["baseline", best_set])}
            items = []
            for n, conv in s3.items():
                q = BENCHMARK.replace(**conv)
                for ext in EXTENDED_OPTIONS:
                    if ext == "0.3":
                        continue
                    if ext == "ds":
                        items.append((n, "extended_ds", "bands", "extended", q,
                                      {"control": {"active": False, **SWING_PD_DS}}))
                    else:
                        items.append((n, f"extended_{ext}", "bands", "extended",
                                      q.replace(leg_mass_offset=float(ext)), {}))
            _collect(res, items, executor)
            for n in s3:
                rows += _long_rows({n: s3[n]}, res, fresh_pred, 3,
                                   exts=[e for e in EXTENDED_OPTIONS if e != "0.3"])
        return pd.DataFrame(rows)

    return _cached("why_inverse", p, compute, recompute, quick)


def inverse_summary(df: pd.DataFrame) -> dict:
    """Per-claim and joint bests of the inverse reproduction.

    Returns a dict with ``ssr`` (total squared residual per combination),
    ``joint`` (the best combination and its residuals), ``per_claim`` (for
    each claim, the combination that fits it best, its own residual there and
    at the baseline, and the total at that combination) and ``tension`` (per
    one-at-a-time change, which claims it improves and which it worsens).
    """
    df = df.copy()
    df["residual"] = [residual(f, v) for f, v in zip(df.feature, df.value)]
    df["r2"] = df.residual ** 2
    combo = ["set", "rule", "extended"]
    tot = df.groupby(combo).r2.sum().rename("ssr").reset_index()
    # ties (e.g. both rules give the same band) go to the baseline's options
    tot["_pref"] = (tot.rule != "lowest").astype(int) + (tot.extended != BASE_EXT)
    tot = tot.sort_values(["ssr", "_pref"], kind="stable").reset_index(drop=True)
    per = df.groupby(combo + ["claim"]).agg(claim_ssr=("r2", "sum"),
                                            worst=("residual", lambda r: float(r.abs().max())))
    per = per.reset_index()
    j = tot.iloc[0]
    base = tot[(tot.set == "baseline") & (tot.rule == "lowest") & (tot.extended == BASE_EXT)]
    base_ssr = float(base.ssr.iloc[0]) if len(base) else math.nan
    key = (j.set, j.rule, j.extended)
    jrows = df[(df.set == key[0]) & (df.rule == key[1]) & (df.extended == key[2])]
    pc = []
    for cid, g in per.groupby("claim", sort=False):
        ok = g[g.worst <= 1.0]
        c = (ok if len(ok) else g).copy()
        c["_pref"] = (c.rule != "lowest").astype(int) + (c.extended != BASE_EXT)
        b = c.sort_values(["claim_ssr", "_pref"], kind="stable").iloc[0]
        b0 = g[(g.set == "baseline") & (g.rule == "lowest") & (g.extended == BASE_EXT)]
        t = tot[(tot.set == b.set) & (tot.rule == b.rule) & (tot.extended == b.extended)]
        pc.append({"claim": cid, "best_set": b.set, "rule": b.rule,
                   "extended": b.extended, "claim_ssr": b.claim_ssr,
                   "worst_residual": b.worst,
                   "claim_ssr_baseline": float(b0.claim_ssr.iloc[0]) if len(b0) else math.nan,
                   "total_ssr_there": float(t.ssr.iloc[0]), "met": bool(len(ok))})
    pc = pd.DataFrame(pc)
    order = {c: i for i, c in enumerate(C.CLAIM_IDS)}
    pc = pc.sort_values("claim", key=lambda s: s.map(order)).reset_index(drop=True)
    # one-at-a-time changes (stage 1, rule lowest): which claims improve / worsen
    s1 = per[(per.rule == "lowest") & (per.extended == BASE_EXT)]
    s1 = s1[s1.set.isin(df[df.stage == 1].set.unique())]
    piv = s1.pivot_table(index="set", columns="claim", values="claim_ssr")
    if "baseline" in piv.index:
        delta = piv.drop(index="baseline") - piv.loc["baseline"]
    else:
        delta = piv * np.nan
    delta = delta[[c for c in C.CLAIM_IDS if c in delta.columns]]
    tension = []
    for s, r in delta.iterrows():
        better = [c for c, v in r.items() if v < -0.25]
        worse = [c for c, v in r.items() if v > 0.25]
        tension.append({"change": s, "improves": ", ".join(better) or "—",
                        "worsens": ", ".join(worse) or "—"})
    return {"ssr": tot.drop(columns="_pref"), "baseline_ssr": base_ssr,
            "joint": {"set": key[0], "rule": key[1], "extended": key[2],
                      "ssr": float(j.ssr), "n_features": int(len(jrows)),
                      "rms": float(math.sqrt(j.ssr / max(1, len(jrows)))),
                      "rows": jrows[["feature", "claim", "paper", "value", "residual"]]
                      .reset_index(drop=True)},
            "per_claim": pc, "delta": delta, "tension": pd.DataFrame(tension)}


def threshold_by_convention(df: pd.DataFrame) -> pd.DataFrame:
    """Fixed-hip threshold / eq. 3 − 1 at ω_n = 11 and 14 rad/s, per searched set (from the
    inverse study), with the change from the baseline in mm of threshold width."""
    from ..analysis import predict

    t = df[df.feature.isin(["C8_11", "C8_14"]) & (df.rule == "lowest")
           & (df.extended == BASE_EXT)]
    t = t.pivot_table(index="set", columns="feature", values="value", sort=False, dropna=False)
    t = t.reindex(columns=["C8_11", "C8_14"])
    out = pd.DataFrame(index=t.index)
    for wn in (11, 14):
        eq3 = predict.min_hip_width(BENCHMARK.with_natural_frequency(float(wn), keep="stiffness"))
        out[f"w_thr_{wn}"] = (t[f"C8_{wn}"] + 1) * eq3
        out[f"eq3_{wn}"] = eq3
        base = out.loc["baseline", f"w_thr_{wn}"] if "baseline" in out.index else math.nan
        out[f"shift_mm_{wn}"] = 1e3 * (out[f"w_thr_{wn}"] - base)
    return out.reset_index()


# ---------------------------------------------------------------------------
# the generated "why" sentences
# ---------------------------------------------------------------------------
def why_inertia(inertia: pd.DataFrame) -> str:
    """C2: which rows move by more than 2 % with the torso inertia, and what ends their bands."""
    big, small = [], []
    for (m, w), g in inertia.groupby(["model", "hip_width"]):
        a = g[g.gyration_radius == 0].set_index("mass")
        b = g[g.gyration_radius > 0].set_index("mass")
        ch = (100 * (b.omega_min / a.omega_min - 1)).dropna()
        if not len(ch):
            continue
        at = ch.abs().idxmax()
        ka = edge_kind(a.reset_index()).set_axis(a.index)
        kb = edge_kind(b.reset_index()).set_axis(b.index)
        row = (m.replace("_", " "), w, float(ch.abs().max()), at, float(a.omega_min[at]),
               float(b.omega_min[at]), ka[at], kb[at], kinds_text(ka), kinds_text(kb))
        (big if row[2] > 2 else small).append(row)
    parts = [f"{m} at w = {w:g} m changes by up to {_pct(c)} (at {at:g} kg: {y0:.2f} rad/s, edge {k0}, "
             f"without inertia; {y1:.2f} rad/s, edge {k1}, with r_g = 0.3 m; edges over the masses "
             f"{ka} without and {kb} with)" for m, w, c, at, y0, y1, k0, k1, ka, kb in big]
    tail = "; ".join(f"{m} at w = {w:g} m changes by at most {_pct(c)} (edges {ka})"
                     for m, w, c, _, _, _, _, _, ka, _ in small)
    if not big:
        return "Torso inertia moves ω_s,min by at most 2 % everywhere: " + tail + "."
    return ("The rows that move by more than 2 % are those whose band ends at a grazing edge or "
            "jumps to another band: " if all("grazing" in r[8] + r[9] or r[6] != r[7] for r in big)
            else "The rows that move by more than 2 %: ") + "; ".join(parts) + \
        (f"; by contrast {tail}" if tail else "") + "."


def why_stiffness(d: pd.DataFrame, stiff: pd.DataFrame) -> str:
    """C3 from the doubling table and the stiffness sweep's edge kinds."""
    kinds = stiff.assign(kind=edge_kind(stiff)).set_index(["model", "curve", "stiffness"]).kind
    d = d.assign(edges=[f"{kinds.get((r.model, r.curve, r.stiffness), '?')} at k, "
                        f"{kinds.get((r.model, r.curve, r.stiffness_x2), '?')} at 2k"
                        for r in d.itertuples()])
    parts = [f"{e}: median {_pct(float(g.rise_pct.median()))} ({_num(float(g.rise_pct.min()))}–"
             f"{_pct(float(g.rise_pct.max()))}, {len(g)} pairs)" for e, g in d.groupby("edges")]
    per = "; ".join(f"{m.replace('_', ' ')}, w = {w:g} m: median {_pct(float(g.rise_pct.median()))}"
                    for (m, w), g in d.groupby(["model", "hip_width"]))
    return (f"The rise follows what ends the band. By edge kind: {'; '.join(parts)}. By model and "
            f"width: {per}.")


def why_leg_length(df: pd.DataFrame) -> str:
    rows = []
    for (m, cv), g in df.groupby(["model", "curve"]):
        g2 = g.dropna(subset=["omega_min"])
        if len(g2) < 3:
            continue
        var = 100 * (g2.omega_min.max() - g2.omega_min.min()) / g2.omega_min.mean()
        slope = float(np.polyfit(g2.leg_length, g2.omega_min, 1)[0])
        st = largest_step(g, "leg_length")
        kt = kinds_text(edge_kind(g))
        if st and st["rel"] > 5:
            kt += "; " + _step_text(st, "l0", "m")
        rows.append((f"{m.replace('_', ' ')} ({cv})", var, slope, kt))
    big = [r for r in rows if r[1] > 10]
    fall = [r for r in rows if r[2] <= 0]
    out = []
    if big:
        out.append("the curves varying by more than 10 % are " + "; ".join(
            f"{n}: {_pct(v)}, edges {k}" for n, v, _, k in big))
    if fall:
        out.append("the curves falling with l0 are " + "; ".join(
            f"{n}: {C.fmt(sl, 2)} rad/s per m over a variation of {_pct(v)}, edges {k}"
            for n, v, sl, k in fall))
    rest = [r for r in rows if r not in big and r not in fall]
    if rest:
        out.append(f"the other {len(rest)} curves vary at most {_pct(max(r[1] for r in rest))} and "
                   "rise with l0")
    if not out:
        return "No curve had three stable points."
    t = "; ".join(out) + "."
    return t[0].upper() + t[1:]


def why_fixed_ankle_width(df: pd.DataFrame) -> str:
    a = df[df.model == "fixed_ankle"]
    parts = []
    for wn, g in a.groupby("omega_n_target"):
        g = g.dropna(subset=["omega_min"]).sort_values("hip_width")
        wide = g[g.hip_width >= g.hip_width.max() - 0.1 - 1e-9]
        if len(wide) < 2:
            continue
        sl = float(np.polyfit(wide.hip_width, wide.omega_min, 1)[0])
        parts.append(f"at ω_n = {wn:g} rad/s the widest 0.1 m has slope {C.fmt(sl, 2)} rad/s per m "
                     f"with edges {kinds_text(edge_kind(wide))}")
    return ("Wide hips need a higher ω_s at both natural frequencies, not only at the higher one: "
            + "; ".join(parts) + ".")


def why_width(sens, thr_models, pairs) -> dict:
    """C4 and C5: the narrow pair lies below our threshold; the wide pair is nearer to it."""
    out = {}
    paper = {11.0: (3.0, 0.1), 14.0: (1.0, 0.04)}
    t = thr_models[thr_models.model == "fixed_hip"].set_index("omega_n").w_min
    for cid, wn in (("C4", 11.0), ("C5", 14.0)):
        thr = float(t.get(wn, math.nan))
        g = pairs[np.isclose(pairs.omega_n, wn)]
        eq3 = float(g.w_eq3.iloc[0]) if len(g) else math.nan
        # the paper's pairs at the same distance from *its* threshold (eq. 3)
        r_n = rise_at_ratio(pairs, wn, 0.34 / eq3)
        r_w = rise_at_ratio(pairs, wn, 0.52 / eq3)
        pl = power_law(pairs, wn)
        alpha = pl[1] if pl else math.nan
        s = sens[(sens.model == "fixed_hip") & np.isclose(sens.omega_n, wn)]
        wide = float(s[np.isclose(s.w_from, 0.54)].rise_pct.iloc[0]) if len(s) else math.nan
        if not np.isfinite(thr):
            out[cid] = (f"The fixed-hip threshold was not computed at ω_n = {wn:g} rad/s; the wide "
                        f"pair rises {_pct(wide)} (paper {paper[wn][1]:g} %).")
            continue
        out[cid] = (f"Our fixed-hip threshold at ω_n = {wn:g} rad/s is {C.fmt(thr, 3)} m, "
                    f"{'above' if thr > 0.34 else 'below'} 0.34 m (eq. 3: {C.fmt(eq3, 3)} m), so the "
                    f"narrow pair {'has no stable cycle' if thr > 0.34 else 'is stable'}; the wide pair sits "
                    f"at {C.fmt(0.52 / thr, 3)}× our threshold against {C.fmt(0.52 / eq3, 3)}× eq. 3's, "
                    f"so its rise, {_pct(wide)} (paper {paper[wn][1]:g} %), is larger: the sensitivity grows "
                    f"as (w/w_thr − 1)^{C.fmt(alpha, 2)} near the threshold. Placed at the paper's "
                    f"distances from eq. 3's threshold, our pairs would rise {_pct(r_n)} and {_pct(r_w)} "
                    f"(paper {paper[wn][0]:g} % and {paper[wn][1]:g} %): the disagreement is the "
                    f"threshold's (C8).")
    return out


def why_threshold(fitrow_text, thr_conv: pd.DataFrame) -> str:
    t = thr_conv.copy()
    if not len(t):
        return fitrow_text
    r11 = t.set_index("set")
    base = r11.loc["baseline"] if "baseline" in r11.index else None
    best = r11.assign(err=(r11.w_thr_11 / r11.eq3_11 - 1).abs()).sort_values("err").iloc[0]
    moves = r11.drop(index=[i for i in ["baseline"] if i in r11.index])
    moves = moves[[", " not in n for n in moves.index]]  # one convention changed at a time
    mv = moves.assign(a=moves.shift_mm_11.abs()).sort_values("a", ascending=False).head(3)
    mtext = ", ".join(f"{n} ({r.shift_mm_11:+.0f} mm)" for n, r in mv.iterrows())
    b = (f"{C.fmt(100 * (base.w_thr_11 / base.eq3_11 - 1), 2)} %" if base is not None else "n/a")
    err = 100 * (best.w_thr_11 / best.eq3_11 - 1)
    st_ = stated_changes(best.name)
    close = [n for n, r in r11.iterrows() if abs(100 * (r.w_thr_11 / r.eq3_11 - 1)) <= 10]
    st_ = sorted({k for n in close for k in stated_changes(n)})
    if abs(err) <= 10:
        end = (f"so eq. 3 is approached within 10 % by {len(close)} of {len(r11)} searched sets "
               f"({'; '.join(close)})"
               + (f", all of which change values the paper states ({', '.join(st_)})"
                  if st_ and all(stated_changes(n) for n in close) else "") + ".")
        keep = r11[[not stated_changes(n) for n in r11.index]]
        if len(keep) and st_ and all(stated_changes(n) for n in close):
            kb = keep.assign(e=(keep.w_thr_11 / keep.eq3_11 - 1).abs()).sort_values("e").iloc[0]
            end += (f" Keeping the paper's stated values, the closest is {kb.name}, "
                    f"{100 * (kb.w_thr_11 / kb.eq3_11 - 1):.0f} % above eq. 3.")
    else:
        end = "so within these bounds no convention brings the threshold to eq. 3."
    return (f"At ω_n = 11 rad/s the fixed-hip threshold lies {b} above eq. 3 with the baseline "
            f"conventions; changed one at a time, the conventions that move it most are {mtext}; the "
            f"closest any searched "
            f"setting comes is {C.fmt(err, 2)} % above eq. 3 ({best.name}), " + end)


def why_eq5(dec: dict) -> tuple:
    c12 = (f"ω̂ = s√k̂ + i is ω_s,min = s ω_n + i ω_p: we find s = {dec['s']:.3f} and "
           f"i = {dec['i']:.3f}, so our ω_s,min grows {dec['s']:.2f}× as fast as ω_n and owes almost "
           f"nothing to ω_p; eq. 5's unit coefficients hold only where the two errors cancel.")
    c13 = (f"On the fresh cohort eq. 5's error (mean {dec['eq5_error_mean']:+.2f} rad/s) is the sum of "
           f"the ω_n slope part (1 − s)ω_n = {dec['slope_part_mean']:+.2f} rad/s on average "
           f"(range {dec['slope_part_range'][0]:+.2f} to {dec['slope_part_range'][1]:+.2f}), the ω_p part "
           f"(1 − i)ω_p = {dec['omega_p_part_mean']:+.2f} rad/s and a residual of "
           f"{dec['residual_part_mean']:+.2f} rad/s; the slope dominates at high ω_n. Fitted as three "
           f"terms, a ω_n + b ω_p + c, a = {dec['a3']:.3f} ± {dec['a3_se']:.3f}, b = {dec['b3']:.2f} ± "
           f"{dec['b3_se']:.2f}, c = {dec['c3']:.2f} ± {dec['c3_se']:.2f} rad/s (standard errors; ω_p spans "
           f"{dec['omega_p_span'][0]:.2f}–{dec['omega_p_span'][1]:.2f} rad/s): "
           + (f"the intercept is zero within two standard errors and b is {abs(1 - dec['b3']) / dec['b3_se']:.0f} "
              f"standard errors from 1, so eq. 5's ω_p term is too large while its ω_n term is too small. "
              if abs(dec['c3']) < 2 * dec['c3_se'] else
              f"both the ω_p term and the intercept differ from eq. 5's. ")
           + f"Chapter 7's refit "
           f"predicts the {dec['n_fresh']} fresh models within {dec['refit_error_max']:.2f} rad/s "
           f"({dec['inside_pi']}/{dec['n_fresh']} inside its 95 % prediction interval, half-width "
           f"{dec['pi_halfwidth']:.2f} rad/s).")
    return c12, c13


def why_models(passive: pd.DataFrame) -> tuple:
    p = passive.assign(kind=edge_kind(passive))
    k = p.pivot_table(index="set", columns="model", values="kind", aggfunc="first")
    w = p.pivot_table(index="set", columns="model", values="omega_min")
    rel = 100 * (w.fixed_ankle / w.fixed_hip - 1)
    same = k.fixed_ankle == k.fixed_hip
    both_flip = rel[same & (k.fixed_hip == "flip")]
    other = rel[~same]
    c14 = (f"The fixed hip's band ends at {kinds_text(k.fixed_hip)} and the fixed ankle's at "
           f"{kinds_text(k.fixed_ankle)}. Where both end at a flip, the two flips still sit "
           f"{C.fmt(both_flip.abs().min(), 2)}–{C.fmt(both_flip.abs().max(), 2)} % apart "
           f"(two different rigid bodies, pivoting at the ankle or the hip)")
    if len(other):
        c14 += (f"; where the fixed ankle's band ends otherwise ({', '.join(other.index)}) the gap is "
                f"{', '.join(_pct(v) for v in other)}")
    c14 += "."
    c15 = ""
    if "extended" in w:
        e = 100 * (w.extended / w.fixed_hip - 1)
        ea = 100 * (w.extended / w.fixed_ankle - 1)
        parts = [f"{st} {e[st]:+.1f} % from the fixed hip and {ea[st]:+.1f} % from the fixed ankle "
                 f"(edges: extended {k.extended[st]}, fixed hip {k.fixed_hip[st]}, fixed ankle "
                 f"{k.fixed_ankle[st]})" for st in w.index if np.isfinite(e.get(st, np.nan))]
        missing = [st for st in w.index if not np.isfinite(w.extended.get(st, np.nan))]
        gaps = [(abs(v), st, "fixed_hip") for st, v in e.dropna().items()]
        gaps += [(abs(v), st, "fixed_ankle") for st, v in ea.dropna().items()]
        c15 = (f"The extended model lies {'; '.join(parts)}"
               + (f"; no stable cycle for {', '.join(missing)}" if missing else "") + ".")
        if gaps:
            g_, st, ref = max(gaps)
            ke, kr = k.extended[st], k[ref][st]
            how = (f"the extended model's band ends at {ke} and the {ref.replace('_', ' ')}'s at {kr}"
                   if ke != kr else f"both bands end at {ke}, at different frequencies")
            c15 += (f" The largest gap, {_pct(g_)} ({st}, against the {ref.replace('_', ' ')}), is "
                    f"where {how}; with 30 % of the mass in the legs the extended model is a third "
                    "body, not a copy of either.")
        return c14, c15


def _event_label(ev: str) -> str:
    try:
        from ..analysis.margins import BY_NAME
    except ImportError:  # pragma: no cover - older package
        return ev
    spec = BY_NAME.get(ev)
    return getattr(spec, "label", ev) if spec is not None else ev


def _edge_text(row) -> str:
    """``kind (what vanishes)`` of one search row: the named event when there is one, else the
    search's reason."""
    kind = edge_kind(pd.DataFrame([row])).iloc[0]
    ev = row.get("edge_event") if hasattr(row, "get") else None
    if isinstance(ev, str) and ev and ev != "nan":
        return f"{kind} ({_event_label(ev)} reaches 0)"
    ev = row.get("reason") if hasattr(row, "get") else None
    return f"{kind} ({ev})" if isinstance(ev, str) and ev and ev not in ("ok", "nan") else kind


VERTICAL_EVENTS = ("stance_force_touchdown", "stance_force_min", "leading_force_touchdown",
                   "leading_force_min")
"""Margins of the vertical motion: a leg force reaching zero (flight, or a leg that pulls)."""


def _vertical(row) -> bool:
    """Does this edge come from the vertical motion (a leg force reaching 0) rather than sway?"""
    if str(row.get("edge_event", "")) in VERTICAL_EVENTS:
        return True
    return "flight" in str(row.get("reason", ""))


def _tilt_deg(params, kp, model="fixed_ankle") -> str:
    a = torque_balance(params, model, kp)["static_tilt"]
    return f"{math.degrees(a):.0f}°" if np.isfinite(a) else "none (no static balance)"


def why_hip_pd(tb: dict, gains: pd.DataFrame, params: ModelParams = BENCHMARK) -> str:
    g = gains[gains.model == "fixed_ankle"].sort_values("factor")
    base = float(g[g.factor == 0].omega_min.iloc[0])
    act = g[g.factor > 0].dropna(subset=["omega_min"])
    lowest = act.loc[act.omega_min.idxmin()] if len(act) else None
    f85 = gain_for_change(gains, "fixed_ankle", -85.0)
    s = (f"About the stance hip gravity pulls with m g ρ = {tb['gravity_torque']:.0f} N·m and a toppling "
         f"stiffness m g d = {tb['toppling_stiffness']:.0f} N·m/rad; K_P = {tb['kp']:.0f} N·m/rad "
         f"would balance that only at a {math.degrees(tb['static_tilt']):.0f}° tilt, and holding within "
         f"{math.degrees(tb['tilt_tol']):.0f}° needs K_P ≈ {tb['kp_hold']:.0f} "
         f"({tb['kp_hold'] / tb['kp']:.1f}× the paper's). ")
    dr = largest_drop(gains, "fixed_ankle")
    if np.isfinite(dr["drop"]):
        s += (f"The largest fall of ω_s,min, {dr['omega_before']:.2f} → {dr['omega_after']:.2f} rad/s, "
              f"comes between {dr['factor_low']:g}× and {dr['factor_high']:g}× the paper's gain, "
              f"where the static single-leg tilt the PD allows falls from "
              f"{_tilt_deg(params, dr['factor_low'] * tb['kp'])} to "
              f"{_tilt_deg(params, dr['factor_high'] * tb['kp'])}. ")
    if lowest is not None:
        s += (f"Up to {act.factor.max():g}× the gain, ω_s,min falls at most to "
              f"{lowest.omega_min:.2f} rad/s ({100 * (lowest.omega_min / base - 1):+.0f} %; edge: "
              f"{_edge_text(lowest)}), ")
    if np.isfinite(f85):
        return s + f"and −85 % is reached at {f85:.0f}×."
    s += "never −85 %"
    hi = act[act.factor >= tb["kp_hold"] / tb["kp"]]
    if len(hi) and all(_vertical(r) for r in hi.to_dict("records")):
        s += ("; at gains that hold the stance the band ends where the stance leg loses contact, a "
              "limit of the vertical bounce, not of the sway")
    return s + (". The paper's number needs a reference posture that balances m g ρ "
                "and a leg whose vertical motion does not end the cycle at low stride frequency, "
                "i.e. a different model.")


def why_ankle_pd(tb: dict, gains: pd.DataFrame, active_text: str = "") -> str:
    f1 = gain_for_change(gains, "fixed_hip", -1.0)
    dr = largest_drop(gains, "fixed_hip")
    hold = (f" Holding single-leg stance within {math.degrees(tb['tilt_tol']):.0f}° would take "
            f"K_P ≈ {tb['kp_hold']:.0f} N·m/rad ({tb['kp_hold'] / tb['kp']:.0f}×); the sweep's largest "
            f"fall of ω_s,min comes between {dr['factor_low']:g}× and {dr['factor_high']:g}×."
            if np.isfinite(dr["drop"]) else "")
    return (f"The ankle PD (K_P = {tb['kp']:.0f} N·m/rad) is {100 * tb['kp_ratio']:.0f} % of the "
            f"fixed hip's toppling stiffness m g (l_eq + d) = {tb['toppling_stiffness']:.0f} N·m/rad, "
            f"so it cannot hold the stance and its effect grows gradually with K_P: at the benchmark ω_s,min changes by less "
            f"than 1 % only below {C.fmt(f1, 2)}× the paper's gain "
            f"(K_P ≈ {C.fmt(f1 * tb['kp'], 3)} N·m/rad){active_text}." + hold)


def why_gains(gains: pd.DataFrame) -> str:
    parts = []
    lost = 0
    n = 0
    for m, g in gains[gains.factor > 0].groupby("model"):
        base = gains[(gains.model == m) & (gains.factor == 0)].omega_min
        hi = g[g.factor > 2]
        n += len(hi)
        nf = int((~hi.found.astype(bool)).sum())
        lost += nf
        if len(base):
            worse = int((hi.omega_min > float(base.iloc[0]) + 0.01).sum())
            lost += worse
        parts.append(f"{m.replace('_', ' ')} up to {g.factor.max():g}×: no stable cycle in {nf}, "
                     f"edges {kinds_text(edge_kind(hi))}")
    return (f"A stance PD only adds restoring torque and damping about a pinned joint; of {n} cases "
            f"above 2× the paper's gain, {lost} lose or worsen the stable band ({'; '.join(parts)}). "
            "Destabilisation by large gains needs something these models do not have (e.g. delay, "
            "torque limits, or a foot that can tip).")


def why_extended_active(passive: pd.DataFrame, active: pd.DataFrame,
                        tolerance: pd.DataFrame | None = None) -> str:
    """Why C18 fails: how far the stance PDs move each model, and the extended model's gap to
    the fixed hip passive and controlled. A model whose median change over the sets is
    smaller than :data:`PD_MOVES_PCT` counts as barely moved. ``tolerance``: the
    :func:`frontal.book.studies_compare.c18_by_tolerance` summary, for a clause on how
    C18's number and verdict depend on the integrator tolerance."""
    pa = passive.pivot_table(index="set", columns="model", values="omega_min")
    ac = active.pivot_table(index="set", columns="model", values="omega_min")
    if "extended" not in pa or "extended" not in ac:
        return "The extended model was not computed."
    p_rel = 100 * (pa.extended / pa.fixed_hip - 1)
    a_rel = 100 * (ac.extended / ac.fixed_hip - 1)
    ch = 100 * (ac / pa - 1)
    models = ("fixed_hip", "fixed_ankle", "extended")
    med = {m: float(ch[m].median()) for m in models}
    flips = np.sign(p_rel.median()) != np.sign(a_rel.median())
    name = {"fixed_hip": "fixed hip", "fixed_ankle": "fixed ankle", "extended": "extended model"}
    moved = [m for m in models if abs(med[m]) >= PD_MOVES_PCT]
    still = [m for m in models if m not in moved]
    short = a_rel.median() > -15
    if not moved:
        why = (f"the PDs move no model by {PD_MOVES_PCT:g} % or more (C16, C17), too little to "
               f"open a gap")
    else:
        why = ("the PDs move the " + " and the ".join(name[m] for m in moved)
               + f" by {PD_MOVES_PCT:g} % or more"
               + ((" and the " + " and the ".join(name[m] for m in still) + " by less")
                  if still else "")
               + (", yet the median controlled gap stays short of the paper's 15 %" if short
                  else ", and the median controlled gap reaches the paper's 15 %"))
    return (f"The paper's 15 % advantage of the controlled extended model over the controlled fixed "
            f"hip would need the stance PDs to lower the extended model by about 15 % more than the "
            f"fixed hip, from equal passive values. Here they change the fixed hip by "
            f"{med['fixed_hip']:+.1f} %, the fixed ankle by {med['fixed_ankle']:+.1f} % and the "
            f"extended model by {med['extended']:+.1f} % (medians over the sets), so the extended "
            f"model's gap to the fixed hip goes from {p_rel.median():+.1f} % passive to "
            f"{a_rel.median():+.1f} % controlled"
            + (" (the ordering flips)" if flips else "") + f": {why}."
            + _c18_tolerance_clause(tolerance))


PD_MOVES_PCT = 5.0
"""Median change of ω_s,min over the sets (%) from which C18's why text says the stance PDs
move a model; below it, they barely move it."""


def _c18_tolerance_clause(tol: pd.DataFrame | None) -> str:
    if tol is None or len(tol) < 2:
        return ""
    t = tol.sort_values("rtol", ascending=False)
    e = power_text
    lo, hi = t.iloc[0], t.iloc[-1]
    verdicts = list(dict.fromkeys(t.verdict))
    same = (f"the verdict is \"{verdicts[0]}\" at every one of them" if len(verdicts) == 1 else
            "the verdict changes (" + ", ".join(f"{r.verdict} at {e(r.rtol)}"
                                                 for r in t.itertuples()) + ")")
    spread = float(t.median_pct.max() - t.median_pct.min())
    if spread < C18_CONVERGED_PCT:
        return (f" C18's number does not depend on the integrator tolerance: from rtol "
                f"{e(lo.rtol)} to {e(hi.rtol)} the controlled extended model's median distance "
                f"below the controlled fixed hip stays within {spread:.2f} percentage points of "
                f"{hi.median_pct:+.1f} %; {same}.")
    return (f" C18's number depends on the integrator tolerance: from rtol {e(lo.rtol)} to "
            f"{e(hi.rtol)} the controlled extended model's median distance below the controlled "
            f"fixed hip moves from {lo.median_pct:+.1f} % to {hi.median_pct:+.1f} %; {same}.")


C18_CONVERGED_PCT = 0.1
"""Largest spread (percentage points) of C18's number across the tolerances that the why
sentence calls independent of the tolerance (0.01 rad/s at 14 rad/s is 0.07 %)."""


def why_by_edges(df: pd.DataFrame, group, metric, label: str) -> str:
    """A sentence grouping curves by what ends their bands: ``label`` (``metric`` of each
    curve, a number) per edge-kind mix, e.g. for the mass sweep or equal-ω_n groups."""
    rows = []
    for key, g in df.groupby(group):
        v = metric(g)
        if v is None or not np.isfinite(v):
            continue
        rows.append((kinds_text(sorted(set(edge_kind(g)))), v))
    if not rows:
        return f"No {label} could be computed."
    t = pd.DataFrame(rows, columns=["kinds", "v"]).groupby("kinds").v.agg(["min", "max", "size"])
    return "; ".join(f"curves ending at {k.replace(' ×1', '')}: {label} {C.fmt(r['min'], 3)}–"
                     f"{C.fmt(r['max'], 3)} ({int(r['size'])} curves)" for k, r in t.iterrows()) + "."


def why_threshold_order(thr_models: pd.DataFrame) -> str:
    t = thr_models.pivot_table(index="omega_n", columns="model", values="w_min")
    bad = t[~(t.fixed_hip > t.fixed_ankle)]
    return ("The fixed-hip threshold is larger at every ω_n except "
            + ", ".join(f"{w:g} rad/s ({C.fmt(r.fixed_hip, 3)} vs {C.fmt(r.fixed_ankle, 3)} m)"
                        for w, r in bad.iterrows()) + "." if len(bad) else
            "The fixed-hip threshold is larger than the fixed ankle's at every ω_n.")


def why_mass(df: pd.DataFrame) -> str:
    """C1: the curves that are not smooth, decreasing and significantly curved, and why."""
    bad, good = [], 0
    for (m, cv), g in df.groupby(["model", "curve"]):
        g2 = g.dropna(subset=["omega_min"]).sort_values("mass")
        if len(g2) < 3:
            continue
        dec = bool(np.all(np.diff(g2.omega_min) < 0))
        p = C._quadratic_p(g2.mass.to_numpy(), g2.omega_min.to_numpy())
        if dec and np.isfinite(p) and p < 0.05:
            good += 1
            continue
        st = largest_step(g, "mass")
        bad.append(f"{m.replace('_', ' ')} ({cv}): {'decreasing' if dec else 'not decreasing'}, "
                   f"quadratic p = {p:.2g}; " + _step_text(st, "m", "kg"))
    if not bad:
        return "Every curve decreases with a significant quadratic term."
    return ("The curves that fail the test: " + "; ".join(bad) + f". The other {good} curves are "
            "smooth, decreasing and significantly curved: where the lowest stable band changes "
            "along a curve, ω_s,min jumps instead of bending.")


# ---------------------------------------------------------------------------
# the numbers behind the chapter's own why sentences (C1, C2, C6, C9, C15, C18):
# each returns the numbers a sentence quotes and ``checks``, the directions and
# comparisons it states, for :func:`stated`
# ---------------------------------------------------------------------------
def mass_numbers(df: pd.DataFrame) -> dict:
    """C1: how many mass curves fall, and the jump of each curve that is not smooth.

    A curve is smooth when it decreases with a significant quadratic term
    (p < 0.05). ``jump_max`` is the largest relative jump (%) between
    neighbouring masses among the other curves; the checks state that every curve
    falls, and that each curve that is not smooth jumps where the kind of edge
    ending its band changes.
    """
    n = n_dec = 0
    rough = []
    for (m, cv), g in df.groupby(["model", "curve"]):
        g2 = g.dropna(subset=["omega_min"]).sort_values("mass")
        if len(g2) < 3:
            continue
        n += 1
        dec = bool(np.all(np.diff(g2.omega_min) < 0))
        n_dec += dec
        p = C._quadratic_p(g2.mass.to_numpy(), g2.omega_min.to_numpy())
        if not (dec and np.isfinite(p) and p < 0.05):
            rough.append({"model": m, "curve": cv, **largest_step(g, "mass")})
    big = max(rough, key=lambda r: r.get("rel", 0.0)) if rough else {}
    return {"n_curves": n, "n_decreasing": n_dec, "n_rough": len(rough),
            "rough_models": sorted({r["model"] for r in rough}),
            "jump_max": float(big.get("rel", np.nan)), "jump": big,
            "checks": {"every_curve_falls": n > 0 and n_dec == n,
                       "rough_curves_jump_at_an_edge_change": bool(rough) and all(
                           r.get("k0") != r.get("k1") for r in rough)}}


def inertia_numbers(df: pd.DataFrame, small_pct: float = 2.0) -> dict:
    """C2: the largest change of ω_s,min (%) with the torso inertia, per model and width,
    and the edge kinds of the rows that move by more than ``small_pct``."""
    per = {}
    for (m, w), g in df.groupby(["model", "hip_width"]):
        a = g[g.gyration_radius == 0].set_index("mass")
        b = g[g.gyration_radius > 0].set_index("mass")
        ch = (100 * (b.omega_min / a.omega_min - 1)).dropna()
        if not len(ch):
            continue
        ka = edge_kind(a.reset_index()).set_axis(a.index)
        kb = edge_kind(b.reset_index()).set_axis(b.index)
        big = ch[ch.abs() > small_pct].index
        per[(m, float(w))] = {"max_pct": float(ch.abs().max()),
                              "big_not_flip": all(ka[x] != "flip" or kb[x] != "flip" for x in big)}
    fh = [v["max_pct"] for (m, _), v in per.items() if m == "fixed_hip"]
    fa = [v["max_pct"] for (m, _), v in per.items() if m == "fixed_ankle"]
    fh_max = max(fh) if fh else float("nan")
    fa_max = max(fa) if fa else float("nan")
    return {"per": per, "fixed_hip_max": fh_max, "fixed_ankle_max": fa_max,
            "checks": {"fixed_hip_within_small": bool(fh) and fh_max <= small_pct,
                       "fixed_ankle_beyond_small": bool(fa) and fa_max > small_pct,
                       "large_changes_not_at_a_flip": all(v["big_not_flip"] for v in per.values())}}


def fixed_ankle_width_numbers(df: pd.DataFrame, wide: float = 0.1) -> dict:
    """C6: the fixed ankle's slope of ω_s,min over the widest ``wide`` m of the hip-width
    sweep (rad/s per m) at each natural frequency."""
    a = df[df.model == "fixed_ankle"]
    slopes = {}
    for wn, g in a.groupby("omega_n_target"):
        g = g.dropna(subset=["omega_min"]).sort_values("hip_width")
        w = g[g.hip_width >= g.hip_width.max() - wide - 1e-9]
        if len(w) >= 2:
            slopes[float(wn)] = float(np.polyfit(w.hip_width, w.omega_min, 1)[0])
    lo, hi = (min(slopes), max(slopes)) if slopes else (np.nan, np.nan)
    return {"slopes": slopes, "omega_n_low": lo, "omega_n_high": hi,
            "slope_low": slopes.get(lo, np.nan), "slope_high": slopes.get(hi, np.nan),
            "checks": {"wide_hips_need_more_at_every_omega_n": len(slopes) >= 2 and all(
                           v > 0 for v in slopes.values()),
                       "steeper_at_the_higher_omega_n": len(slopes) >= 2 and
                       slopes[hi] > slopes[lo]}}


def leg_length_numbers(df: pd.DataFrame, large_pct: float = 10.0) -> dict:
    """C9: per curve of the leg-length sweep, the variation of ω_s,min (% of its mean) and
    the sign of its linear slope; the checks state that most curves rise with l0 and that
    every curve varying by more than ``large_pct`` has rows whose band does not end at a flip."""
    rows = []
    for (m, cv), g in df.groupby(["model", "curve"]):
        g2 = g.dropna(subset=["omega_min"])
        if len(g2) < 3:
            continue
        var = float(100 * (g2.omega_min.max() - g2.omega_min.min()) / g2.omega_min.mean())
        slope = float(np.polyfit(g2.leg_length, g2.omega_min, 1)[0])
        rows.append({"model": m, "curve": cv, "variation": var, "slope": slope,
                     "all_flip": bool((edge_kind(g) == "flip").all()),
                     "step": largest_step(g, "leg_length")})
    n = len(rows)
    n_rise = sum(r["slope"] > 0 for r in rows)
    big = [r for r in rows if r["variation"] > large_pct]
    top = max(rows, key=lambda r: r["variation"]) if rows else {}
    return {"n_curves": n, "n_rising": n_rise, "n_large": len(big),
            "variation_max": float(top.get("variation", np.nan)), "top": top,
            "flip_variation_max": max((r["variation"] for r in rows if r["all_flip"]),
                                      default=float("nan")),
            "checks": {"most_curves_rise": n > 0 and 2 * n_rise > n,
                       "some_curve_varies_much": bool(big),
                       "large_variations_not_at_a_flip": all(not r["all_flip"] for r in big)}}


def extended_numbers(passive: pd.DataFrame, far_pct: float = 5.0) -> dict:
    """C15: the extended model's distance (%) from each simple model per set (passive), the
    largest one and the edge kinds there, and the sets without a stable extended cycle."""
    p = passive.assign(kind=edge_kind(passive))
    k = p.pivot_table(index="set", columns="model", values="kind", aggfunc="first")
    w = p.pivot_table(index="set", columns="model", values="omega_min")
    gaps = []
    for ref in ("fixed_hip", "fixed_ankle"):
        rel = 100 * (w.extended / w[ref] - 1)
        gaps += [(abs(float(v)), st, ref) for st, v in rel.dropna().items()]
    missing = [st for st in w.index if not np.isfinite(w.extended.get(st, np.nan))]
    g_, st, ref = max(gaps) if gaps else (np.nan, "", "")
    nearest = {st_: min(a for a, s_, _ in gaps if s_ == st_) for _, st_, _ in gaps}
    return {"gap_max": g_, "gap_set": st, "gap_model": ref,
            "gap_edges": (k.extended.get(st, ""), k[ref].get(st, "") if ref else ""),
            "nearest_max": max(nearest.values()) if nearest else np.nan,
            "n_sets": len(nearest), "missing": missing,
            "checks": {"largest_gap_beyond_5_pct": bool(gaps) and g_ > far_pct,
                       "largest_gap_where_edges_differ": bool(gaps) and
                       k.extended.get(st) != k[ref].get(st)}}


def extended_active_numbers(passive: pd.DataFrame, active: pd.DataFrame) -> dict:
    """C18: with the stance PDs, the extended model's distance (%) from the controlled fixed
    hip per set (negative: below) and its median, the PDs' change of each model (%), and the
    sets where the controlled extended model lies above the controlled fixed hip."""
    pa = passive.pivot_table(index="set", columns="model", values="omega_min")
    ac = active.pivot_table(index="set", columns="model", values="omega_min")
    a_rel = (100 * (ac.extended / ac.fixed_hip - 1)).dropna()
    ch = (100 * (ac / pa - 1))
    ext_ch, fh_ch = ch.extended.dropna(), ch.fixed_hip.dropna()
    above = list(a_rel[a_rel > 0].index)
    med = float(a_rel.median()) if len(a_rel) else np.nan
    return {"gap": a_rel, "gap_median": med, "above": above,
            "above_max": float(a_rel.max()) if len(a_rel) else np.nan,
            "ext_change": ext_ch, "fixed_hip_change": fh_ch,
            "ext_change_min": float(ext_ch.min()) if len(ext_ch) else np.nan,
            "ext_change_max": float(ext_ch.max()) if len(ext_ch) else np.nan,
            "fixed_hip_change_min": float(fh_ch.min()) if len(fh_ch) else np.nan,
            "fixed_hip_change_max": float(fh_ch.max()) if len(fh_ch) else np.nan,
            "checks": {"median_below_the_fixed_hip_short_of_15": -15.0 < med < 0.0,
                       "pds_lower_extended_more": len(ext_ch) > 0 and
                       float(ext_ch.median()) < float(fh_ch.median()),
                       "some_set_above_the_fixed_hip": bool(above)}}


class Statement(str):
    """A why sentence written in the chapter, with the comparisons it states
    (``checks``: name -> whether it holds for the data)."""

    checks: dict

    def __new__(cls, text, checks):
        obj = super().__new__(cls, text)
        obj.checks = dict(checks)
        return obj

    def checks_text(self) -> str:
        return "; ".join(f"{k}: {'holds' if v else 'fails'}" for k, v in self.checks.items())


def stated(text: str, strict: bool = True, **checks) -> Statement | None:
    """A sentence the chapter writes for the ledger's why column, with every direction or
    comparison it states as a keyword (``threshold_above_pair=thr11 > 0.36``).

    Raises ``ValueError`` naming each stated comparison that no longer holds for the
    data, so that the chapter stops rather than show a sentence its numbers contradict.
    With ``strict=False`` (the coarse grids of a quick run) such a sentence is dropped
    instead (``None``), and the generated account stands in for it.
    """
    if not checks:
        raise TypeError("stated() needs at least one comparison the sentence states")
    bad = [k for k, v in checks.items() if not bool(v)]
    if bad:
        if not strict:
            return None
        raise ValueError(f"the sentence no longer holds for the data ({', '.join(bad)}): {text}")
    return Statement(text, {k: bool(v) for k, v in checks.items()})


def why_rows(ledger: pd.DataFrame, texts: dict, said: dict | None = None) -> list:
    """One row per claim whose verdict is "not" or "partly": id, verdict, why, section,
    evidence, checks.

    ``texts`` maps a claim id to ``(generated sentence, section key)``; ``said`` maps a
    claim id to the chapter's own sentence (a :func:`stated`). Where the chapter wrote
    one, it is the ``why`` and the generated text is the ``evidence``; otherwise the
    generated text is the ``why``. A claim without either gets a sentence saying so
    (never silently dropped).
    """
    said = said or {}
    rows = []
    for r in ledger.itertuples():
        if r.verdict not in ("not", "partly"):
            continue
        sent, sec = texts.get(r.id, ("No mechanism has been computed for this verdict yet.",
                                     "inverse"))
        own = said.get(r.id)
        rows.append({"id": r.id, "verdict": r.verdict, "why": str(own) if own else sent,
                     "section": SECTIONS.get(sec, sec), "evidence": sent if own else "",
                     "checks": own.checks_text() if isinstance(own, Statement) else ""})
    return rows


__all__ = ["edge_kind", "kinds_text", "gravity_torque", "torque_balance", "far_gain_study",
           "gain_for_change", "eq5_decomposition", "width_pairs_by_threshold", "rise_at_ratio",
           "inverse_study", "inverse_summary", "threshold_by_convention", "residual", "why_rows",
           "stated", "merged_gains", "mass_numbers", "inertia_numbers",
           "fixed_ankle_width_numbers", "leg_length_numbers", "extended_numbers",
           "extended_active_numbers",
           "FEATURES", "CONVENTION_LEVELS", "SECTIONS", "CHAPTER"]
