"""The compiled core runs under NumPy's error model (frontal.dynamics._jit)."""
import importlib
import math
import pkgutil

import numpy as np
from numba.core.registry import CPUDispatcher

import frontal
from frontal.dynamics import gait, layout
from frontal.dynamics._jit import ERROR_MODEL
from frontal.dynamics.params import BENCHMARK


def _dispatchers():
    for info in pkgutil.walk_packages(frontal.__path__, "frontal."):
        if info.name.startswith(("frontal.book", "frontal.cli")) or info.name.endswith("__main__"):
            continue
        mod = importlib.import_module(info.name)
        for name, obj in vars(mod).items():
            if isinstance(obj, CPUDispatcher) and obj.py_func.__module__ == info.name:
                yield f"{info.name}.{name}", obj


def test_every_compiled_function_of_the_package_uses_the_error_model():
    found = dict(_dispatchers())
    assert len(found) > 50  # the engines, models, margins, linear theory
    other = [n for n, d in found.items() if d.targetoptions.get("error_model") != ERROR_MODEL]
    assert not other, other


def test_a_division_by_zero_gives_inf_not_an_exception():
    # the neutral length's rate divides by the period: T = 0 in the retraction phase
    p = layout.pack(BENCHMARK, 20.0, {}, variant=0)
    p[layout.P_T] = 0.0
    ln, lnd = gait.neutral_length(0.1, p)
    assert math.isfinite(ln) and np.isinf(lnd)
