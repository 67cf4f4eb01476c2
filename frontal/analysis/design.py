"""Choosing a stride frequency: the stable band and its margins, per model.

The stability margin of a cycle is 1 - max|mu|. The *recommended band* is the
part of the stable band where the margin is at least half of the best margin
found in the band (a plain, stated rule; the book shows the margin curve so a
reader can apply their own).
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from . import predict
from ..dynamics.models import MODEL_NAMES, get_model
from ..dynamics.params import ModelParams
from .search import min_stride_frequency

MODEL_GAINS = {"fixed_hip": 150.0, "fixed_ankle": 300.0, "extended": None}


def band_summary(params: ModelParams, model: str, control=None, fraction=0.5, **kw) -> dict:
    """omega_min, prediction, upper edge, margins and recommended band for one model."""
    r = min_stride_frequency(params, model, control=control, **kw)
    pred = predict.min_stride_frequency(params)
    row = {"model": model, "omega_min": r.omega, "prediction": pred,
           "difference_pct": 100 * (r.omega - pred) / pred if r.found else math.nan,
           "upper_edge": r.upper_edge, "crossing": r.crossing,
           "margin_min": math.nan, "margin_max": math.nan, "omega_best": math.nan,
           "recommended_low": math.nan, "recommended_high": math.nan}
    if r.found:
        b = r.branch[r.branch.stable].sort_values("omega")
        top = r.upper_edge if math.isfinite(r.upper_edge) else np.inf
        b = b[(b.omega >= r.omega - 1e-9) & (b.omega <= top + 1e-9)]
        margin = 1.0 - b.max_multiplier.to_numpy()
        if len(b):
            best = float(margin.max())
            ok = b[margin >= fraction * best]
            row.update(margin_min=float(margin.min()), margin_max=best,
                       omega_best=float(b.omega.to_numpy()[int(np.argmax(margin))]),
                       recommended_low=float(ok.omega.min()),
                       recommended_high=float(ok.omega.max()))
    return row


def design_table(params: ModelParams, control=None, models=None, **kw) -> pd.DataFrame:
    """:func:`band_summary` for every available model (extended included when built).

    ``control`` given as ``{"kp": value}`` is applied to every model; pass
    ``control="paper"`` for the paper's gains per model (150 / 300 / defaults).
    """
    rows = []
    for name in models or MODEL_NAMES:
        try:
            get_model(name)
        except ValueError:
            continue
        c = control
        if control == "paper":
            c = {"kp": MODEL_GAINS[name]} if MODEL_GAINS.get(name) else {}
        rows.append(band_summary(params, name, control=c or None, **kw))
    return pd.DataFrame(rows)
