"""One validation layer for every public entry point.

Each check returns the cleaned value or raises :class:`ValueError` whose
message names the thing checked and its allowed range. The model parameters
(:class:`frontal.dynamics.params.ModelParams`), the solver options of
:func:`frontal.periodic_orbit` and :func:`frontal.analysis.search.min_stride_frequency`,
the control gains of every model, the sweep, map and cache options, the
command line and the chapters' ``parameters`` cells all go through here, so
the same value is accepted or refused the same way everywhere.

Rules
-----
* Numbers are real numbers: ``bool`` is not a number (``mass=True`` is an
  error, not 1 kg), strings and ``None`` are not numbers, NaN and infinities
  are refused unless a check says otherwise.
* Booleans are booleans. :func:`flag` accepts only ``True``/``False``; the
  chapters' parameters (which papermill may pass from a shell as the strings
  ``"true"``/``"false"``) go through :func:`chapter_parameters`, which maps
  those two words (any case) to booleans and refuses every other string.
* Every iteration is bounded: a continuation step or a bisection resolution
  must be resolvable in floating point at the frequencies it is used at
  (:data:`MIN_RELATIVE_RESOLUTION`), so no bracket is asked to shrink below
  the spacing of the floats.
"""
from __future__ import annotations

import math
import numbers
from collections.abc import Mapping

import numpy as np

MIN_RTOL = 1e-13
MAX_TOL = 1e-3
"""Loosest integrator tolerances (rtol, and atol in m, rad, m/s, rad/s) accepted: the
stable cycles sway by millimetres, and Newton stops at the map's noise, which
scales with the tolerances, so looser ones would pass noise off as an orbit."""
"""Smallest relative integrator tolerance (a few float spacings above 2.2e-16)."""

MIN_RELATIVE_RESOLUTION = 1e-9
"""A bracket width or continuation step must be at least this fraction of omega_max."""

MAX_ITERATIONS = 100_000
"""Upper bound on any loop over stride frequencies (continuation steps, bisections)."""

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


# ---------------------------------------------------------------------------
# solver options
# ---------------------------------------------------------------------------
METHODS = ("newton", "nelder-mead")
JACOBIANS = ("auto", "variational", "fd")


def omega(value, name="omega") -> float:
    """A stride frequency (rad/s): finite, > 0."""
    return number(name, value, 0, None, lo_open=True)


def tolerances(rtol, atol) -> tuple[float, float]:
    """Integrator tolerances: ``MIN_RTOL <= rtol <= MAX_TOL`` and ``0 < atol <= MAX_TOL``."""
    rtol = number("rtol", rtol, MIN_RTOL, MAX_TOL)
    atol = number("atol", atol, 0, MAX_TOL, lo_open=True)
    return rtol, atol


def guess(value, dim: int):
    """A section state: ``dim`` finite numbers (or ``None``)."""
    if value is None:
        return None
    try:
        x = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"guess must be {dim} finite numbers, got {value!r}") from None
    if x.shape != (dim,):
        raise ValueError(f"guess must have shape ({dim},), got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError(f"guess must be {dim} finite numbers, got {x.tolist()}")
    return x


def orbit_options(*, omega_value, rtol, atol, tol=None, method="newton", jacobian="auto",
                  multipliers=True, describe_orbit=True) -> dict:
    """The options of :func:`frontal.periodic_orbit`, validated."""
    rtol, atol = tolerances(rtol, atol)
    return {"omega": omega(omega_value), "rtol": rtol, "atol": atol,
            # None: the map's own noise level at the integrator tolerance
            "tol": None if tol is None else number("tol", tol, 0, 1, lo_open=True, hi_open=True),
            "method": choice("method", method, METHODS),
            "jacobian": choice("jacobian", jacobian, JACOBIANS),
            "multipliers": flag("multipliers", multipliers),
            "describe_orbit": flag("describe_orbit", describe_orbit)}


def search_options(*, omega_max, omega_min, step, resolution, rtol=None, atol=None) -> dict:
    """The scan options of :func:`frontal.analysis.search.min_stride_frequency`, validated.

    ``omega_max`` must be given (the caller fills its default); ``omega_min``,
    ``step`` may be ``None`` (defaults 0.2 omega_max and omega_max / 60).
    Every width must be resolvable at omega_max: at least
    ``MIN_RELATIVE_RESOLUTION * omega_max``, so the bisection and the step
    halving end, and the scan needs at most :data:`MAX_ITERATIONS` steps.
    """
    omega_max = number("omega_max", omega_max, 0, None, lo_open=True)
    omega_min = 0.2 * omega_max if omega_min is None else \
        number("omega_min", omega_min, 0, omega_max, lo_open=True, hi_open=True)
    floor = MIN_RELATIVE_RESOLUTION * omega_max
    resolution = number("resolution", resolution, floor, omega_max - omega_min)
    span = omega_max - omega_min
    step = omega_max / 60 if step is None else \
        number("step", step, max(floor, span / MAX_ITERATIONS), span)
    out = {"omega_max": omega_max, "omega_min": omega_min, "step": step,
           "resolution": resolution}
    if rtol is not None:
        out["rtol"] = number("rtol", rtol, MIN_RTOL, MAX_TOL)
    if atol is not None:
        out["atol"] = number("atol", atol, 0, MAX_TOL, lo_open=True)
    return out


def gains(model: str, control, known: tuple, extra_flags: tuple = ()) -> dict:
    """Control gains of ``model``: a dict whose keys are in ``known`` and values finite >= 0.

    ``None`` and ``{}`` mean passive. An unknown key is an error listing the
    known ones (a misspelt gain never falls back to the default silently).
    Keys in ``extra_flags`` take booleans.
    """
    if control is None:
        return {}
    if not isinstance(control, Mapping):
        raise ValueError(f"control for model {model!r} must be None or a dict with keys "
                         f"{', '.join(known + extra_flags)}, got {control!r}")
    unknown = [k for k in control if k not in known and k not in extra_flags]
    if unknown:
        raise ValueError(f"unknown control key(s) {', '.join(map(repr, unknown))} for model "
                         f"{model!r}; known keys: {', '.join(known + extra_flags)}")
    out = {}
    for k, v in control.items():
        if k in extra_flags:
            out[k] = flag(f"control[{k!r}]", v)
        elif k == "clearance":
            from .layout import CLEARANCE_MAX

            out[k] = number(f"control['clearance'] ({model}, m)", v, 0, CLEARANCE_MAX,
                            lo_open=True)
        else:
            out[k] = number(f"control[{k!r}] ({model})", v, 0, None)
    return out


# ---------------------------------------------------------------------------
# sweeps, maps, caches, chapters
# ---------------------------------------------------------------------------
def sweep_options(*, batch_size=None, checkpoint_interval=5.0, max_pending=None,
                  progress=True) -> dict:
    return {"batch_size": None if batch_size is None else integer("batch_size", batch_size, 1),
            "checkpoint_interval": number("checkpoint_interval", checkpoint_interval, 0, None),
            "max_pending": None if max_pending is None else integer("max_pending", max_pending, 1),
            "progress": flag("progress", progress)}


def finite_list(name: str, values, lo=None, lo_open=False, allow_empty=False) -> list:
    """A list of finite floats (each >= / > ``lo``)."""
    if isinstance(values, (str, bytes, Mapping)) or values is None:
        raise ValueError(f"{name} must be a list of finite numbers, got {values!r}")
    arr = list(np.atleast_1d(np.asarray(values, dtype=object)).tolist())
    out = [number(f"{name}[{i}]", v, lo, None, lo_open=lo_open) for i, v in enumerate(arr)]
    if not out and not allow_empty:
        raise ValueError(f"{name} must not be empty")
    return out


def chapter_parameters(recompute=False, quick=False, **other) -> dict:
    """A chapter's ``parameters`` cell: ``recompute`` and ``quick`` as booleans.

    Papermill passes ``-p recompute false`` from a shell as the string
    ``"false"``; the words ``"true"``/``"false"`` (any case) are read as
    booleans, every other string is refused. Integer parameters (``n_models``,
    ``seed``, ...) given in ``other`` must be non-negative integers; ``None``
    passes through.
    """
    out = {"recompute": word_flag("recompute", recompute), "quick": word_flag("quick", quick)}
    for k, v in other.items():
        if v is None:
            out[k] = None
        elif isinstance(v, str):
            try:
                out[k] = integer(k, int(v.strip()), 0)
            except ValueError:
                out[k] = number(k, float(v), 0, None) if _is_float(v) else _bad(k, v)
        elif isinstance(v, (float, np.floating)) and not float(v).is_integer():
            out[k] = number(k, v, 0, None, lo_open=True)
        else:
            out[k] = integer(k, v, 0)
    return out


def _is_float(s: str) -> bool:
    try:
        return math.isfinite(float(s))
    except ValueError:
        return False


def _bad(name, value):
    raise ValueError(f"{name} must be a non-negative number, got {value!r}")


# ---------------------------------------------------------------------------
# whole calls (one line at the top of the public solvers)
# ---------------------------------------------------------------------------
def model_params(params):
    """``params`` must be a :class:`frontal.dynamics.params.ModelParams`."""
    from .params import ModelParams

    if not isinstance(params, ModelParams):
        raise ValueError(f"params must be a frontal.ModelParams, got {type(params).__name__} "
                         f"{params!r:.80}")
    return params


def model(name):
    """The :class:`frontal.dynamics.models.Model` called ``name`` (``ValueError`` listing the names)."""
    from .models import MODEL_NAMES, Model, get_model

    if isinstance(name, Model):
        return name
    if not isinstance(name, str):
        raise ValueError(f"model must be one of {', '.join(MODEL_NAMES)}, got {name!r}")
    return get_model(name)


def check_orbit(params, model_name, omega_value, *, guess=None, method="newton", control=None,
                rtol=1e-10, atol=1e-12, tol=None, multipliers=True, jacobian="auto",
                describe_orbit=True) -> None:
    """Validate a call of :func:`frontal.periodic_orbit` (raises ``ValueError``)."""
    model_params(params)
    m = model(model_name)
    orbit_options(omega_value=omega_value, rtol=rtol, atol=atol, tol=tol, method=method,
                  jacobian=jacobian, multipliers=multipliers, describe_orbit=describe_orbit)
    globals()["guess"](guess, m.section_dim)
    m.default_gains(params, control)


RULES = ("lowest", "first")
MAX_POINTS = 1_000_000


def default_omega_max(params) -> float:
    """Top of the downward scan: 2.5 x the paper's prediction omega_n + omega_p."""
    return 2.5 * (params.natural_frequency + params.pendulum_frequency)


def check_search(params, model_name, *, control=None, omega_max=None, omega_min=None, step=None,
                 resolution=0.01, rtol=None, atol=None, rule=None, step_min=None,
                 max_points=None, max_step=None) -> dict:
    """Validate a call of :func:`frontal.analysis.search.min_stride_frequency` (raises ``ValueError``).

    Returns the scan options with their defaults filled in. ``rule``,
    ``step_min``, ``max_points`` and ``max_step`` (between ``step`` and the
    scanned span) are checked when given.
    """
    model_params(params)
    m = model(model_name)
    m.default_gains(params, control)
    if omega_max is None:
        omega_max = default_omega_max(params)
    out = search_options(omega_max=omega_max, omega_min=omega_min, step=step,
                         resolution=resolution, rtol=rtol, atol=atol)
    if rule is not None:
        out["rule"] = choice("rule", rule, RULES)
    if step_min is not None:
        out["step_min"] = number("step_min", step_min,
                                 MIN_RELATIVE_RESOLUTION * out["omega_max"], out["step"])
    if max_points is not None:
        out["max_points"] = integer("max_points", max_points, 1, MAX_POINTS)
    if max_step is not None:
        out["max_step"] = number("max_step", max_step, out["step"],
                                 max(out["step"], out["omega_max"] - out["omega_min"]))
    return out


__all__ = ["number", "integer", "flag", "word_flag", "choice", "omega", "tolerances", "guess",
           "orbit_options", "search_options", "gains", "sweep_options", "finite_list",
           "chapter_parameters", "check_orbit", "check_search", "model_params", "model", "MIN_RTOL", "MAX_TOL", "MIN_RELATIVE_RESOLUTION", "MAX_ITERATIONS"]
