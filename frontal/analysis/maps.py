"""Two-parameter stability maps: stride frequency x one model parameter.

Each column of the map (one value of the second parameter) is one task: the
cycle is followed down the stride-frequency axis by continuation (each solve
warm-started from the previous), so a column costs little more than its
orbits. Columns run through :func:`frontal.analysis.sweeps.map_points` (all cores, any
executor, progress bar, checkpoints).
"""
from __future__ import annotations

import functools
import math

import numpy as np
import pandas as pd

from ..dynamics import status as st
from .orbits import periodic_orbit
from ..dynamics.params import ModelParams

GRID_NAMES = ("natural_frequency",) + tuple(
    f for f in ModelParams.__dataclass_fields__ if f not in ("profile",))


def with_value(params: ModelParams, name: str, value: float) -> ModelParams:
    """``params`` with ``name`` set; ``natural_frequency`` changes the stiffness (mass kept)."""
    if name == "natural_frequency":
        return params.with_natural_frequency(value, keep="mass")
    return params.replace(**{name: value})


def _column(item, params, model, omegas, name, control):
    value = item
    p = with_value(params, name, value)
    rows = []
    guess = None
    for om in sorted(omegas, reverse=True):
        r = periodic_orbit(p, model, om, guess=guess, control=control)
        if not r.exists and guess is not None:
            # a fresh start (the column itself is the continuation: no second one per point)
            r = periodic_orbit(p, model, om, guess=None, control=control, continuation=False)
        rows.append({name: value, "omega": om, "max_multiplier": r.max_multiplier,
                     "stable": r.stable, "dominant": r.crossing if r.exists else "none",
                     "status": r.status, "reason": st.SHORT.get(r.status, str(r.status))})
        guess = r.state if r.exists else guess
    return {"value": value, "rows": rows}


def stability_map(params: ModelParams, model="fixed_hip", omegas=None, executor=None,
                  progress=True, checkpoint=None, control=None, **grid) -> pd.DataFrame:
    """Largest multiplier modulus over stride frequency x one parameter.

    Parameters
    ----------
    params : ModelParams
        The base parameters.
    model : str
    omegas : array_like
        Stride frequencies (rad/s).
    executor, progress, checkpoint
        As in :func:`frontal.analysis.sweeps.map_points`.
    control : dict, optional
        Active stance control.
    **grid
        Exactly one ``name=values``: a ModelParams field (``hip_width=...``) or
        ``natural_frequency=...`` (stiffness changed, mass kept; results depend
        on k/m only).

    Returns
    -------
    pandas.DataFrame
        Tidy: one row per (value, omega) with ``max_multiplier``, ``stable``,
        ``dominant`` (flip / fold / complex / none) and, where there is no
        walking cycle, ``reason``.
    """
    from .sweeps import map_points

    from ..dynamics import validation

    validation.model_params(params)
    m = validation.model(model)
    model = m.name
    m.default_gains(params, control)
    if len(grid) != 1:
        raise ValueError(f"give exactly one grid parameter, e.g. hip_width=[...], got {sorted(grid)}")
    (name, values), = grid.items()
    if name not in GRID_NAMES:
        raise ValueError(f"grid parameter must be one of {GRID_NAMES}, got {name!r}")
    if omegas is None:
        raise ValueError("omegas (rad/s) must be given")
    omegas = validation.finite_list("omegas", omegas, lo=0, lo_open=True)
    values = validation.finite_list(name, values)
    func = functools.partial(_column, params=params, model=model, omegas=omegas, name=name,
                             control=control)
    cols = map_points(func, values, executor=executor, progress=progress,
                      checkpoint=checkpoint, desc=f"{model} map",
                      meta={"params": params.to_dict(), "model": str(model),
                            "omegas": omegas, "name": name, "control": control})
    rows = []
    for value, c in zip(values, cols.to_dict("records")):
        ok = c.get("ok", True)
        if (ok is True or ok == 1) and isinstance(c.get("rows"), list):
            rows.extend(c["rows"])
        else:  # a failed column keeps its grid value and says why, one row per frequency
            rows.extend({name: value, "omega": om, "max_multiplier": math.nan,
                         "stable": False, "dominant": "none", "status": -1,
                         "reason": str(c.get("reason", "error"))} for om in omegas)
    df = pd.DataFrame(rows).sort_values([name, "omega"], ignore_index=True)
    df.attrs.update({"model": str(model), "grid": name})
    return df


@functools.cache
def stability_cmap():
    """Blues below |mu| = 1 (stable, never paler than a clear blue), greys to dark red above
    it, with a sharp step at 1 so that a barely stable cell is not taken for an unstable one."""
    from matplotlib.colors import ListedColormap
    import matplotlib as mpl

    lo = mpl.colormaps["Blues_r"](np.linspace(0.05, 0.6, 128))
    hi = mpl.colormaps["OrRd"](np.linspace(0.12, 0.9, 128))
    return ListedColormap(np.vstack([lo, hi]), name="stability")


def plot_map(df: pd.DataFrame, ax=None, vmax=1.5, predictors=True, params=None):
    """Colour by the largest multiplier modulus, its contour at 1, no-cycle regions hatched by reason."""
    import matplotlib.pyplot as plt
    from matplotlib.colors import TwoSlopeNorm

    ax = ax or plt.gca()
    name = df.attrs.get("grid") or [c for c in df.columns if c not in
                                    ("omega", "max_multiplier", "stable", "dominant",
                                     "status", "reason")][0]
    piv = df.pivot_table(index=name, columns="omega", values="max_multiplier")
    X, Y = np.meshgrid(piv.columns.values, piv.index.values)
    Z = np.clip(piv.values, 0, vmax)
    norm = TwoSlopeNorm(vmin=0.0, vcenter=1.0, vmax=vmax)
    pc = ax.pcolormesh(X, Y, np.ma.masked_invalid(Z), cmap=stability_cmap(), norm=norm,
                       shading="nearest")
    try:
        ax.contour(X, Y, np.nan_to_num(piv.values, nan=vmax), levels=[1.0], colors="k",
                   linewidths=1.2)
    except (ValueError, TypeError):
        pass
    lost = df[df.status != 0]
    markers = {"flight": "^", "no_orbit": "x", "early_touchdown": "s", "fall": "v",
               "leading_liftoff": "<", "negative_touchdown_force": ">", "no_liftoff": "D"}
    for reason, g in lost.groupby("reason"):
        ax.scatter(g.omega, g[name], marker=markers.get(reason, "."), s=10, c="0.35",
                   label=f"no cycle: {reason.replace('_', ' ')}")
    if predictors and params is not None:
        from . import predict

        vals = np.array(sorted(df[name].unique()))
        pred = [predict.min_stride_frequency(with_value(params, name, v)) for v in vals]
        ax.plot(pred, vals, "--", color="#2ca02c", lw=1.5,
                label=r"paper: $\omega_n+\omega_p$ (eq. 5)")
        if name == "hip_width":
            ax.axhline(predict.min_hip_width(params), color="m", ls=":", lw=1.5,
                       label=r"paper: $w_{\min}=4\sqrt{l_{eq}}/\omega_n$ (eq. 3)")
    ax.set_xlabel(r"stride frequency $\omega_s$ (rad/s)")
    ax.set_ylabel({"hip_width": r"hip width $w$ (m)",
                   "natural_frequency": r"natural frequency $\omega_n$ (rad/s)"}.get(name, name))
    ax.set_title(df.attrs.get("model", ""))
    plt.colorbar(pc, ax=ax, label=r"largest $|\mu|$ (blue: stable; black line: $|\mu|=1$)")
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2,
              frameon=False)
    return ax
