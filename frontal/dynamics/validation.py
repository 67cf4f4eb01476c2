"""One validation layer for every public entry point.

Each check returns the cleaned value or raises :class:`ValueError` whose
message names the thing checked and its allowed range; an unknown keyword is a
:class:`TypeError` naming it (:func:`no_unknown`). The model parameters
(:class:`frontal.dynamics.params.ModelParams`), the solver options of
:func:`frontal.periodic_orbit`, :func:`frontal.simulate`,
:func:`frontal.analysis.search.min_stride_frequency` and
:func:`frontal.analysis.search.min_hip_width`, the predictors
(:mod:`frontal.analysis.predict`), :func:`frontal.analysis.design.design_table`,
the control gains of every model, the sweep, map and cache options, the
command line and the chapters' ``parameters`` cells all go through here, so
the same value is accepted or refused the same way everywhere.

Rules
-----
* Numbers are real numbers: ``bool`` is not a number (``mass=True`` is an
  error, not 1 kg), strings and ``None`` are not numbers, NaN and infinities
  are refused unless a check says otherwise.
* Integers are integers (:func:`integer`: ``2.5`` is refused, ``3.0`` is 3).
* Booleans are booleans. :func:`flag` accepts only ``True``/``False``; the
  chapters' parameters (which papermill may pass from a shell as the strings
  ``"true"``/``"false"``) go through :func:`chapter_parameters`, which maps
  those two words (any case) to booleans and refuses every other string.
* Names are one of the allowed names (:func:`choice`, :func:`model`,
  :func:`model_names`).
* Every iteration is bounded: a continuation step or a bisection resolution
  must be resolvable in floating point at the frequencies it is used at
  (:data:`MIN_RELATIVE_RESOLUTION`), so no bracket is asked to shrink below
  the spacing of the floats, and every count that sets a run's length has an
  upper bound (:data:`MAX_STRIDES`, :data:`MAX_MODELS`, :data:`MAX_POINTS`).
* The loosest accepted tolerances still resolve a cycle: integrator
  tolerances at most :data:`MAX_TOL`, a Newton residual at most
  :data:`MAX_ORBIT_TOL`, so no guess is passed off as an orbit.
* Where results go is checked before anything is computed
  (:func:`writable_directory`).

The primitive checks (:func:`number`, :func:`integer`, :func:`flag`,
:func:`word_flag`, :func:`choice`, :func:`text`) live in
:mod:`frontal.dynamics.checks` and are re-exported here; the imports run one
way, ``validation`` -> ``params`` -> ``checks``.
"""
from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from .checks import (FALSE_WORDS, TRUE_WORDS, choice, flag, integer, number,  # noqa: F401
                     text, word_flag)
from .params import ModelParams, check_omega

MIN_RTOL = 1e-13
"""Smallest relative integrator tolerance (a few float spacings above 2.2e-16)."""
MAX_TOL = 1e-3
"""Loosest integrator tolerances (rtol, and atol in m, rad, m/s, rad/s) accepted: the
stable cycles sway by millimetres, and Newton stops at the map's noise, which
scales with the tolerances, so looser ones would pass noise off as an orbit."""

MAX_ORBIT_TOL = 1e-5
"""Loosest Newton residual ``tol`` (max abs(P(x) - x)) of :func:`frontal.periodic_orbit`:
the largest residual the solver accepts as a fixed point on stagnation
(``frontal.analysis.orbits.MAX_RESIDUAL``). A looser one would accept the
starting guess of a millimetre-scale cycle as the cycle."""

MIN_RELATIVE_RESOLUTION = 1e-9
"""A bracket width or continuation step must be at least this fraction of omega_max."""

MAX_ITERATIONS = 100_000
"""Upper bound on any loop over stride frequencies (continuation steps, bisections)."""

MAX_STRIDES = 10_000
"""Longest simulation (strides) and largest stride count a chapter accepts."""

MAX_MODELS = 10_000
"""Largest number of random models a chapter draws (``n_models``, ``n_validation``)."""

MAX_SEED = 2**32 - 1
"""Largest random seed (numpy's generators take 0 .. 2**32 - 1)."""


def no_unknown(where: str, given, known) -> None:
    """``TypeError`` naming every key of ``given`` that is not in ``known``."""
    unknown = [k for k in given if k not in known]
    if unknown:
        raise TypeError(f"{where} got unknown keyword argument(s) "
                        f"{', '.join(map(repr, unknown))}; known: {', '.join(known)}")


# ---------------------------------------------------------------------------
# solver options
# ---------------------------------------------------------------------------
METHODS = ("newton", "nelder-mead")
JACOBIANS = ("auto", "variational", "fd")


def omega(value, name="omega") -> float:
    """A stride frequency (rad/s): finite, > 0."""
    return check_omega(value, name)


def tolerances(rtol, atol) -> tuple[float, float]:
    """Integrator tolerances: ``MIN_RTOL <= rtol <= MAX_TOL`` and ``0 < atol <= MAX_TOL``."""
    rtol = number("rtol", rtol, MIN_RTOL, MAX_TOL)
    atol = number("atol", atol, 0, MAX_TOL, lo_open=True)
    return rtol, atol


def guess(value, dim: int, name: str = "guess"):
    """A section state: ``dim`` finite numbers (or ``None``)."""
    if value is None:
        return None
    if isinstance(value, (str, bytes, Mapping)):
        raise ValueError(f"{name} must be {dim} finite numbers, got {value!r}")
    try:
        x = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {dim} finite numbers, got {value!r}") from None
    if x.shape != (dim,):
        raise ValueError(f"{name} must have shape ({dim},), got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError(f"{name} must be {dim} finite numbers, got {x.tolist()}")
    return x


def orbit_options(*, omega_value, rtol, atol, tol=None, method="newton", jacobian="auto",
                  multipliers=True, describe_orbit=True) -> dict:
    """The options of :func:`frontal.periodic_orbit`, validated."""
    rtol, atol = tolerances(rtol, atol)
    return {"omega": omega(omega_value), "rtol": rtol, "atol": atol,
            # None: the map's own noise level at the integrator tolerance
            "tol": None if tol is None else number("tol", tol, 0, MAX_ORBIT_TOL, lo_open=True),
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


CHAPTER_PARAMETERS = {
    "omega_demo": ("number", 0.0, None),       # a stride frequency (rad/s), or None
    "strides": ("integer", 1, MAX_STRIDES),
    "n_models": ("integer", 1, MAX_MODELS),
    "n_validation": ("integer", 1, MAX_MODELS),
    "seed": ("integer", 0, MAX_SEED),
    "seed_validation": ("integer", 0, MAX_SEED),
}
"""Every chapter parameter besides ``recompute``/``quick``: ``(kind, low, high)``.
Counts are integers with an upper bound (a run of a million strides would not end);
``omega_demo`` is a stride frequency > 0. Each may be ``None`` (the chapter's default)."""


def _from_text(name, value, kind):
    """A parameter papermill passed as text (``-r name value``): its number, else refused."""
    v = value.strip()
    try:
        return int(v) if kind == "integer" else float(v)
    except ValueError:
        pass
    try:  # "3.0" for an integer: read as a float, checked as an integer below
        return float(v)
    except ValueError:
        raise ValueError(f"{name} must be {'an integer' if kind == 'integer' else 'a number'}"
                         f", got {value!r}") from None


def chapter_parameters(recompute=False, quick=False, **other) -> dict:
    """A chapter's ``parameters`` cell: ``recompute`` and ``quick`` as booleans, the
    others as :data:`CHAPTER_PARAMETERS` says.

    Papermill passes ``-p recompute false`` from a shell as the string
    ``"false"``; the words ``"true"``/``"false"`` (any case) are read as
    booleans, every other string is refused. A count (``n_models``, ``seed``,
    ``strides``, ...) must be an integer in its range (``2.5`` is refused); text
    that spells a number is read as that number. ``None`` passes through. A
    parameter not in :data:`CHAPTER_PARAMETERS` is a ``TypeError``.
    """
    no_unknown("chapter_parameters()", other, tuple(CHAPTER_PARAMETERS))
    out = {"recompute": word_flag("recompute", recompute), "quick": word_flag("quick", quick)}
    for k, v in other.items():
        kind, lo, hi = CHAPTER_PARAMETERS[k]
        if v is None:
            out[k] = None
            continue
        if isinstance(v, str):
            v = _from_text(k, v, kind)
        if kind == "integer":
            out[k] = integer(k, v, lo, hi)
        else:
            out[k] = number(k, v, lo, hi, lo_open=True)
    return out


# ---------------------------------------------------------------------------
# whole calls (one line at the top of the public solvers)
# ---------------------------------------------------------------------------
def model_params(params):
    """``params`` must be a :class:`frontal.dynamics.params.ModelParams` (a dict of its
    fields is refused: :meth:`ModelParams.from_dict` makes one)."""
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


def model_names(models):
    """A list of model names: each one of the models (a single name is a list of one).

    ``None`` means every model. An empty list, a name that is not a model, or
    something that is not a list of names is refused (a string is never
    iterated into its characters)."""
    from .models import MODEL_NAMES, canonical_name

    if models is None:
        return list(MODEL_NAMES)
    if isinstance(models, str):
        models = [models]
    if isinstance(models, (bytes, Mapping)) or not hasattr(models, "__iter__"):
        raise ValueError(f"models must be a list of model names ({', '.join(MODEL_NAMES)}), "
                         f"got {models!r}")
    out = []
    for m in list(models):
        if not isinstance(m, str):
            raise ValueError(f"models must be a list of model names ({', '.join(MODEL_NAMES)}),"
                             f" got {m!r} in it")
        name = canonical_name(m)
        model(name)  # refuses a name that is not a model
        if name not in out:
            out.append(name)
    if not out:
        raise ValueError(f"models must name at least one of {', '.join(MODEL_NAMES)}, got "
                         f"{models!r}")
    return out


def check_simulate(params, model_name, omega_value, *, state=None, strides=10, control=None,
                   rtol=1e-10, atol=1e-12, stop_on_early_touchdown=False) -> dict:
    """Validate a call of :func:`frontal.simulate` (raises ``ValueError``).

    Returns ``{"omega", "state", "strides", "rtol", "atol", "stop_on_early_touchdown"}``
    cleaned; ``strides`` is a real number in (0, :data:`MAX_STRIDES`]."""
    model_params(params)
    m = model(model_name)
    rtol, atol = tolerances(rtol, atol)
    m.default_gains(params, control)
    return {"omega": omega(omega_value), "rtol": rtol, "atol": atol,
            "state": guess(state, m.section_dim, "state"),
            "strides": number("strides", strides, 0, MAX_STRIDES, lo_open=True),
            "stop_on_early_touchdown": flag("stop_on_early_touchdown", stop_on_early_touchdown)}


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
SEARCH_KEYWORDS = ("control", "omega_max", "omega_min", "step", "rtol", "atol", "orbit_fn")
"""Keywords :func:`frontal.analysis.search.min_hip_width` passes to each probe's search."""
MAX_POINTS = 1_000_000


def default_omega_max(params) -> float:
    """Top of the downward scan: 2.5 x the paper's prediction omega_n + omega_p."""
    return 2.5 * (params.natural_frequency + params.pendulum_frequency)


def check_search(params, model_name, *, control=None, omega_max=None, omega_min=None, step=None,
                 resolution=0.01, rtol=None, atol=None, rule=None, step_min=None,
                 max_points=None, max_step=None, refine=False) -> dict:
    """Validate a call of :func:`frontal.analysis.search.min_stride_frequency` (raises ``ValueError``).

    Returns the scan options with their defaults filled in. ``rule``,
    ``step_min``, ``max_points`` and ``max_step`` (between ``step`` and the
    scanned span) are checked when given.
    """
    model_params(params)
    m = model(model_name)
    m.default_gains(params, control)
    flag("refine", refine)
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


def search_kwargs(where: str, kwargs, known=None) -> dict:
    """The keyword arguments a search passes on, checked before anything runs.

    Unknown keywords (not in ``known``, default :data:`SEARCH_KEYWORDS`) are a
    ``TypeError`` naming them; ``rtol``/``atol`` are checked with the bounds
    every orbit applies (:func:`tolerances`), so a sweep never accepts a
    tolerance that each of its points would refuse.
    """
    no_unknown(where, kwargs, SEARCH_KEYWORDS if known is None else tuple(known))
    out = dict(kwargs)
    if out.get("rtol") is not None:
        out["rtol"] = number("rtol", out["rtol"], MIN_RTOL, MAX_TOL)
    if out.get("atol") is not None:
        out["atol"] = number("atol", out["atol"], 0, MAX_TOL, lo_open=True)
    return out


def writable_directory(name: str, path) -> Path:
    """``path`` as a directory that exists (created if need be) and takes a new file.

    Checked before a computation whose result goes there, so that a result is
    never computed only to be lost: ``ValueError`` naming ``name``, the place and
    why (a file in the way, no permission, a read-only or full file system).
    """
    path = Path(path).expanduser().absolute()
    if path.exists() and not path.is_dir():
        raise ValueError(f"{name} {path} is not a directory")
    try:
        path.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path, prefix=".frontal-write-test.")
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise ValueError(f"{name} {path} is not writable ({exc.strerror or exc})") from None
    return path


__all__ = ["number", "integer", "flag", "word_flag", "choice", "text", "no_unknown", "omega",
           "tolerances", "guess", "orbit_options", "search_options", "gains", "sweep_options",
           "finite_list", "chapter_parameters", "check_orbit", "check_search", "check_simulate",
           "model_params", "model", "model_names", "search_kwargs", "writable_directory",
           "CHAPTER_PARAMETERS", "MIN_RTOL", "MAX_TOL", "MAX_ORBIT_TOL",
           "MIN_RELATIVE_RESOLUTION", "MAX_ITERATIONS", "MAX_STRIDES", "MAX_MODELS", "MAX_SEED",
           "MAX_POINTS", "SEARCH_KEYWORDS"]
