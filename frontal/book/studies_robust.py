"""Which verdicts of the claims ledger are robust (chapter "Why the paper and this
reproduction disagree", section on robust verdicts).

Each claim's verdict is recomputed under :data:`VARIANTS`: the integrator tolerance
tightened or loosened by a factor 10 from its default (rtol 1e-10), and each
single-convention change of chapter 11 (the swing fraction, the retraction profile,
the damping ratio, the extended model's swing-hip PD in double support, and the
first-band rule for ω_s,min). A verdict *holds* under a variant when the ledger's own
criterion, applied to the numbers computed under that variant, gives the same verdict
as the same computation under the baseline conventions.

Where the numbers come from:

* **C3, C4, C5** (:data:`INVERSE_CLAIMS`): the inverse reproduction
  (:func:`frontal.book.studies_why.inverse_study`) already has them under every
  convention change and both ω_s,min rules; only the two tolerances are solved here,
  with the inverse reproduction's own solves. C4 and C5 are the ledger's numbers;
  C3 uses one stiffness doubling per simple model (7 → 14 kN/m) instead of the whole
  stiffness sweep.
* **C10, C11, C12, C13** (:data:`ROBOT_CLAIMS`): the ledger's robots (the 50-model
  cohort of seed 1, the equal-ω_n robots, the ten fresh models of seed 2), solved here
  under each variant; the committed tables give the baseline and the first-band rule.
* **C14–C19** (:data:`COMPARE_CLAIMS`): the ledger's own comparison (five parameter
  sets, three models, passive and with the paper's stance PDs) and gain sweep, solved here
  under each variant. The committed tables give the baseline and (from the same searches)
  the first-band rule; the C18 tolerance study gives the controlled models of the
  comparison at both tolerances.
* **C1, C2, C6, C7, C8, C9** (:data:`SWEEP_CLAIMS`): the one-parameter sweeps and
  threshold bisections of chapters 3, 5 and 6 on a reduced design (:data:`SWEEP_DESIGN`:
  a subset of each sweep's own grid), solved here under each tolerance and convention
  change; the design's baseline is read from the committed sweep, and must give the
  ledger's verdict (:func:`design_check`; a claim whose design does not is shown as
  not tested, with the reason). The first-band rule reads the whole committed sweeps
  (every search reports both rules); it cannot change a threshold (the narrowest width
  with any stable cycle), so it is not counted for C7 and C8.

A variant that cannot change a claim's computation (the extended model's swing-hip PD
for a claim about the simple models, the first-band rule for a threshold) is not counted
for that claim.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from . import claims as C
from ..dynamics.params import BENCHMARK, ModelParams

VARIANTS = (
    ("rtol 1e-9", "tolerance", {"rtol": 1e-9}),
    ("rtol 1e-11", "tolerance", {"rtol": 1e-11}),
    ("swing fraction 0.3", "convention", {"params": {"swing_fraction": 0.3}}),
    ("swing fraction 0.5", "convention", {"params": {"swing_fraction": 0.5}}),
    ("sinusoid profile", "convention", {"params": {"profile": "sinusoid"}}),
    ("damping ratio 0.05", "convention", {"params": {"damping_ratio": 0.05}}),
    ("damping ratio 0.2", "convention", {"params": {"damping_ratio": 0.2}}),
    ("extended: swing PD on in double support", "convention",
     {"control": {"swing_pd_double_support": True}}),
    ("first-band rule", "rule", {"rule": "first"}),
)
"""(name, kind, change) of every variant: an integrator ``rtol`` (atol = rtol / 100),
:class:`~frontal.dynamics.params.ModelParams` changes, an extended-model ``control``
flag, or the ω_s,min ``rule``. The convention names are those of chapter 11's table."""

QUICK_VARIANTS = ("rtol 1e-9", "sinusoid profile", "first-band rule")
"""The variants of a quick run (the quick inverse reproduction has only the sinusoid)."""

INVERSE_CLAIMS = ("C3", "C4", "C5")
ROBOT_CLAIMS = ("C10", "C11", "C12", "C13")
COMPARE_CLAIMS = ("C14", "C15", "C16", "C17", "C18", "C19")
EXTENDED_CLAIMS = ("C15", "C18", "C19")
"""Claims whose numbers involve the extended model (the only ones an extended-model
control flag can change)."""

SWEEP_CLAIMS = ("C1", "C2", "C6", "C7", "C8", "C9")
THRESHOLD_CLAIMS = ("C7", "C8")
"""Claims about the threshold width (the narrowest width with any stable cycle), which the
ω_s,min rule cannot change."""

TESTED = INVERSE_CLAIMS + SWEEP_CLAIMS + ROBOT_CLAIMS + COMPARE_CLAIMS
NOT_TESTED = tuple(c for c in C.CLAIM_IDS if c not in TESTED)

LEDGER_COMPUTATION = ("C4", "C5", "C6") + ROBOT_CLAIMS + COMPARE_CLAIMS
"""Tested claims whose variants redo the ledger's own computation (C6: the reduced design
of the hip-width sweep is its whole fixed-ankle part, all that C6 reads); the others
(:data:`REDUCED_CLAIMS`) redo a part of it."""

REDUCED_CLAIMS = tuple(c for c in TESTED if c not in LEDGER_COMPUTATION)
"""Tested claims whose variants redo a reduced computation (:data:`BASIS`): C3 one
stiffness doubling per simple model, the other sweep claims a reduced design of their
sweep (:data:`SWEEP_DESIGN`)."""

SWEEP_GROUPS = {"mass": "C1", "inertia": "C2", "width": "C6", "threshold_models": "C7",
                "threshold": "C8", "leg": "C9"}
"""The committed sweep (:func:`sweep_frame`) each sweep claim's numbers come from."""

SWEEP_DESIGN = {
    "mass": {"mass": (50.0, 60.0, 70.0, 80.0, 90.0, 100.0)},
    "inertia": {"mass": (50.0, 75.0, 100.0)},
    "width": {"model": ("fixed_ankle",)},
    "threshold_models": {"omega_n": (8.0, 14.0, 20.0)},
    "threshold": {"leg_length": (0.7, 0.95, 1.2), "omega_n": (10.0, 14.0, 20.0)},
    "leg": {"leg_length": (0.7, 0.85, 1.0, 1.2)},
}
"""The reduced design of each sweep under the tolerance and convention variants: the rows
of the committed sweep whose columns take these values (every curve and model otherwise).
A quick run takes the quick sweeps whole."""

BASIS = {
    "C3": "one doubling 7 → 14 kN/m per simple model (fixed hip w = 0.54 m, fixed ankle "
          "w = 0.36 m), not the whole stiffness sweep",
    "C5": "the ledger's computation (the four widths at ω_n = 14 rad/s)",
    "C10": "the ledger's computation (the 50-model cohort of seed 1, fixed hip)",
    "C11": "the ledger's computation (the equal-ω_n robots, both simple models)",
    "C12": "the ledger's computation (the 50-model cohort of seed 1, fixed hip)",
    "C13": "the ledger's computation (the ten fresh models of seed 2, fixed hip)",
    "C1": "the mass sweep at m = 50, 60, …, 100 kg (6 of its 11 masses), all nine curves; "
          "the first-band rule from the whole sweep",
    "C2": "the inertia sweep at m = 50, 75 and 100 kg (3 of its 11 masses), all six curves; "
          "the first-band rule from the whole sweep",
    "C4": "the ledger's computation (the four widths at ω_n = 11 rad/s)",
    "C6": "the ledger's computation (the whole fixed-ankle hip-width sweep, 19 widths at "
          "ω_n = 11 and 14 rad/s)",
    "C7": "the threshold bisections at ω_n = 8, 14 and 20 rad/s (3 of 5), both simple "
          "models, l0 = 0.9 m",
    "C8": "the fixed-hip threshold bisections at l0 = 0.7, 0.95, 1.2 m and ω_n = 10, 14, "
          "20 rad/s (9 of the 35 combinations)",
    "C9": "the leg-length sweep at l0 = 0.7, 0.85, 1.0, 1.2 m (4 of its 11 lengths), all "
          "nine curves; the first-band rule from the whole sweep",
    **{c: "the ledger's computation (five sets, three models, passive and with stance PD)"
       for c in COMPARE_CLAIMS if c != "C19"},
    "C19": "the ledger's computation (the gain sweep at the benchmark set, three models)",
}
"""What each tested claim's verdict is computed from under the variants."""

_INVERSE_TASKS = ("width_", "k_")
"""The inverse reproduction's solves that the inverse claims need (no thresholds)."""


def variants(quick=False) -> list:
    """The variants of a full or quick run."""
    return [v for v in VARIANTS if not quick or v[0] in QUICK_VARIANTS]


def _changes(spec) -> dict:
    return dict(spec.get("params", {}))


def _inverse_set(spec) -> str:
    """The inverse reproduction's name of a convention change."""
    from .studies_why import _set_name

    return _set_name(_changes(spec))


# ---------------------------------------------------------------------------
# the solves
# ---------------------------------------------------------------------------
def _tol(rtol) -> dict:
    return {"rtol": rtol, "atol": rtol * 1e-2} if rtol else {}


def _compare_point(item) -> dict:
    """One search of the comparison under a variant (the columns of the comparison table)."""
    from ..analysis.search import min_stride_frequency
    from .studies_extended import ACTIVE_CONTROL, PARAM_SETS

    _, variant, name, model, active, changes, flags, rtol = item
    params = PARAM_SETS[name].replace(**changes)
    control = ACTIVE_CONTROL[model] if active else None
    if flags:  # the extended model's control flags (only the extended model takes them)
        control = {"active": bool(active), **flags}
    r = min_stride_frequency(params, model, control=control, **_tol(rtol))
    bands = r.bands
    return {"group": "compare", "variant": variant, "name": name, "model": model,
            "active": bool(active),
            "omega_min": bands[-1].omega_low if bands else math.nan,
            "omega_min_first": bands[0].omega_low if bands else math.nan,
            "edge_kind": bands[-1].lower.kind if bands else "", "n_bands": len(bands),
            "found": bool(r.found)}


def _gains_point(item) -> dict:
    """One search of the gain sweep (benchmark set) under a variant."""
    from ..analysis.search import min_stride_frequency
    from .studies_compare import gain_control

    _, variant, name, model, factor, changes, flags, rtol = item
    control = {**gain_control(model, factor), **flags}
    r = min_stride_frequency(BENCHMARK.replace(**changes), model, control=control, **_tol(rtol))
    d = r.to_dict()
    return {"group": "gains", "variant": variant, "name": name, "model": model,
            "active": True, "factor": factor, "omega_min": r.omega,
            "omega_min_first": d.get("omega_min_first_band", r.omega),
            "edge_kind": d.get("edge_kind", r.crossing), "n_bands": r.n_bands,
            "found": bool(r.found)}


def _inverse_point(item) -> dict:
    """One of the inverse reproduction's solves at a tolerance."""
    from .studies_why import _solve_task

    _, variant, name, kind, model, params, extra = item
    r = _solve_task((variant, name, kind, model, params, extra))
    return {"group": "inverse", "variant": variant, "name": name, "model": model,
            "active": "control" in extra, "omega_min": r.get("value", math.nan),
            "omega_min_first": r.get("first", math.nan), "edge_kind": r.get("edge", ""),
            "n_bands": math.nan}


def _robot_point(item) -> dict:
    """One robot of a committed cohort under a variant; a band reaching the scan's end is no
    edge (as in the cohort's own table)."""
    from ..analysis.search import min_stride_frequency

    group, variant, name, model, params, rtol, resolution = item
    r = min_stride_frequency(params, model, resolution=resolution, **_tol(rtol))
    d = r.to_dict()
    edge = r.crossing != "none"
    return {"group": group, "variant": variant, "name": name, "model": model,
            "active": False, "omega_min": r.omega if edge else math.nan,
            "omega_min_first": d.get("omega_min_first_band", r.omega) if edge else math.nan,
            "edge_kind": d.get("edge_kind", r.crossing), "n_bands": r.n_bands,
            "found": bool(r.found)}


def _threshold_point(item) -> dict:
    """One threshold bisection of a committed threshold table under a variant."""
    from ..analysis.search import min_hip_width

    group, variant, name, model, params, rtol, (lo, hi, resolution) = item
    w = min_hip_width(params, model, lo=lo, hi=hi, resolution=resolution, **_tol(rtol))
    return {"group": group, "variant": variant, "name": name, "model": model,
            "active": False, "w_min": w}


ROBOT_GROUPS = ("fresh", "cohort", "same")
"""The committed robot tables the study searches again (:func:`robot_frame`)."""

ROBOT_RESOLUTION = {"fresh": 0.01, "cohort": 0.01, "same": 1e-3}
"""The search resolution (rad/s) each robot table was computed with."""

SWEEP_RESOLUTION = {"mass": 0.01, "inertia": 0.01, "width": 1e-4, "leg": 0.01}
"""The search resolution (rad/s) each committed sweep was computed with."""

THRESHOLD_GROUPS = ("threshold", "threshold_models")

_POINTS = {"compare": _compare_point, "gains": _gains_point, "inverse": _inverse_point,
           **{g: _robot_point for g in ROBOT_GROUPS + tuple(SWEEP_RESOLUTION)},
           **{g: _threshold_point for g in THRESHOLD_GROUPS}}


def _point(item) -> dict:
    return _POINTS[item[0]](item)


def robot_frame(group: str, quick=False) -> pd.DataFrame:
    """A committed table of robots as its chapter reads it, one row per search with a
    ``name`` (``"<group>_<i>"``): ``fresh`` (chapter 8's fresh models, seed 2, fixed hip),
    ``cohort`` (chapter 7's 50 random models, seed 1, fixed hip), ``same`` (chapter 7's
    equal-ω_n robots, both simple models)."""
    from .studies import random_study, same_omega_study
    from .studies_why import FRESH_COHORT

    if group == "fresh":
        size = FRESH_COHORT["quick" if quick else "full"]
        df = random_study(n_models=size, seed=2, quick=quick).frame
        df = df[df.model == "fixed_hip"].sort_values("index")
        names = [f"fresh_{int(i)}" for i in df["index"]]
    elif group == "cohort":
        df = random_study(n_models=6 if quick else 50, seed=1, quick=quick).frame
        df = df[df.model == "fixed_hip"].sort_values("index")
        names = [f"cohort_{int(i)}" for i in df["index"]]
    elif group == "same":
        df = same_omega_study(quick=quick).frame
        df = df.sort_values(["model", "omega_n_target", "mass"], kind="stable")
        names = [f"same_{i}" for i in range(len(df))]
    else:
        raise ValueError(f"group must be one of {ROBOT_GROUPS}, got {group!r}")
    return df.assign(name=names).reset_index(drop=True)


def sweep_frame(group: str, quick=False, design=True) -> pd.DataFrame:
    """A committed sweep of chapters 3, 5 and 6 as its chapter reads it, one row per search
    or bisection with a ``name`` (``"<group>_<i>"``, ``i`` its row in the committed table):
    ``mass``, ``inertia`` (chapter 3), ``width``, ``threshold``, ``threshold_models``
    (chapter 5), ``leg`` (chapter 6). With ``design`` only the rows of
    :data:`SWEEP_DESIGN` (a quick run: the quick sweep whole)."""
    from .studies import hip_width_study, leg_length_study, mass_study

    if group in ("mass", "inertia"):
        df = mass_study(quick=quick)[group].frame
    elif group in ("width", "threshold", "threshold_models"):
        df = hip_width_study(quick=quick)[{"width": "sweep", "threshold": "thresholds",
                                           "threshold_models": "thresholds_models"}[group]].frame
    elif group == "leg":
        df = leg_length_study(quick=quick)["leg_length"].frame
    else:
        raise ValueError(f"group must be one of {tuple(SWEEP_GROUPS)}, got {group!r}")
    df = df.reset_index(drop=True)
    df = df.assign(name=[f"{group}_{i}" for i in range(len(df))])
    if design and not quick:
        keep = np.ones(len(df), bool)
        for col, values in SWEEP_DESIGN[group].items():
            if isinstance(values[0], str):
                keep &= df[col].isin(values).to_numpy()
            else:
                keep &= np.isclose(df[col].to_numpy(float)[:, None],
                                   np.asarray(values, float)[None, :]).any(axis=1)
        df = df[keep].reset_index(drop=True)
    return df


def _threshold_params(row, changes) -> ModelParams:
    """A threshold row's robot, built as chapter 5 builds it (ω_n through the mass at the
    base stiffness), under a convention change."""
    return (BENCHMARK.replace(**changes).replace(leg_length=float(row["leg_length"]))
            .with_natural_frequency(float(row["omega_n"]), keep="stiffness"))


def fresh_frame(quick=False) -> pd.DataFrame:
    """:func:`robot_frame` ``("fresh")``."""
    return robot_frame("fresh", quick)


def _params(row) -> ModelParams:
    return ModelParams.from_dict({k: row[k] for k in ModelParams.__dataclass_fields__})


def items(quick=False) -> list:
    """Every solve of the study: ``("compare", variant, set, model, active, changes, flags,
    rtol)``, ``("gains", variant, name, model, factor, changes, flags, rtol)``,
    ``("inverse", variant, task, kind, model, params, extra)`` or ``(group, variant, name,
    model, params, rtol, resolution)`` for a robot group or a sweep, ``(group, variant,
    name, model, params, rtol, (lo, hi, resolution))`` for a threshold bisection."""
    from .studies_compare import GAIN_FACTORS, _sets
    from .studies_extended import MODELS
    from .studies_why import _tasks

    from .studies import THRESHOLD_HI

    out = []
    sets = list(_sets(quick))
    robots = sweeps = None
    factors = (1.0, 4.0) if quick else GAIN_FACTORS
    gain_models = ("fixed_hip", "fixed_ankle") if quick else MODELS
    for name, kind, spec in variants(quick):
        if kind == "rule":
            continue  # every search reports both rules
        rtol = spec.get("rtol")
        flags = spec.get("control", {})
        ch = _changes(spec)
        models = ("extended",) if flags else MODELS
        for s in sets:
            for m in models:
                for active in (False, True):
                    if rtol and active:
                        continue  # the C18 tolerance study has the controlled models
                    out.append(("compare", name, s, m, active, ch, flags, rtol))
        for m in gain_models:
            if flags and m != "extended":
                continue
            for f in factors:
                out.append(("gains", name, f"gains_{m}_{f:g}", m, f, ch, flags, rtol))
        if flags:
            continue  # the rest are simple models
        if robots is None:
            robots = {g: robot_frame(g, quick) for g in ROBOT_GROUPS}
        for g, df in robots.items():
            for r in df.to_dict("records"):
                out.append((g, name, r["name"], r["model"], _params(r).replace(**ch), rtol,
                            ROBOT_RESOLUTION[g]))
        if sweeps is None:
            sweeps = {g: sweep_frame(g, quick) for g in SWEEP_GROUPS}
        for g, df in sweeps.items():
            for r in df.to_dict("records"):
                if g in THRESHOLD_GROUPS:
                    hi = THRESHOLD_HI[r["model"]]
                    out.append((g, name, r["name"], r["model"], _threshold_params(r, ch), rtol,
                                (0.01, hi, 1e-3)))
                else:
                    out.append((g, name, r["name"], r["model"], _params(r).replace(**ch), rtol,
                                SWEEP_RESOLUTION[g]))
        if rtol:  # the inverse reproduction's solves at this tolerance
            for t in _tasks({}, [], with_extended=False,
                            omega_ns=(11.0,) if quick else (11.0, 14.0)):
                if t[0].startswith(_INVERSE_TASKS):
                    extra = {**t[4], **_tol(rtol)}
                    out.append(("inverse", name) + t[:4] + (extra,))
    return out


def item_key(it) -> tuple:
    """``(group, variant, name, model, active)`` of an item, as in the study's rows."""
    if it[0] == "compare":
        return it[:5]
    if it[0] == "inverse":
        return (it[0], it[1], it[2], it[4], "control" in it[6])
    if it[0] == "gains":
        return (it[0], it[1], it[2], it[3], True)
    return (it[0], it[1], it[2], it[3], False)


def robustness_study(recompute=False, quick=False, executor=None):
    """The solves the robustness column needs beyond the committed studies (see the module
    docstring): one row per search with ``group`` (``compare``, ``gains``, ``inverse``,
    ``fresh``, ``cohort``, ``same``), ``variant``, ``name`` (parameter set, task or robot),
    ``model``, ``active``, ``omega_min`` (lowest band), ``omega_min_first`` (first band
    from above), ``edge_kind``, ``n_bands`` and (gain sweep) ``factor``, ``found``.
    :func:`verdict_table` turns it into verdicts."""
    from .studies import THRESHOLD_HI, _cached
    from .studies_compare import GAIN_FACTORS, _sets
    from .studies_why import FRESH_COHORT
    from ..analysis.sweeps import map_points

    def compute():
        its = items(quick)
        out = map_points(_point, its, executor=executor, progress=False, key=item_key)
        return out.drop(columns=[c for c in ("ok", "time_s", "error") if c in out])

    p = {"variants": [[n, k, s] for n, k, s in variants(quick)], "sets": list(_sets(quick)),
         "gain_factors": [1.0, 4.0] if quick else list(GAIN_FACTORS),
         "inverse_tasks": list(_INVERSE_TASKS),
         "robots": {"fresh": {"seed": 2, "n": FRESH_COHORT["quick" if quick else "full"]},
                    "cohort": {"seed": 1, "n": 6 if quick else 50}, "same": "chapter 7"},
         "resolution": ROBOT_RESOLUTION,
         "omega_ns": [11.0] if quick else [11.0, 14.0], "atol": "rtol / 100",
         "sweeps": {g: "quick sweep" if quick else {c: list(v) for c, v in d.items()}
                    for g, d in SWEEP_DESIGN.items()},
         "sweep_resolution": SWEEP_RESOLUTION,
         "threshold_bracket": {"lo": 0.01, "hi": THRESHOLD_HI, "resolution": 1e-3}}
    return _cached("robustness", p, compute, recompute, quick)


# ---------------------------------------------------------------------------
# from numbers to verdicts (the ledger's criteria)
# ---------------------------------------------------------------------------
def inverse_verdicts(nums: dict) -> dict:
    """``{claim: ledger row}`` of C3, C4 and C5 from the inverse reproduction's claim
    numbers (:func:`frontal.book.studies_why.claim_numbers`), by the ledger's criteria."""
    get = lambda k: nums.get(k, math.nan)  # noqa: E731
    d = pd.DataFrame([{"model": "fixed_hip", "hip_width": 0.54, "rise_pct": get("C3_fixed_hip")},
                      {"model": "fixed_ankle", "hip_width": 0.36,
                       "rise_pct": get("C3_fixed_ankle")}])
    sens = pd.DataFrame([{"model": "fixed_hip", "omega_n": wn, "w_from": w, "rise_pct": get(f)}
                         for wn, cid in ((11.0, "C4"), (14.0, "C5"))
                         for w, f in ((0.36, f"{cid}_narrow"), (0.54, f"{cid}_wide"))])
    rows = [C.assess_doubling(d), *C.assess_width_sensitivity(sens)]
    return {r["id"]: r for r in rows}


def robot_verdicts(robots: dict) -> dict:
    """``{claim: ledger row}`` of C10–C13 from the robot tables (``{"fresh": ..., "cohort":
    ..., "same": ...}``, each with ``omega_min`` in rad/s), by the ledger's criteria and
    fits (chapters 7 and 8); a missing table gives no rows."""
    from .regression import fit
    from .studies import derived_columns

    out = {}
    if robots.get("cohort") is not None:
        g = derived_columns(robots["cohort"].drop(columns=["omega_hat"], errors="ignore"))
        f = fit(g.omega_n, g.omega_min)
        b = f.band()
        hw = float(((b.pi_high - b.pi_low) / 2).mean())
        out["C10"] = C.assess_natural_frequency(f, hw, "fixed hip")
        out["C12"] = C.assess_dimensionless(fit(np.sqrt(g.k_hat), g.omega_hat))
    if robots.get("same") is not None:
        out["C11"] = C.assess_same_omega(robots["same"])
    if robots.get("fresh") is not None:
        fr = robots["fresh"]
        out["C13"] = C.assess_validation(fr.omega_pred - fr.omega_min)
    return out


def threshold_fit_row(thr: pd.DataFrame) -> dict:
    """C8's ledger row from a threshold table (columns ``omega_n``, ``w_min``, ``l_eq``,
    ``w_min_eq3``): the OLS of √l_eq/ρ_min on ω_n over the finite thresholds, as chapter 5
    fits it."""
    _, f, err = C.threshold_fit(thr)
    return C.assess_threshold_fit(f, float(err.abs().max()))


def sweep_verdicts(sweeps: dict) -> dict:
    """``{claim: ledger row}`` of C1, C2, C6–C9 from the sweep tables (``{"mass": ...,
    "inertia": ..., "width": ..., "threshold_models": ..., "threshold": ..., "leg": ...}``,
    see :func:`sweep_frame`), by the ledger's criteria; a missing table gives no row."""
    assess = {"mass": C.assess_mass, "inertia": C.assess_inertia,
              "width": C.assess_fixed_ankle_width, "threshold_models": C.assess_threshold_order,
              "threshold": threshold_fit_row, "leg": C.assess_leg_length}
    return {SWEEP_GROUPS[g]: assess[g](df) for g, df in sweeps.items()
            if g in assess and df is not None}


def design_check(base: dict, quick=False) -> dict:
    """``{claim: (ledger's verdict, the reduced design's verdict)}`` under the baseline
    conventions, both from the committed sweeps (``base``: :func:`baseline_tables`)."""
    led = sweep_verdicts({g: base[g] for g in SWEEP_GROUPS})
    des = sweep_verdicts({g: _design(base[g], quick, g) for g in SWEEP_GROUPS})
    return {c: (led[c]["verdict"], des[c]["verdict"]) for c in SWEEP_CLAIMS}


def _design(df: pd.DataFrame, quick, group) -> pd.DataFrame:
    """The rows of a whole committed sweep (named as :func:`sweep_frame`) in the design."""
    names = set(sweep_frame(group, quick).name)
    return df[df.name.isin(names)].reset_index(drop=True)


def compare_verdicts(passive: pd.DataFrame, active: pd.DataFrame,
                     gains: pd.DataFrame | None = None) -> dict:
    """``{claim: ledger row}`` of C14–C18 (and C19 with ``gains``) from a passive and an
    active comparison (columns ``set``, ``model``, ``omega_min``) and a gain sweep (columns
    ``model``, ``factor``, ``omega_min``, ``found``), by the ledger's criteria."""
    from .studies_compare import assess_active, assess_passive

    rows = assess_passive(passive) + assess_active(passive, active, gains)
    return {r["id"]: r for r in rows}


def _inverse_numbers(inverse: pd.DataFrame, set_name: str, rule: str) -> dict | None:
    from .studies_why import BASE_EXT

    g = inverse[(inverse.set == set_name) & (inverse.rule == rule)
                & (inverse.extended == BASE_EXT)]
    if not len(g):
        return None
    return dict(zip(g.feature, pd.to_numeric(g.value, errors="coerce")))


def _solved_numbers(solves: pd.DataFrame, variant: str) -> dict | None:
    """The inverse claim numbers from this study's solves of one tolerance variant."""
    from .studies_why import claim_numbers

    g = solves[(solves.group == "inverse") & (solves.variant == variant)]
    if not len(g):
        return None
    return claim_numbers(dict(zip(g.name, g.omega_min.astype(float))), [], "lowest")


def _frame(rows: pd.DataFrame) -> pd.DataFrame:
    return rows.rename(columns={"name": "set"})[["set", "model", "omega_min"]]


def _first(df: pd.DataFrame, column="omega_min_first_band") -> pd.DataFrame:
    """A committed table under the first-band rule (no value where the lowest band has none)."""
    return df.assign(omega_min=df[column].where(np.isfinite(df.omega_min.astype(float))))


def _replaced(base: pd.DataFrame, solves: pd.DataFrame, group: str, variant: str,
              column="omega_min"):
    """The rows of ``base`` that this study solved for ``group`` under ``variant`` (matched
    by ``name``), with ``column`` from those solves, or None when there are none."""
    g = solves[(solves.group == group) & (solves.variant == variant)]
    if not len(g):
        return None
    v = dict(zip(g.name, g[column].astype(float)))
    base = base[base.name.isin(v)]
    return base.assign(**{column: base.name.map(v)}).reset_index(drop=True)


def _gains_frame(solves, variant, base_gains, extended_only=False):
    g = solves[(solves.group == "gains") & (solves.variant == variant)]
    if not len(g):
        return None
    g = g[["model", "factor", "omega_min", "found"]]
    if extended_only:
        g = pd.concat([base_gains[base_gains.model != "extended"][list(g.columns)], g],
                      ignore_index=True)
    return g


def baseline_tables(quick=False) -> dict:
    """The committed tables the column compares with (computed where missing): the inverse
    reproduction, the comparisons, the C18 tolerance study, the gain sweep, the robots and
    the whole sweeps of chapters 3, 5 and 6 (:func:`sweep_frame`)."""
    from .studies_compare import c18_tolerance_study, comparison_study, gain_study
    from .studies_why import inverse_study

    return {"inverse": inverse_study(quick=quick).frame,
            "passive": comparison_study(active=False, quick=quick).frame,
            "active": comparison_study(active=True, quick=quick).frame,
            "c18": c18_tolerance_study(quick=quick).frame,
            "gains": gain_study(quick=quick).frame,
            **{g: robot_frame(g, quick) for g in ROBOT_GROUPS},
            **{g: sweep_frame(g, quick, design=False) for g in SWEEP_GROUPS}}


def verdict_table(solves: pd.DataFrame, base: dict, quick=False) -> pd.DataFrame:
    """One row per (tested claim, variant that can change it): ``claim``, ``variant``,
    ``kind``, ``verdict`` under the variant, ``baseline`` (the ledger's computation under
    the baseline conventions), ``design_baseline`` (the computation the variant redoes, under
    the baseline conventions: a sweep claim's reduced design, else the same as
    ``baseline``), ``holds`` (all three equal), ``ours`` (the claim's number under the
    variant), ``baseline_ours``, ``design_ours`` and ``basis``. A variant whose numbers are
    missing has ``verdict`` "not computed" and ``holds`` False.

    ``solves``: :func:`robustness_study`'s table; ``base``: :func:`baseline_tables`.
    """
    from .studies_compare import first_band_frame

    inverse, passive, active = base["inverse"], base["passive"], base["active"]
    gains, c18 = base["gains"], base["c18"]
    robots = {g: base[g] for g in ROBOT_GROUPS}
    base_inv = _inverse_numbers(inverse, "baseline", "lowest")
    sweeps = {g: base[g] for g in SWEEP_GROUPS}
    ref = {**(inverse_verdicts(base_inv) if base_inv is not None else {}),
           **robot_verdicts(robots), **compare_verdicts(passive, active, gains),
           **sweep_verdicts(sweeps)}
    # the reduced design under the baseline conventions (what its variants are compared with)
    design = sweep_verdicts({g: _design(df, quick, g) for g, df in sweeps.items()})
    out = []
    for name, kind, spec in variants(quick):
        flags = spec.get("control")
        got = {}
        if not flags:  # the simple-model claims
            if kind == "rule":
                nums = _inverse_numbers(inverse, "baseline", "first")
                rb = {g: _first(df) for g, df in robots.items()}
            elif kind == "tolerance":
                nums = _solved_numbers(solves, name)
                rb = {g: _replaced(df, solves, g, name) for g, df in robots.items()}
            else:
                nums = _inverse_numbers(inverse, _inverse_set(spec), "lowest")
                rb = {g: _replaced(df, solves, g, name) for g, df in robots.items()}
            got.update(inverse_verdicts(nums) if nums is not None else {})
            got.update(robot_verdicts(rb))
            if kind == "rule":  # the whole committed sweeps (thresholds have no rule)
                sw = {g: _first(df) for g, df in sweeps.items() if g not in THRESHOLD_GROUPS}
            else:
                sw = {g: _replaced(df, solves, g, name,
                                   "w_min" if g in THRESHOLD_GROUPS else "omega_min")
                      for g, df in sweeps.items()}
            got.update(sweep_verdicts(sw))
        g = solves[(solves.group == "compare") & (solves.variant == name)]
        if kind == "rule":
            pv, av = first_band_frame(passive), first_band_frame(active)
            gv = gains.assign(omega_min=gains.omega_min_first_band)
        elif kind == "tolerance":
            ct = c18[np.isclose(c18.rtol.astype(float), spec["rtol"])]
            pv, av = _frame(g[~g.active.astype(bool)]), ct[["set", "model", "omega_min"]]
            gv = _gains_frame(solves, name, gains)
        elif flags:  # extended rows only; the simple models as at the baseline
            ext = g[g.model == "extended"]
            keep = ["set", "model", "omega_min"]
            pv = pd.concat([passive[passive.model != "extended"][keep],
                            _frame(ext[~ext.active.astype(bool)])], ignore_index=True)
            av = pd.concat([active[active.model != "extended"][keep],
                            _frame(ext[ext.active.astype(bool)])], ignore_index=True)
            gv = _gains_frame(solves, name, gains, extended_only=True)
            if not len(ext):
                pv = None
        else:
            pv, av = _frame(g[~g.active.astype(bool)]), _frame(g[g.active.astype(bool)])
            gv = _gains_frame(solves, name, gains)
        if pv is not None and len(pv) and len(av):
            got.update(compare_verdicts(pv, av, gv))
        for cid in TESTED:
            if flags and cid not in EXTENDED_CLAIMS:
                continue  # a flag of the extended model cannot change this claim
            if kind == "rule" and cid in THRESHOLD_CLAIMS:
                continue  # nor can the ω_s,min rule change a threshold
            reduced = cid in SWEEP_CLAIMS and kind != "rule"
            out.append(_row(cid, name, kind, got.get(cid), ref.get(cid),
                            design.get(cid) if reduced else ref.get(cid)))
    order = {c: i for i, c in enumerate(C.CLAIM_IDS)}
    df = pd.DataFrame(out)
    return (df.assign(_o=df.claim.map(order)).sort_values("_o", kind="stable")
            .drop(columns="_o").reset_index(drop=True))


def _row(cid, variant, kind, got, base, design) -> dict:
    b = base["verdict"] if base else "not computed"
    d = design["verdict"] if design else "not computed"
    v = got["verdict"] if got else "not computed"
    return {"claim": cid, "variant": variant, "kind": kind, "verdict": v, "baseline": b,
            "design_baseline": d, "holds": bool(got and base and design and v == d == b),
            "ours": got["ours"] if got else "", "baseline_ours": base["ours"] if base else "",
            "design_ours": design["ours"] if design else "", "basis": BASIS[cid]}


def robustness_table(quick=False) -> pd.DataFrame:
    """:func:`verdict_table` from the cached studies (computed where missing)."""
    return verdict_table(robustness_study(quick=quick).frame, baseline_tables(quick), quick)


__all__ = ["VARIANTS", "INVERSE_CLAIMS", "ROBOT_CLAIMS", "COMPARE_CLAIMS", "SWEEP_CLAIMS",
           "THRESHOLD_CLAIMS", "NOT_TESTED", "LEDGER_COMPUTATION", "REDUCED_CLAIMS", "SWEEP_DESIGN", "sweep_frame", "sweep_verdicts", "design_check",
           "threshold_fit_row",
           "robustness_study", "verdict_table", "robustness_table", "baseline_tables",
           "inverse_verdicts", "robot_verdicts", "compare_verdicts", "robot_frame", "items"]
