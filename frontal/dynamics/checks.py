"""The primitive checks the validation layer is built on (numbers, integers, booleans, names).

Each returns the cleaned value or raises :class:`ValueError` naming the thing
checked and its allowed range. :mod:`frontal.dynamics.validation` re-exports
them and builds every entry point's checks on them; the model parameters
(:mod:`frontal.dynamics.params`) use them directly, so the imports run one way:
``validation`` -> ``params`` -> ``checks``.
"""
from __future__ import annotations

import math
import numbers

import numpy as np

TRUE_WORDS = ("true",)
FALSE_WORDS = ("false",)


def _range_text(lo, hi, lo_open, hi_open) -> str:
    left = "(" if (lo is None or lo_open) else "["
    right = ")" if (hi is None or hi_open) else "]"
    return f"{left}{'-inf' if lo is None else f'{lo:g}'}, {'inf' if hi is None else f'{hi:g}'}{right}"


def number(name: str, value, lo=None, hi=None, lo_open=False, hi_open=False,
           finite=True) -> float:
    """``value`` as a float, checked to lie in ``[lo, hi]`` (open ends as flagged).

    Raises ``ValueError`` naming ``name`` and the allowed range for a bool, a
    non-number, a NaN (always), an infinity (when ``finite``), or a value
    outside the range.
    """
    rng = _range_text(lo, hi, lo_open, hi_open)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (numbers.Real, np.ndarray)):
        raise ValueError(f"{name} must be a real number in {rng}, got {value!r}")
    if isinstance(value, np.ndarray):
        if value.shape != () or value.dtype.kind not in "iuf":
            raise ValueError(f"{name} must be a real number in {rng}, got {value!r}")
    v = float(value)
    if math.isnan(v) or (finite and math.isinf(v)):
        raise ValueError(f"{name} must be a finite number in {rng}, got {value!r}")
    if (lo is not None and (v < lo or (lo_open and v == lo))) or \
            (hi is not None and (v > hi or (hi_open and v == hi))):
        raise ValueError(f"{name} = {v:g} is outside its allowed range {rng}")
    return v


def integer(name: str, value, lo=None, hi=None) -> int:
    """``value`` as an int in ``[lo, hi]`` (a float with an integral value is accepted)."""
    rng = _range_text(lo, hi, False, False)
    ok = isinstance(value, (numbers.Integral, np.integer)) and not isinstance(value, (bool, np.bool_))
    if not ok and isinstance(value, (float, np.floating)) and math.isfinite(value) \
            and float(value).is_integer():
        ok = True
    if not ok:
        raise ValueError(f"{name} must be an integer in {rng}, got {value!r}")
    v = int(value)
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise ValueError(f"{name} = {v} is outside its allowed range {rng}")
    return v


def flag(name: str, value) -> bool:
    """A boolean option: only ``True`` or ``False`` (numpy booleans too)."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise ValueError(f"{name} must be True or False, got {value!r}")


def word_flag(name: str, value) -> bool:
    """A boolean that may arrive as text: ``True``/``False`` or ``"true"``/``"false"`` (any case)."""
    if isinstance(value, str):
        w = value.strip().lower()
        if w in TRUE_WORDS:
            return True
        if w in FALSE_WORDS:
            return False
        raise ValueError(f"{name} must be True or False (or the words 'true'/'false'), "
                         f"got {value!r}")
    return flag(name, value)


def choice(name: str, value, options):
    """``value`` if it is one of ``options``."""
    try:
        ok = value in options
    except TypeError:
        ok = False
    if not ok or isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be one of {', '.join(map(repr, options))}, got {value!r}")
    return value


def text(name: str, value) -> str:
    if not isinstance(value, str) or not value:
        raise ValueError(f"{name} must be a non-empty string, got {value!r}")
    return value
