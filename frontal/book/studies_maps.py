"""Computations behind the chapters "Stability maps" and "Choosing a stride frequency"."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pandas as pd

from .cache import cached
from ..dynamics.params import BENCHMARK

MAP_MODELS = ("fixed_hip", "fixed_ankle")

DESIGN_SETS = {
    # name: (parameters, where they come from)
    "paper benchmark": (dict(mass=80.0, stiffness=10_000.0, leg_length=0.9, hip_width=0.45),
                        "the book's benchmark robot, inside the paper's Table I ranges"),
    "adult human": (dict(mass=75.0, stiffness=15_000.0, leg_length=0.95, hip_width=0.20),
                    "75 kg adult; k = 15 kN/m inside the 6-20 kN/m walking range the paper "
                    "takes from Geyer et al. (2006); hip-joint centres about 0.2 m apart"),
    "child": (dict(mass=25.0, stiffness=6_000.0, leg_length=0.65, hip_width=0.14),
              "about 8 years old: 25 kg, leg 0.65 m, hip-joint centres 0.14 m apart; k at "
              "the bottom of the paper's range (illustrative, no measured value)"),
    "humanoid robot": (dict(mass=50.0, stiffness=25_000.0, leg_length=0.8, hip_width=0.30),
                       "an illustrative 50 kg humanoid with stiff (25 kN/m) series-elastic "
                       "legs, outside the paper's human range on purpose"),
}


def map_grids(quick=False):
    if quick:
        return {"omegas": list(np.linspace(10, 34, 7)),
                "hip_width": list(np.linspace(0.2, 0.6, 5)),
                "natural_frequency": list(np.linspace(8, 20, 5)),
                "extended_omegas": [], "extended_hip_width": []}
    return {"omegas": list(np.round(np.linspace(8, 40, 40), 4)),
            "hip_width": list(np.round(np.linspace(0.1, 0.6, 40), 4)),
            "natural_frequency": list(np.round(np.linspace(7, 21, 40), 4)),
            "extended_omegas": list(np.round(np.linspace(14, 38, 13), 4)),
            "extended_hip_width": list(np.round(np.linspace(0.25, 0.6, 8), 4))}


def map_study(recompute=False, quick=False, progress=False):
    """Stride frequency x hip width and x natural frequency, both simple models;
    a coarse hip-width map of the extended model."""
    from ..analysis.maps import stability_map

    g = map_grids(quick)
    out = {}
    for model in MAP_MODELS:
        for name in ("hip_width", "natural_frequency"):
            key = f"map_{model}_{name}"
            p = {"base": BENCHMARK.to_dict(), "model": model, "omegas": g["omegas"],
                 name: g[name]}
            out[key] = cached(key, p, lambda model=model, name=name: stability_map(
                BENCHMARK, model, g["omegas"], progress=progress, **{name: g[name]}),
                recompute=recompute, quick=quick)
    if g["extended_omegas"]:
        p = {"base": BENCHMARK.to_dict(), "model": "extended",
             "omegas": g["extended_omegas"], "hip_width": g["extended_hip_width"]}
        out["map_extended_hip_width"] = cached(
            "map_extended_hip_width", p,
            lambda: stability_map(BENCHMARK, "extended", g["extended_omegas"],
                                  progress=progress, hip_width=g["extended_hip_width"]),
            recompute=recompute, quick=quick)
    return out


def design_command(params: dict, models="all") -> list:
    """The command line a reader would type for one parameter set."""
    cmd = [sys.executable, "-m", "frontal", "design", "--json", "--models", models]
    for k, v in params.items():
        cmd += [f"--{k.replace('_', '-')}", f"{v:g}"]
    return cmd


def _run_design(sets, models) -> pd.DataFrame:
    """One ``python -m frontal design`` process per set, as many at once as there are cores."""
    import os
    from concurrent.futures import ThreadPoolExecutor

    from ..analysis.sweeps import PARENT_ENV

    env = {**os.environ, PARENT_ENV: str(os.getpid())}  # they end if this process is killed

    def run(item):
        name, (params, source) = item
        out = subprocess.run(design_command(params, models), capture_output=True, text=True,
                             check=True, timeout=1800, env=env)
        return [{"set": name, **params, **r, "source": source} for r in json.loads(out.stdout)]

    with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        rows = [r for rs in pool.map(run, sets.items()) for r in rs]
    return pd.DataFrame(rows)


def design_study(recompute=False, quick=False):
    """The design table of each parameter set, computed with ``python -m frontal design``."""
    sets = dict(list(DESIGN_SETS.items())[:1]) if quick else DESIGN_SETS
    models = "fixed-hip,fixed-ankle" if quick else "all"
    p = {"sets": {k: v[0] for k, v in sets.items()}, "models": models}
    return cached("design", p, lambda: _run_design(sets, models), recompute=recompute,
                  quick=quick)
