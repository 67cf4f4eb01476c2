"""Chapter 16: the linear (Floquet) theory of omega_s,min against the full models.

Four computations, each cached under ``data/`` through
:func:`frontal.book.studies._cached`:

* ``linear_branches``: linear and nonlinear multipliers along the stride
  frequency at the benchmark, with the nonlinear cycle's sway amplitude;
* ``linear_convergence``: both sets of multipliers as the hip width (and
  with it the sway) goes to zero;
* ``linear_cohort_seed<seed>``: the linear omega_s,min of every model of the
  random cohort (Table I, chapter 7) beside its nonlinear omega_s,min;
* ``linear_scaling``: the linear omega_s,min on a grid of omega_n and l0,
  the test of eq. 5's omega_n + omega_p form that the cohort alone cannot
  give (its omega_n and omega_p are drawn together);
* ``linear_sway_cohort_seed<seed>``: the cohort's omega_s,min from the theory
  about the swaying reference (:mod:`frontal.analysis.linear_sway`), with
  every term, with none (the upright theory), each term alone and each term
  left out, beside the nonlinear omega_s,min;
* ``linear_sway_convergence``: the swaying theory's multipliers against the
  nonlinear ones as the hip width (and the sway) goes to zero.

All frequencies in rad/s, lengths in m, tilts in rad.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..analysis import linear as L
from ..analysis import linear_sway as LS
from ..analysis.sweeps import ENGINE_MODELS
from ..dynamics.params import BENCHMARK, ModelParams

MODELS = ("fixed_hip", "fixed_ankle")


def _mu_columns(prefix, mu, n=3) -> dict:
    out = {}
    for i in range(n):
        v = complex(mu[i]) if mu is not None and len(mu) > i else complex(math.nan, math.nan)
        out[f"{prefix}_mu{i}_re"] = v.real
        out[f"{prefix}_mu{i}_im"] = v.imag
        out[f"{prefix}_mu{i}_abs"] = abs(v)
    return out


def lateral_multiplier(mu):
    """The real multiplier of the lateral (tilt) mode: the real one of largest modulus
    (the vertical bounce gives the complex pair, the impact two zeros)."""
    if mu is None or len(mu) == 0:
        return complex(math.nan, math.nan)
    real = [m for m in mu if abs(m.imag) < 1e-9 and abs(m) > 1e-8]
    return complex(max(real, key=abs)) if real else complex(math.nan, math.nan)


def match_error(a, b) -> float:
    """Largest distance between two multiplier sets, paired nearest-first."""
    if a is None or b is None or len(a) == 0 or len(b) == 0:
        return math.nan
    b = list(b)
    err = 0.0
    for x in a:
        j = int(np.argmin([abs(x - y) for y in b]))
        err = max(err, abs(x - b.pop(j)))
    return float(err)


def compare_at(params: ModelParams, model: str, omega: float, guess=None):
    """Linear and nonlinear multipliers at one stride frequency, as one row.

    The nonlinear solve starts from ``guess`` (a section state) or from the
    upright gait; the row also carries the nonlinear cycle's sway amplitude.
    Returns ``(row, orbit)``.
    """
    from ..analysis.orbits import periodic_orbit

    lin = L.linear_multipliers(params, model, omega)
    if guess is None and lin.exists:
        z = lin.reference
        guess = [z[0], 0.0, z[1], 0.0, z[2]]
    orb = periodic_orbit(params, model, omega, guess=guess, describe_orbit=False)
    row = {"model": model, "omega": omega, "lin_status": lin.status,
           "lin_max": lin.max_multiplier, "lin_stable": lin.stable,
           "nl_status": orb.status, "nl_max": orb.max_multiplier, "nl_stable": orb.stable}
    row.update(_mu_columns("lin", lin.multipliers if lin.exists else None))
    row.update(_mu_columns("nl", orb.multipliers if orb.exists else None))
    lat_l, lat_n = lateral_multiplier(lin.multipliers), lateral_multiplier(orb.multipliers)
    row.update({"lin_lateral": lat_l.real, "nl_lateral": lat_n.real,
                "error": match_error(lin.multipliers, orb.multipliers) if orb.exists else math.nan,
                "lateral_error": abs(lat_l - lat_n) if orb.exists else math.nan,
                "sway": L.sway_amplitude(orb) if orb.exists else math.nan,
                "lin_t_ss": lin.durations.get("single_support", math.nan),
                "lin_t_ds": lin.durations.get("double_support", math.nan)})
    return row, orb


ABLATIONS = ("timing", "impact", "modulation", "coupling")


def branches(params: ModelParams = BENCHMARK, models=MODELS, omegas=None) -> pd.DataFrame:
    """Linear and nonlinear multipliers along a descending grid of stride frequencies.

    Each row also has the bounce's own multipliers (``vert_mu*``) and the
    largest linear multiplier with one term of the theory removed at a time
    (``abl_<term>_max``, see :func:`frontal.analysis.linear.linear_multipliers`).
    """
    omegas = list(np.arange(36.0, 7.9, -0.5)) if omegas is None else list(omegas)
    rows = []
    vert = {}
    for om in omegas:
        vert[om] = L.vertical_multipliers(params, float(om))[0]
    for m in models:
        guess = None
        for om in omegas:
            row, orb = compare_at(params, m, float(om), guess)
            guess = orb.state if orb.exists else None
            row.update(_mu_columns("vert", vert[om] if len(vert[om]) else None, 2))
            for a in ABLATIONS:
                r = L.linear_multipliers(params, m, float(om), ablate=(a,))
                row[f"abl_{a}_max"] = r.max_multiplier
            rows.append(row)
    return pd.DataFrame(rows)


def convergence(params: ModelParams = BENCHMARK, widths=None, models=MODELS,
                omega: float = 20.0) -> pd.DataFrame:
    """Linear against nonlinear multipliers as the hip width, and with it the sway, shrinks."""
    widths = [0.45, 0.3, 0.2, 0.1, 0.05, 0.025, 0.0125] if widths is None else list(widths)
    rows = []
    for m in models:
        for w in widths:
            row, _ = compare_at(params.replace(hip_width=w), m, omega)
            row["hip_width"] = w
            rows.append(row)
    return pd.DataFrame(rows)


def _warm_linear() -> None:
    """Load the linear theory's compiled code (see :func:`frontal.analysis.sweeps.warm_engines`)."""
    for model in ("fixed_hip", "fixed_ankle"):
        L.linear_multipliers(BENCHMARK, model, 20.0)
    L.vertical_multipliers(BENCHMARK, 20.0)


def _at_edge(rec) -> float:
    """Where a cohort row's nonlinear cycle is compared "at the edge": its lowest stable
    orbit (``omega_min_orbit``, within the edge's bracket on its stable side), since at a
    grazing edge located exactly the cycle is on the boundary of existing; the located edge
    itself where no orbit is recorded."""
    om = rec.get("omega_min_orbit", math.nan)
    om = float(om) if om is not None else math.nan
    return om if math.isfinite(om) else float(rec["omega_min"])


def _cohort_row(item) -> dict:
    """One cohort model: the linear omega_s,min and the comparison at the nonlinear edge."""
    params, model, omega_nl = item
    r = L.linear_min_stride_frequency(params, model)
    row = r.to_dict()
    # the bounce does not depend on the model: computed once, with the fixed-hip row
    row["omega_bounce"] = L.bounce_resonance(params, step=0.5) if model == "fixed_hip" \
        else math.nan
    row["bands_lin"] = ";".join(f"{a:.3f}-{b:.3f}" for a, b in r.bands)
    if r.edge_result is not None:
        row["t_ss_lin"] = r.edge_result.durations.get("single_support", math.nan)
        row["t_ds_lin"] = r.edge_result.durations.get("double_support", math.nan)
    if math.isfinite(omega_nl):
        c, _ = compare_at(params, model, omega_nl)
        row.update({"lin_max_at_nl_edge": c["lin_max"], "nl_max_at_nl_edge": c["nl_max"],
                    "lateral_error_at_nl_edge": c["lateral_error"],
                    "sway_at_nl_edge": c["sway"], "nl_lateral_at_nl_edge": c["nl_lateral"]})
    return row


def cohort(frame: pd.DataFrame, executor=None) -> pd.DataFrame:
    """Linear omega_s,min of every model of a random-cohort table (chapter 7's).

    ``frame`` is :func:`frontal.book.studies.random_study`'s table; its
    ``omega_min`` is the nonlinear value (lowest band) and
    ``omega_min_first_band``, where present, the first band's. Returns one row
    per (model, index) with both, the differences lowest-to-lowest
    (``difference``) and first-to-first (``difference_first_band``), and the
    linear band structure.
    """
    from ..analysis.sweeps import map_points

    fields = list(ModelParams.__dataclass_fields__)
    items, keep = [], []
    for rec in frame.to_dict("records"):
        p = ModelParams.from_dict({k: rec[k] for k in fields})
        items.append((p, rec["model"], _at_edge(rec)))
        keep.append({"model": rec["model"], "index": rec["index"], "omega_n": rec["omega_n"],
                     "omega_p": rec["omega_p"], "omega_pred": rec["omega_pred"],
                     "omega_nl": rec["omega_min"], "crossing_nl": rec["crossing"],
                     # the first band met on the way down (engines that report it)
                     "omega_nl_first_band": rec.get("omega_min_first_band", rec["omega_min"]),
                     "hip_width": rec["hip_width"], "leg_length": rec["leg_length"],
                     "mass": rec["mass"], "stiffness": rec["stiffness"]})
    out = map_points(_cohort_row, items, executor=executor, progress=False,
                     key=lambda it: (repr(it[0]), it[1]), warm=(*ENGINE_MODELS, _warm_linear))
    out = out.drop(columns=[c for c in out.columns if c in ("model",)], errors="ignore")
    df = pd.concat([pd.DataFrame(keep), out.reset_index(drop=True)], axis=1)
    bounce = df[df.model == "fixed_hip"].set_index("index").omega_bounce
    df["omega_bounce"] = df["index"].map(bounce)
    df["difference"] = df.omega_lin - df.omega_nl
    df["difference_first_band"] = df.omega_lin_first_band - df.omega_nl_first_band
    return df


def _scaling_row(item) -> dict:
    params, model = item
    r = L.linear_min_stride_frequency(params, model)
    bounce = L.bounce_resonance(params, step=0.5) if model == "fixed_hip" else math.nan
    return {"model": model, "omega_n": params.natural_frequency, "omega_bounce": bounce,
            "omega_p": params.pendulum_frequency, "leg_length": params.leg_length,
            "hip_width": params.hip_width, **r.to_dict()}


def scaling(base: ModelParams = BENCHMARK, omega_ns=None, leg_lengths=None, models=MODELS,
            width_ratio: float = 0.5, executor=None) -> pd.DataFrame:
    """Linear omega_s,min on an (omega_n, l0) grid, hip width ``width_ratio`` x l0.

    omega_n is set through the mass at the base stiffness, so k/m is the
    only change along omega_n; the hip width scales with the leg so that the
    geometry (and the tilt dynamics' shape) stays similar along l0.
    """
    from ..analysis.sweeps import map_points

    omega_ns = [8.0, 10.0, 12.0, 14.0, 16.0, 18.0, 20.0] if omega_ns is None else omega_ns
    leg_lengths = [0.7, 0.85, 1.0, 1.2] if leg_lengths is None else leg_lengths
    items = []
    for l0 in leg_lengths:
        for wn in omega_ns:
            p = base.replace(leg_length=l0, hip_width=width_ratio * l0)
            p = p.replace(mass=p.stiffness / wn ** 2)
            for m in models:
                items.append((p, m))
    out = map_points(_scaling_row, items, executor=executor, progress=False,
                     key=lambda it: (repr(it[0]), it[1]),
                     warm=(_warm_linear,)).reset_index(drop=True)
    fh = out[out.model == "fixed_hip"].set_index(["leg_length", "omega_n"]).omega_bounce
    out["omega_bounce"] = [fh.get((a, b), math.nan) for a, b in zip(out.leg_length, out.omega_n)]
    return out


# --------------------------------------------------------------------------
# cached studies (chapter 16)
# --------------------------------------------------------------------------
def branch_study(recompute=False, quick=False):
    """Linear vs nonlinear multipliers along omega_s at the benchmark."""
    from .studies import _cached

    omegas = [30.0, 24.0, 20.0, 17.0, 15.5] if quick else [float(x) for x in
                                                           np.arange(36.0, 7.9, -0.5)]
    p = {"params": BENCHMARK, "models": MODELS, "omegas": omegas, "steps": L.DEFAULT_STEPS}
    return _cached("linear_branches", p, lambda: branches(BENCHMARK, MODELS, omegas),
                   recompute, quick)


def convergence_study(recompute=False, quick=False):
    """Linear vs nonlinear multipliers as the sway goes to zero (hip width to zero)."""
    from .studies import _cached

    widths = [0.45, 0.1, 0.025] if quick else [0.45, 0.3, 0.2, 0.1, 0.05, 0.025, 0.0125]
    p = {"params": BENCHMARK, "models": MODELS, "widths": widths, "omega": 20.0,
         "steps": L.DEFAULT_STEPS}
    return _cached("linear_convergence", p, lambda: convergence(BENCHMARK, widths, MODELS, 20.0),
                   recompute, quick)


def cohort_study(n_models=50, seed=1, recompute=False, quick=False):
    """The random cohort's linear omega_s,min beside the nonlinear one (chapter 7's cohort,
    read from its cache)."""
    from .studies import _cached, random_study

    nl = random_study(n_models=n_models, seed=seed, recompute=False, quick=quick).frame
    p = {"n": n_models, "seed": seed, "steps": L.DEFAULT_STEPS,
         "nonlinear": {"models": list(nl.model), "omega_min": [float(x) for x in nl.omega_min]}}
    return _cached(f"linear_cohort_seed{seed}", p, lambda: cohort(nl), recompute, quick)


def scaling_study(recompute=False, quick=False):
    """Linear omega_s,min on an (omega_n, l0) grid (test of the omega_n + omega_p form)."""
    from .studies import _cached

    wns = [10.0, 16.0] if quick else [8.0, 10.0, 12.0, 14.0, 16.0, 18.0, 20.0]
    l0s = [0.8, 1.1] if quick else [0.7, 0.85, 1.0, 1.2]
    p = {"base": BENCHMARK, "omega_ns": wns, "leg_lengths": l0s, "models": MODELS,
         "width_ratio": 0.5, "steps": L.DEFAULT_STEPS}
    return _cached("linear_scaling", p, lambda: scaling(BENCHMARK, wns, l0s, MODELS, 0.5),
                   recompute, quick)


# --------------------------------------------------------------------------
# the theory about the swaying reference (chapter 16)
# --------------------------------------------------------------------------
def term_sets() -> dict:
    """Named sets of the swaying theory's terms: every one, none, each alone, each left out."""
    sets = {"all": LS.ALL_TERMS, "none": ()}
    for t in LS.ALL_TERMS:
        sets[f"only_{t}"] = (t,)
    for t in LS.ALL_TERMS:
        sets[f"without_{t}"] = tuple(x for x in LS.ALL_TERMS if x != t)
    return sets


def _warm_sway() -> None:
    """Load the swaying theory's compiled code before a pool forks."""
    for model in MODELS:
        LS.sway_multipliers(BENCHMARK, model, 20.0)


def _sway_row(item) -> dict:
    """One cohort model: the swaying theory's omega_s,min for every term set, and its
    lateral multiplier at the nonlinear edge (all terms)."""
    params, model, omega_nl, sets = item
    row = {}
    for name, terms in sets:
        r = L.linear_min_stride_frequency(params, model, terms=terms)
        row[f"omega_{name}"] = r.omega
        row[f"first_band_{name}"] = r.first_band_edge
        row[f"crossing_{name}"] = r.crossing
        row[f"n_bands_{name}"] = len(r.bands)
    if math.isfinite(omega_nl):
        r = LS.sway_multipliers(params, model, omega_nl)
        row["sway_lateral_at_nl_edge"] = lateral_multiplier(r.multipliers).real \
            if r.exists else math.nan
        row["theta_td_at_nl_edge"] = r.durations.get("theta_td", math.nan)
    return row


def sway_cohort(frame: pd.DataFrame, models=MODELS, sets=None, executor=None) -> pd.DataFrame:
    """omega_s,min of the swaying theory for every model of a random-cohort table.

    ``frame`` is :func:`frontal.book.studies.random_study`'s table. ``sets`` maps
    a name to the terms kept (default :func:`term_sets` for the fixed hip, every
    term and none for the fixed ankle). Returns one row per (model, index) with
    ``omega_nl`` (the nonlinear omega_s,min), ``omega_<set>``, ``crossing_<set>``,
    ``n_bands_<set>``, ``error_<set>`` = omega_<set> - omega_nl (lowest bands) and
    ``error_first_<set>`` (first bands met on the way down), in rad/s.
    """
    from ..analysis.sweeps import map_points

    fields = list(ModelParams.__dataclass_fields__)
    items, keep = [], []
    for rec in frame.to_dict("records"):
        if rec["model"] not in models:
            continue
        p = ModelParams.from_dict({k: rec[k] for k in fields})
        if sets is not None:
            chosen = sets
        elif rec["model"] == "fixed_hip":
            chosen = term_sets()
        else:
            chosen = {k: v for k, v in term_sets().items() if k in ("all", "none")}
        items.append((p, rec["model"], _at_edge(rec), tuple(chosen.items())))
        keep.append({"model": rec["model"], "index": rec["index"], "omega_n": rec["omega_n"],
                     "omega_nl": rec["omega_min"], "crossing_nl": rec["crossing"],
                     "omega_nl_first_band": rec.get("omega_min_first_band", rec["omega_min"]),
                     "hip_width": rec["hip_width"]})
    out = map_points(_sway_row, items, executor=executor, progress=False,
                     key=lambda it: (repr(it[0]), it[1]), warm=(_warm_sway,))
    df = pd.concat([pd.DataFrame(keep), out.reset_index(drop=True)], axis=1)
    for c in [c for c in out.columns if c.startswith("omega_")]:
        df[f"error_{c[len('omega_'):]}"] = df[c] - df.omega_nl
    for c in [c for c in out.columns if c.startswith("first_band_")]:
        df[f"error_first_{c[len('first_band_'):]}"] = df[c] - df.omega_nl_first_band
    return df


def sway_convergence(params: ModelParams = BENCHMARK, widths=None, models=MODELS,
                     omega: float = 20.0) -> pd.DataFrame:
    """Swaying and upright theories against the nonlinear multipliers as the hip width shrinks."""
    from ..analysis.orbits import periodic_orbit

    widths = [0.45, 0.3, 0.2, 0.1, 0.05, 0.025, 0.0125] if widths is None else list(widths)
    rows = []
    for m in models:
        for w in widths:
            p = params.replace(hip_width=w)
            up = L.linear_multipliers(p, m, omega)
            sw = LS.sway_multipliers(p, m, omega)
            z = sw.reference
            orb = periodic_orbit(p, m, omega, guess=list(z), describe_orbit=False)
            ok = orb.exists
            rows.append({"model": m, "hip_width": w, "omega": omega,
                         "sway": L.sway_amplitude(orb) if ok else math.nan,
                         "theta_td": sw.durations.get("theta_td", math.nan),
                         "error_upright": match_error(up.multipliers, orb.multipliers)
                         if ok else math.nan,
                         "error_sway": match_error(sw.multipliers, orb.multipliers)
                         if ok else math.nan,
                         "nl_lateral": lateral_multiplier(orb.multipliers).real,
                         "upright_lateral": lateral_multiplier(up.multipliers).real,
                         "sway_lateral": lateral_multiplier(sw.multipliers).real})
    return pd.DataFrame(rows)


def sway_cohort_study(n_models=50, seed=1, recompute=False, quick=False):
    """The random cohort's omega_s,min from the swaying theory, term by term."""
    from .studies import _cached, random_study

    nl = random_study(n_models=n_models, seed=seed, recompute=False, quick=quick).frame
    p = {"n": n_models, "seed": seed, "steps": L.DEFAULT_STEPS, "terms": list(LS.ALL_TERMS),
         "nonlinear": {"models": list(nl.model), "omega_min": [float(x) for x in nl.omega_min]}}
    return _cached(f"linear_sway_cohort_seed{seed}", p, lambda: sway_cohort(nl), recompute, quick)


def sway_convergence_study(recompute=False, quick=False):
    """Swaying vs upright theory against the nonlinear multipliers as the sway goes to zero."""
    from .studies import _cached

    widths = [0.45, 0.1, 0.025] if quick else [0.45, 0.3, 0.2, 0.1, 0.05, 0.025, 0.0125]
    p = {"params": BENCHMARK, "models": MODELS, "widths": widths, "omega": 20.0,
         "steps": L.DEFAULT_STEPS, "terms": list(LS.ALL_TERMS)}
    return _cached("linear_sway_convergence", p,
                   lambda: sway_convergence(BENCHMARK, widths, MODELS, 20.0), recompute, quick)
