"""Bad input, third round: every entry point refuses the same bad value the same way,
checkpoints are data, no computed result is lost to a write error, the CLI ends cleanly.

Fault tests: a crafted checkpoint (no code runs), two writers on one checkpoint, a
read-only results folder and checkpoint path, ``reproduce --check`` with a cache
deleted or truncated, a closed pipe.
"""
from __future__ import annotations

import json
import math
import os
import pickle
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd
import pytest
from hypothesis import given
from hypothesis import strategies as hs

from frontal import BENCHMARK, min_hip_width, min_stride_frequency, periodic_orbit, predict, simulate
from frontal.analysis import sweeps as sw
from frontal.analysis.design import design_table
from frontal.book import cache as C
from frontal.dynamics import validation

ROOT = Path(__file__).resolve().parents[1]
PY = sys.executable
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}
ORBIT = ["orbit", "--model", "fixed-hip", "--mass", "80", "--stiffness", "10000",
         "--leg-length", "0.9", "--hip-width", "0.45", "--omega", "20", "--json"]


REFUSAL_S = 20.0
"""A refusal comes before any computation: a call still running after this was accepted."""


class _Accepted(Exception):
    pass


def _refusal(fn, *a, **kw):
    """The exception type and message of a refused call (an accepted call fails the test)."""
    def alarm(*_):
        raise _Accepted(f"{getattr(fn, '__name__', fn)} accepted {a} {kw} and computes")

    old = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, REFUSAL_S)
    try:
        fn(*a, **kw)
    except (ValueError, TypeError) as exc:
        return type(exc), str(exc)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    raise AssertionError(f"{getattr(fn, '__name__', fn)} accepted {a} {kw}")


# ------------------------------------------------------------------ one rule everywhere
TOL_CALLS = {
    "periodic_orbit": lambda **kw: periodic_orbit(BENCHMARK, "fixed_hip", 20.0, **kw),
    "simulate": lambda **kw: simulate(BENCHMARK, "fixed_hip", 20.0, strides=0.1, **kw),
    "min_stride_frequency": lambda **kw: min_stride_frequency(BENCHMARK, "fixed_hip", **kw),
    "min_hip_width": lambda **kw: min_hip_width(BENCHMARK, "fixed_hip", **kw),
    "sweep": lambda **kw: sw.sweep([BENCHMARK], "fixed_hip", executor="serial", progress=False,
                                   **kw),
    "design_table": lambda **kw: design_table(BENCHMARK, models=["fixed_hip"], **kw),
}

BAD_TOLERANCE = hs.one_of(hs.floats(allow_nan=True, allow_infinity=True).filter(
    lambda v: not (validation.MIN_RTOL <= v <= validation.MAX_TOL)),
    hs.sampled_from([True, "1e-8", -1.0, 0.5, 1e-20]))


@given(value=BAD_TOLERANCE, name=hs.sampled_from(["rtol", "atol"]))
def test_a_bad_tolerance_gets_the_same_refusal_everywhere(value, name):
    if name == "atol" and isinstance(value, float) and 0 < value <= validation.MAX_TOL:
        return  # a valid atol (below MIN_RTOL is fine for atol)
    got = {where: _refusal(call, **{name: value}) for where, call in TOL_CALLS.items()}
    assert len(set(got.values())) == 1, got
    (kind, msg), = set(got.values())
    assert kind is ValueError and name in msg


BAD_FLAGS = hs.sampled_from(["false", "true", 0, 1, None, "no", 1.0])


@given(value=BAD_FLAGS)
def test_booleans_are_booleans_everywhere(value):
    got = {"min_stride_frequency(refine)": _refusal(min_stride_frequency, BENCHMARK, refine=value),
           "simulate(stop_on_early_touchdown)": _refusal(
               simulate, BENCHMARK, strides=0.1, stop_on_early_touchdown=value),
           "periodic_orbit(multipliers)": _refusal(periodic_orbit, BENCHMARK, multipliers=value)}
    for where, (kind, msg) in got.items():
        assert kind is ValueError and "must be True or False" in msg, (where, msg)


@given(params=hs.sampled_from([BENCHMARK.to_dict(), None, "BENCHMARK", 80.0, [80, 1e4]]))
def test_params_must_be_model_params_everywhere(params):
    calls = [lambda: predict.min_stride_frequency(params), lambda: predict.min_hip_width(params),
             lambda: predict.dimensionless_prediction(params),
             lambda: predict.dimensionless_frequency(params, 20.0),
             lambda: simulate(params), lambda: periodic_orbit(params),
             lambda: min_stride_frequency(params), lambda: min_hip_width(params),
             lambda: design_table(params, models=["fixed_hip"])]
    got = {_refusal(c)[1] for c in calls}
    assert len(got) == 1 and "params must be a frontal.ModelParams" in got.pop()


@given(omega=hs.sampled_from([-1.0, 0.0, math.nan, math.inf, "20", None, True]))
def test_a_bad_stride_frequency_gets_the_same_refusal_everywhere(omega):
    got = {_refusal(predict.dimensionless_frequency, BENCHMARK, omega),
           _refusal(simulate, BENCHMARK, "fixed_hip", omega),
           _refusal(periodic_orbit, BENCHMARK, "fixed_hip", omega)}
    assert len(got) == 1, got
    kind, msg = got.pop()
    assert kind is ValueError and msg.startswith("omega")


@given(state=hs.sampled_from([[math.nan] * 5, [0.0] * 4, "x", {"a": 1}, [[0.0] * 5]]))
def test_simulate_refuses_a_bad_state(state):
    kind, msg = _refusal(simulate, BENCHMARK, state=state)
    assert kind is ValueError and "state" in msg


@pytest.mark.parametrize("strides", [0, -1, math.inf, 10**6, True, "4"])
def test_simulate_strides_are_bounded(strides):
    kind, msg = _refusal(simulate, BENCHMARK, strides=strides)
    assert kind is ValueError and "strides" in msg


@given(models=hs.sampled_from(["fixed_hp", ["fixed_hp"], [], ["fixed_hip", 3], 3, {"a": 1},
                               b"fixed_hip"]))
def test_design_table_models_are_model_names(models):
    kind, msg = _refusal(design_table, BENCHMARK, models=models)
    assert kind is ValueError and "model" in msg


def test_design_table_takes_one_name_as_a_list_of_one():
    assert validation.model_names("fixed-hip") == ["fixed_hip"]
    assert validation.model_names(["fixed_hip", "fixed-hip"]) == ["fixed_hip"]


@pytest.mark.parametrize("call", [
    lambda: min_hip_width(BENCHMARK, omgea_max=30.0),
    lambda: design_table(BENCHMARK, models=["fixed_hip"], resolutoin=0.1),
    lambda: sw.sweep([BENCHMARK], executor="serial", progress=False, resolutoin=0.1),
    lambda: validation.chapter_parameters(nmodels=3)])
def test_unknown_keywords_are_a_type_error_naming_them(call):
    kind, msg = _refusal(call)
    assert kind is TypeError and ("omgea_max" in msg or "resolutoin" in msg or "nmodels" in msg)


@given(value=hs.sampled_from([2.5, "2.5", -1, 0, 10**6, 10**9, True, "many", math.nan]),
       name=hs.sampled_from(["n_models", "n_validation", "strides"]))
def test_chapter_counts_are_bounded_integers(value, name):
    kind, msg = _refusal(validation.chapter_parameters, **{name: value})
    assert kind is ValueError and msg.startswith(name)


@pytest.mark.parametrize("value, want", [("3", 3), (3.0, 3), (" 7 ", 7), (None, None)])
def test_chapter_counts_from_a_shell(value, want):
    assert validation.chapter_parameters(n_models=value)["n_models"] == want


@pytest.mark.parametrize("tol", [0.9, 0.5, 1e-3, 2e-5])
def test_loosest_tolerance_never_passes_a_guess_off_as_an_orbit(tol):
    kind, msg = _refusal(periodic_orbit, BENCHMARK, "fixed_hip", 20.0, tol=tol)
    assert kind is ValueError and "tol" in msg


def test_loosest_accepted_tolerance_still_converges():
    r = periodic_orbit(BENCHMARK, "fixed_hip", 20.0, tol=validation.MAX_ORBIT_TOL)
    ref = periodic_orbit(BENCHMARK, "fixed_hip", 20.0)
    assert r.exists and r.residual <= validation.MAX_ORBIT_TOL
    assert abs(r.max_multiplier - ref.max_multiplier) < 1e-3


def test_sweep_refuses_up_front_what_every_point_would_refuse():
    kind, msg = _refusal(sw.sweep, [BENCHMARK] * 3, executor="serial", progress=False, rtol=0.5)
    assert kind is ValueError and "rtol" in msg


# ------------------------------------------------------------------ checkpoints are data
class _Boom:
    def __reduce__(self):
        return (os.system, (f"touch {os.environ.get('H5_MARK', '/nonexistent')}",))


def test_a_crafted_checkpoint_runs_no_code(tmp_path, monkeypatch):
    mark = tmp_path / "code-ran"
    monkeypatch.setenv("H5_MARK", str(mark))
    ck = tmp_path / "ck"
    ck.write_bytes(pickle.dumps({"version": 1, "meta": {}, "rows": {"x": _Boom()}}))
    with pytest.raises(ValueError, match="not a frontal.analysis.sweeps checkpoint"):
        sw.map_points(abs, [1], executor="serial", progress=False, checkpoint=ck)
    assert not mark.exists()


def test_checkpoint_round_trip_keeps_types(tmp_path):
    rows = {("a", 1): {"x": 1.5, "nan": math.nan, "inf": -math.inf, "t": (1, 2), "c": 1j,
                       "d": {3: "three"}, "s": "s", "n": None, "b": True}}
    ck = tmp_path / "ck.jsonl"
    ck.write_bytes(sw.checkpoint_bytes({"m": 1}, rows))
    meta, back = sw.load_checkpoint(ck)
    assert meta == {"m": 1}
    row = back[("a", 1)]
    assert math.isnan(row.pop("nan")) and row == {k: v for k, v in rows[("a", 1)].items()
                                                   if k != "nan"}


def _slow_abs(x):
    time.sleep(0.3)
    return {"y": abs(x)}


def test_two_writers_on_one_checkpoint(tmp_path):
    ck = tmp_path / "ck.jsonl"
    out = {}

    def first():
        out["first"] = sw.map_points(_slow_abs, range(6), executor="serial", progress=False,
                                     checkpoint=ck, checkpoint_interval=0)

    t = threading.Thread(target=first)
    t.start()
    time.sleep(0.5)
    with pytest.raises(sw.CheckpointInUse, match="in use"):
        sw.map_points(_slow_abs, range(10, 16), executor="serial", progress=False, checkpoint=ck)
    t.join()
    _, rows = sw.load_checkpoint(ck)
    assert sorted(rows) == [repr(i) for i in range(6)]  # the first writer's rows, all of them
    # once the first has ended, the second runs and adds its rows
    sw.map_points(_slow_abs, range(10, 12), executor="serial", progress=False, checkpoint=ck)
    assert len(sw.load_checkpoint(ck)[1]) == 8


# ------------------------------------------------------------------ nothing computed is lost
@pytest.fixture
def read_only(tmp_path, monkeypatch):
    """A folder nobody can write to (also when the tests run as root)."""
    d = tmp_path / "ro"
    d.mkdir()
    d.chmod(0o555)
    import tempfile

    real = tempfile.mkstemp

    def mkstemp(*a, dir=None, **kw):
        if dir is not None and Path(dir).absolute() == d:
            raise PermissionError(13, "Permission denied", str(dir))
        return real(*a, dir=dir, **kw)

    monkeypatch.setattr(tempfile, "mkstemp", mkstemp)
    yield d
    d.chmod(0o755)


def test_read_only_results_folder_is_refused_before_computing(read_only):
    calls = []

    def compute():
        calls.append(1)
        return pd.DataFrame({"a": [1.0]})

    with pytest.raises(ValueError, match=f"results folder {read_only} is not writable"):
        C.cached("k", {"n": 1}, compute, directory=read_only)
    assert calls == []


def test_read_only_checkpoint_path_is_refused_before_computing(read_only):
    calls = []
    with pytest.raises(ValueError, match=f"checkpoint folder {read_only} is not writable"):
        sw.map_points(calls.append, [1, 2], executor="serial", progress=False,
                      checkpoint=read_only / "ck.jsonl")
    assert calls == []


def test_failed_cache_write_after_computing_keeps_the_result(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(C, "RESCUE_DIR", tmp_path / "rescue")
    real = C._atomic_write_bytes

    def full_disk(path, payload):
        if path.parent == tmp_path / "data":
            raise OSError(28, "No space left on device")
        return real(path, payload)

    monkeypatch.setattr(C, "_atomic_write_bytes", full_disk)
    e = C.cached("k", {"n": 1}, lambda: pd.DataFrame({"a": [1.0, 2.0]}), directory=tmp_path / "data")
    assert list(e.frame.a) == [1.0, 2.0]
    assert "rescue" in capsys.readouterr().err
    assert (tmp_path / "rescue" / "k.csv").exists()


def test_frontal_data_a_file_is_one_refusal(tmp_path, monkeypatch, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    monkeypatch.setenv("FRONTAL_DATA", str(f))
    with pytest.raises(ValueError, match="not a directory"):
        C.cached("k", {"n": 1}, lambda: pd.DataFrame({"a": [1]}))
    assert "damaged" not in capsys.readouterr().err


# ------------------------------------------------------------------ --check never crashes
def _check(d):
    import io

    from frontal.book import reproduce

    out = io.StringIO()
    rc = reproduce.check(d, out=out)
    return rc, out.getvalue()


KEYS = sorted(p.stem for p in (ROOT / "data").glob("*.json") if p.stem != "claims")


@pytest.mark.parametrize("how", ["deleted", "truncated"])
@pytest.mark.parametrize("key", ["random_models_seed1", "mass_sweep", "branches"])
def test_check_with_a_cache_deleted_or_truncated(tmp_path, key, how):
    d = tmp_path / "data"
    shutil.copytree(ROOT / "data", d)
    if how == "deleted":
        for p in d.glob(key + ".*"):
            p.unlink()
    else:
        t = d / f"{key}.csv"
        t.write_bytes(t.read_bytes()[: t.stat().st_size // 2])
    rc, text = _check(d)
    assert rc == 1
    line = [ln for ln in text.splitlines() if ln.startswith(key + ":")]
    assert line and ("absent" in line[0] if how == "deleted" else "damaged" in line[0])
    n = int(text.strip().splitlines()[-1].split(" of ")[1].split()[0])
    assert n >= len(KEYS)  # every cache listed, whatever the state of the others


@pytest.mark.parametrize("where", ["missing", "file"])
def test_check_with_frontal_data_missing_or_a_file(tmp_path, where):
    d = tmp_path / "nothing"
    if where == "file":
        d.write_text("x")
    rc, text = _check(d)
    assert rc == 1 and "directory" in text.splitlines()[0]
    # the studies that take their robots from the random cohort's cache cannot name their
    # own cache without it: they are listed by study, as not checked
    from_cohort = {"linear_cohort_seed1": "cohort_study", "bounce_width_seed1": "bounce_width_study",
                   "linear_sway_cohort_seed1": "sway_cohort_study"}
    assert all(k in text for k in KEYS if k not in from_cohort)
    assert all(f"{study}(" in text and "not checked" in text for study in from_cohort.values())


def test_a_table_lacking_its_columns_is_damaged_even_with_its_checksum(tmp_path):
    import hashlib

    d = tmp_path / "data"
    shutil.copytree(ROOT / "data", d)
    t = d / "random_models_seed1.csv"
    df = pd.read_csv(t).drop(columns=["model"])
    payload = df.to_csv(index=False, float_format="%.10g").encode()
    t.write_bytes(payload)
    meta = json.loads((d / "random_models_seed1.json").read_text())
    meta["sha256"] = hashlib.sha256(payload).hexdigest()
    (d / "random_models_seed1.json").write_text(json.dumps(meta))
    rc, text = _check(d)
    line = [ln for ln in text.splitlines() if ln.startswith("random_models_seed1:")]
    assert rc == 1 and any("damaged" in ln for ln in line), text


def test_a_record_keeps_its_columns(tmp_path):
    C.cached("k", {"n": 1}, lambda: pd.DataFrame({"a": [1.0], "b": [2.0]}), directory=tmp_path)
    meta = json.loads((tmp_path / "k.json").read_text())
    assert meta["columns"] == ["a", "b"]
    (tmp_path / "k.csv").write_text("a\n1\n")
    meta["sha256"] = __import__("hashlib").sha256(b"a\n1\n").hexdigest()
    (tmp_path / "k.json").write_text(json.dumps(meta))
    entry, state = C.Cache("k", directory=tmp_path).inspect({"n": 1})
    assert entry is None and state.startswith("damaged") and "b" in state


# ------------------------------------------------------------------ the CLI ends cleanly
def test_closed_pipe_is_quiet():
    p = subprocess.Popen([PY, "-m", "frontal", *ORBIT], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, env=ENV, cwd=ROOT)
    p.stdout.close()  # the reader has gone before anything is written
    err = p.stderr.read().decode()
    assert p.wait(timeout=120) != 0
    assert err == "", err


def test_full_disk_is_one_line():
    with open("/dev/full", "w") as full:
        p = subprocess.run([PY, "-m", "frontal", *ORBIT], stdout=full, stderr=subprocess.PIPE,
                           text=True, env=ENV, cwd=ROOT, timeout=120)
    assert p.returncode == 1
    assert len(p.stderr.strip().splitlines()) == 1 and "No space" in p.stderr


def test_reproduce_output_not_a_directory_is_one_line():
    p = subprocess.run([PY, "-m", "frontal", "reproduce", "--output", "/dev/null", "--no-build",
                        "--chapter", "1"], capture_output=True, text=True, env=ENV, cwd=ROOT,
                       timeout=120)
    assert p.returncode == 2
    assert len(p.stderr.strip().splitlines()) == 1 and "/dev/null" in p.stderr


@pytest.mark.parametrize("extra, name", [({"n_models": 2.5}, "n_models"),
                                         ({"n_models": 10**6}, "n_models"),
                                         ({"seed": "one"}, "seed")])
def test_papermill_counts_are_checked_before_a_chapter_runs(extra, name):
    from frontal.book import reproduce

    nb = ROOT / "book" / "07_natural_frequency.ipynb"
    with pytest.raises(ValueError, match=name):
        reproduce.chapter_parameters(nb, extra=extra)
    assert reproduce.chapter_parameters(nb, extra={"n_models": 3})["n_models"] == 3
