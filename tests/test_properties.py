"""Property-based tests: random, hostile input to the API and the command line.

Every call either returns a result that passes the package's own checks, or
raises ``ValueError`` (exit status 2 with one line on the command line),
within a wall-clock bound. Inputs: finite, non-finite, negative, huge, tiny,
wrongly typed and misspelt values.
"""
from __future__ import annotations

import contextlib
import math
import signal

import numpy as np
import pandas as pd
import pytest
from hypothesis import event, given
from hypothesis import strategies as hs

from frontal import BENCHMARK, ModelParams
from frontal.dynamics import validation
from frontal.analysis.maps import stability_map
from frontal.dynamics.models import get_model
from frontal.analysis.orbits import periodic_orbit
from frontal.dynamics.params import LIMITS
from frontal.analysis.search import min_stride_frequency
from frontal.analysis.sweeps import sweep

BOUND_S = 60.0
"""No single call may take longer than this (a hang fails the test)."""


@contextlib.contextmanager
def bounded(seconds=BOUND_S):
    def alarm(*_):
        raise TimeoutError(f"call did not return within {seconds:g} s")

    old = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def outcome(fn, *a, **kw):
    """``("ok", result)`` or ``("ValueError", exc)``; anything else fails the test."""
    with bounded():
        try:
            res = fn(*a, **kw)
        except ValueError as exc:
            assert str(exc), "a ValueError must say what is wrong"
            event("ValueError")
            return "ValueError", exc
    event("returned")
    return "ok", res


# ---------------------------------------------------------------- strategies
hostile_scalar = hs.one_of(
    hs.floats(allow_nan=True, allow_infinity=True),
    hs.sampled_from([0.0, -0.0, -1.0, 1e-300, 5e-324, 1e300, 1e-20, 1e20, math.nan, math.inf,
                     -math.inf]),
    hs.integers(min_value=-10**30, max_value=10**30),
    hs.booleans(),
    hs.none(),
    hs.text(max_size=6),
    hs.sampled_from(["0.5", "nan", "1e3", [], [1.0], {}, (0.3,), 1j, np.float64(0.4),
                     np.array([0.2, 0.3])]),
)


def mostly(valid, bad=hostile_scalar, weight=4):
    """``valid`` about ``weight`` times as often as ``bad``."""
    return hs.integers(0, weight).flatmap(lambda i: bad if i == 0 else valid)


def near(value, rel=0.5):
    """Mostly a finite value within a factor of the given one, else a hostile scalar."""
    return mostly(hs.floats(value * (1 - rel), value * (1 + rel)))


MODEL_NAMES = hs.sampled_from(["fixed_hip", "fixed-ankle", "Fixed Hip", "fixedhip", "extnded",
                               "", "rigid", None, 3])
CHEAP_MODELS = hs.sampled_from(["fixed_hip", "fixed_ankle", "fixed-hip"])


def check_params(p: ModelParams):
    for name, (lo, hi, lo_open, hi_open) in LIMITS.items():
        v = getattr(p, name)
        assert type(v) is float and math.isfinite(v), name
        assert (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi), name
    assert p.equilibrium_length > 0 and math.isfinite(p.natural_frequency)
    assert p.profile in ("quintic", "sinusoid")


def check_orbit(r, model, omega, rtol=1e-10, atol=1e-12):
    from frontal.analysis import orbits

    assert r.omega == pytest.approx(float(omega))
    if r.exists:
        dim = get_model(model).section_dim
        assert r.state.shape == (dim,) and np.all(np.isfinite(r.state))
        # Newton stops at the map's noise, or stagnates within STAGNATION times it but
        # never above MAX_RESIDUAL (relative), whatever the tolerances
        scale = max(1.0, float(np.max(np.abs(r.state))))
        noise = orbits.NOISE_FACTOR * (rtol * scale + atol)
        assert r.residual <= 1.01 * max(noise, min(orbits.STAGNATION * noise,
                                                   orbits.MAX_RESIDUAL * scale))
        if len(r.multipliers):
            assert np.all(np.isfinite(r.multipliers)) and len(r.multipliers) == dim
            assert r.stable == (r.max_multiplier < 1)
    else:
        assert not r.stable and r.reason


def check_search(r, resolution):
    if r.found:
        lo, hi = r.bracket
        # omega_s,min is the located edge, inside its bracket; the stable side's orbit is kept
        assert r.orbit is not None and r.orbit.stable and r.orbit.omega == hi
        if r.crossing != "none":  # "none": stable down to the bottom of the scan
            assert lo < hi and hi - lo <= resolution * (1 + 1e-9)
            assert lo <= r.omega <= hi and r.omega == r.edge.omega
        else:  # stable at the scan's last orbit: an upper bound, at or above omega_min
            assert r.at_scan_limit and lo <= hi and r.omega == hi
    else:
        assert math.isnan(r.omega) and r.reason


# ---------------------------------------------------------------- ModelParams
FIELD_VALUES = {"mass": near(80.0), "stiffness": near(10_000.0), "leg_length": near(0.9),
                "hip_width": near(0.45), "torso_offset": near(0.2), "damping_ratio": near(0.1),
                "retraction": near(0.2), "swing_fraction": near(0.4),
                "gyration_radius": near(0.1), "leg_mass_fraction": near(0.15),
                "leg_mass_offset": near(0.3)}


@given(hs.fixed_dictionaries({}, optional={**FIELD_VALUES,
                                           "profile": hs.sampled_from(["quintic", "sinusoid",
                                                                       "Quintic", 1, None]),
                                           "masss": hs.floats(1, 100)}))
def test_model_params_valid_or_value_error(fields):
    import warnings

    base = {"mass": 80.0, "stiffness": 10_000.0, "leg_length": 0.9, "hip_width": 0.45}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # hips wider than the legs warn
        kind, res = outcome(ModelParams.from_dict, {**base, **fields})
    if kind == "ok":
        check_params(res)
    if any(isinstance(v, (bool, str, type(None))) for k, v in fields.items() if k != "profile"):
        assert kind == "ValueError"  # booleans, text and None are never numbers
    if "masss" in fields:
        assert kind == "ValueError" and "masss" in str(res)


# ---------------------------------------------------------------- solver options
CONTROL_KEYS = hs.sampled_from(["kp", "kd", "KP", "k_p", "kp_ankle", "kp_hip", "kp_swing",
                                "kd_swing", "zeta", "active", "gain"])
control_dicts = hs.one_of(
    hs.none(), hs.booleans(), hs.just({}), hs.text(max_size=3),
    hs.dictionaries(CONTROL_KEYS, mostly(hs.floats(0, 400)), max_size=2),
    hs.dictionaries(hs.sampled_from(["kp", "kd"]), mostly(hs.floats(0, 400)), max_size=2),
    hs.dictionaries(hs.sampled_from(["kp_ankle", "kp_hip", "kd_swing", "active"]),
                    mostly(hs.floats(0, 400)), max_size=2))


@given(model=CHEAP_MODELS, omega=mostly(hs.floats(5, 60), weight=10),
       rtol=mostly(hs.sampled_from([1e-10, 1e-8, 1e-6]), weight=10),
       atol=mostly(hs.sampled_from([1e-12, 1e-9]), weight=10),
       method=mostly(hs.just("newton"), hs.sampled_from(["Newton", "bfgs", None]), weight=10),
       jacobian=mostly(hs.sampled_from(["auto", "fd", "variational"]),
                       hs.sampled_from(["exact", None, True]), weight=10),
       guess=mostly(hs.none(), hs.lists(hostile_scalar, max_size=6), weight=6))
def test_periodic_orbit_options(model, omega, rtol, atol, method, jacobian, guess):
    kind, res = outcome(periodic_orbit, BENCHMARK, model, omega, guess=guess, method=method,
                        rtol=rtol, atol=atol, jacobian=jacobian, describe_orbit=False)
    if kind == "ok":
        check_orbit(res, model, omega, rtol, atol)
        assert isinstance(rtol, float) and 1e-13 <= rtol < 1 and atol > 0


@given(model=mostly(CHEAP_MODELS, MODEL_NAMES), control=control_dicts)
def test_control_keys_and_values(model, control):
    kind, res = outcome(periodic_orbit, BENCHMARK, model, 25.0, control=control,
                        describe_orbit=False, multipliers=False)
    if kind == "ok":
        assert isinstance(control, (dict, type(None))) or control is False
        keys = set(control or {})
        assert keys <= {"kp", "kd"}, "an unknown control key must not pass silently"
        assert all(isinstance(v, (int, float)) and not isinstance(v, bool) and v >= 0
                   and math.isfinite(v) for v in (control or {}).values())
    elif isinstance(control, dict) and set(control) - {"kp", "kd"} and \
            model in ("fixed_hip", "fixed_ankle", "fixed-hip"):
        assert "known keys" in str(res)


@given(control=control_dicts)
def test_extended_control_keys(control):
    known = {"kp_ankle", "kp_hip", "kp_swing", "kd_ankle", "kd_hip", "kd_swing", "zeta"}
    flags = {"active", "swing_pd_double_support"}
    kind, res = outcome(get_model("extended").default_gains, BENCHMARK, control)
    if kind == "ok":
        assert set(res) == {"kp_ankle", "kd_ankle", "kp_stance", "kd_stance", "kp_swing",
                            "kd_swing", "swing_pd_ds"}
        assert all(math.isfinite(v) and v >= 0 for v in res.values())
        assert res["swing_pd_ds"] in (0.0, 1.0)
        if isinstance(control, dict):
            assert set(control) <= known | flags
    elif isinstance(control, dict) and set(control) - known - flags:
        assert "known keys" in str(res)


@given(model=CHEAP_MODELS,
       omega_max=mostly(hs.none() | hs.floats(20, 60)),
       omega_min=mostly(hs.none() | hs.floats(5, 30)),
       step=mostly(hs.none() | hs.floats(0.3, 5)),
       resolution=mostly(hs.floats(0.05, 1.0)),
       rtol=mostly(hs.none() | hs.just(1e-9)))
def test_min_stride_frequency_options(model, omega_max, omega_min, step, resolution, rtol):
    kind, res = outcome(min_stride_frequency, BENCHMARK, model, omega_max=omega_max,
                        omega_min=omega_min, step=step, resolution=resolution, rtol=rtol)
    if kind == "ok":
        check_search(res, float(resolution))
        for v in (omega_max, omega_min, step, resolution, rtol):
            assert v is None or (not isinstance(v, bool) and math.isfinite(float(v)) and v > 0)


# ---------------------------------------------------------------- sweeps and maps
sweep_points = hs.lists(hs.one_of(
    hs.just(BENCHMARK), hs.just(BENCHMARK.replace(stiffness=12_000.0)),
    hs.fixed_dictionaries({"mass": near(80.0), "stiffness": hs.just(10_000.0),
                           "leg_length": hs.just(0.9), "hip_width": hs.just(0.45)}),
    hs.just({"mass": 80.0, "stiffnes": 1e4, "leg_length": 0.9, "hip_width": 0.45}),
    hostile_scalar), max_size=4)


@given(points=sweep_points)
def test_one_bad_point_is_one_error_row(points):
    kind, df = outcome(sweep, points, "fixed_hip", executor="serial", progress=False,
                       resolution=0.5)
    assert kind == "ok", "bad points must become error rows, not abort the sweep"
    assert len(df) == len(points)
    for pt, (_, row) in zip(points, df.iterrows()):
        if isinstance(pt, ModelParams):
            assert row.ok and row.model == "fixed_hip"
        elif not isinstance(pt, dict):
            assert not row.ok and isinstance(row.reason, str) and row.reason


@given(model=mostly(CHEAP_MODELS, MODEL_NAMES),
       omegas=hs.lists(mostly(hs.floats(15, 35), weight=8), min_size=0, max_size=2),
       values=hs.lists(mostly(hs.floats(0.3, 0.6), weight=8), min_size=0, max_size=2))
def test_stability_map_inputs(model, omegas, values):
    kind, df = outcome(stability_map, BENCHMARK, model, omegas, executor="serial",
                       progress=False, hip_width=values)
    if kind == "ok":
        assert len(df) == len(values) * len(omegas)
        assert set(df.hip_width) == {float(v) for v in values}  # failed columns keep their value
        assert set(df.omega) == {float(o) for o in omegas}
        ok = df[df.status == 0]
        assert np.all(np.isfinite(ok.max_multiplier))


# ---------------------------------------------------------------- chapters and CLI
@given(mostly(hs.booleans() | hs.sampled_from(["false", "False", "TRUE", " true", "no", "0",
                                               "", "1", "yes"]), weight=2))
def test_chapter_flags_are_booleans(value):
    kind, res = outcome(validation.chapter_parameters, recompute=value, quick=value)
    if kind == "ok":
        assert type(res["recompute"]) is bool and type(res["quick"]) is bool
        expected = value if isinstance(value, bool) else value.strip().lower() == "true"
        assert res["recompute"] is expected
    else:
        assert "recompute" in str(res)


NUM_TOKENS = hs.sampled_from(["80", "1e4", "0.9", "0.45", "-1", "0", "nan", "inf", "1e-300",
                              "1e300", "abc", "", "True", "0x10", "1e-20", "0.5"])
CLI_OPTIONS = ["--mass", "--stiffness", "--leg-length", "--hip-width", "--torso-offset",
               "--damping-ratio", "--gyration-radius", "--control", "--omega", "--resolution",
               "--model", "--profile", "--masss", "--json"]


@given(cmd=hs.sampled_from(["orbit", "min-frequency", "design", "orbits", "reproduce"]),
       opts=hs.lists(hs.tuples(hs.sampled_from(CLI_OPTIONS), NUM_TOKENS), max_size=4),
       base=hs.booleans())
def test_cli_exit_0_or_2_with_one_line(cmd, opts, base):
    import io

    from frontal.cli import main

    argv = [cmd]
    if base:
        argv += ["--mass", "80", "--stiffness", "1e4", "--leg-length", "0.9",
                 "--hip-width", "0.45", "--omega", "25", "--resolution", "0.5"]
    for o, v in opts:
        argv += [o] if o == "--json" else [o, v]
    if cmd == "reproduce":
        argv += ["--check", "--chapter", "99"]  # never runs a chapter
    out, err = io.StringIO(), io.StringIO()
    with bounded(), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as exc:
            code = exc.code
    err = err.getvalue()
    assert code in (0, 2), (argv, code, err)
    assert "Traceback" not in err
    if code == 2:
        assert len(err.strip().splitlines()) <= 3 and "error" in err  # usage + one line


def _log_uniform(lo, hi):
    return hs.floats(math.log10(lo), math.log10(hi)).map(lambda e: 10.0 ** e)


@given(mass=_log_uniform(1e-5, 1e6), omega_n=_log_uniform(0.1, 1e4),
       leg_length=_log_uniform(1e-3, 1e3), hip_ratio=_log_uniform(1e-3, 3.0),
       torso=hs.floats(0, 2), model=CHEAP_MODELS, omega_ratio=_log_uniform(0.1, 10.0))
def test_orbits_over_the_parameter_space(mass, omega_n, leg_length, hip_ratio, torso, model,
                                         omega_ratio):
    """Extreme but allowed bodies: a result that passes the checks, or a ValueError."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # wide hips warn
        kind, p = outcome(ModelParams, mass=mass, stiffness=mass * omega_n ** 2,
                          leg_length=leg_length, hip_width=hip_ratio * leg_length,
                          torso_offset=torso * leg_length)
    if kind != "ok":
        return
    check_params(p)
    omega = omega_ratio * (p.natural_frequency + p.pendulum_frequency)
    kind, r = outcome(periodic_orbit, p, model, omega, describe_orbit=False)
    if kind == "ok":
        check_orbit(r, model, omega)
