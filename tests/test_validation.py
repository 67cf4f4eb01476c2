"""The validation layer: each defect class of hostile input, at its root."""
import math
import subprocess
import sys
import warnings

import pandas as pd
import pytest

from frontal import BENCHMARK, ModelParams
from frontal.dynamics import validation
from frontal.analysis.maps import stability_map
from frontal.dynamics.models import get_model
from frontal.analysis.orbits import periodic_orbit
from frontal.analysis.search import min_stride_frequency
from frontal.analysis.sweeps import load_checkpoint, sweep

BASE = dict(mass=80.0, stiffness=1e4, leg_length=0.9, hip_width=0.45)


# ---------------------------------------------------------------- silent wrong results
@pytest.mark.parametrize("word, value", [("false", False), ("False", False), ("TRUE", True),
                                         (True, True), (False, False)])
def test_chapter_flags_from_a_shell(word, value):
    p = validation.chapter_parameters(recompute=word, quick=word)
    assert p["recompute"] is value and p["quick"] is value


@pytest.mark.parametrize("bad", ["no", "0", "", 1, 0, None, "yes"])
def test_chapter_flags_refuse_other_values(bad):
    with pytest.raises(ValueError, match="recompute"):
        validation.chapter_parameters(recompute=bad)


def test_cache_takes_only_booleans(tmp_path):
    from frontal.book.cache import cached

    with pytest.raises(ValueError, match="recompute must be True or False"):
        cached("k", {}, lambda: pd.DataFrame({"a": [1]}), recompute="false", directory=tmp_path)
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("model, control", [("fixed_hip", {"kpp": 150}),
                                            ("fixed_ankle", {"KP": 300}),
                                            ("extended", {"kp": 150})])
def test_misspelt_control_key_is_refused_by_every_model(model, control):
    with pytest.raises(ValueError, match="known keys"):
        get_model(model).default_gains(BENCHMARK, control)


@pytest.mark.parametrize("kw", [dict(rtol=-1e-6), dict(rtol=0, atol=0), dict(rtol=1e-20),
                                dict(atol=-1.0), dict(rtol=math.nan)])
def test_bad_tolerances(kw):
    with pytest.raises(ValueError, match="tol"):
        periodic_orbit(BENCHMARK, "fixed_hip", 20.0, **kw)


@pytest.mark.parametrize("kw, name", [(dict(step=math.nan), "step"), (dict(step=0), "step"),
                                      (dict(step=-1.0), "step"),
                                      (dict(resolution=1e-20), "resolution"),
                                      (dict(resolution=0), "resolution"),
                                      (dict(omega_max=math.inf), "omega_max"),
                                      (dict(omega_min=50.0, omega_max=30.0), "omega_min"),
                                      (dict(step=1e-9), "step")])
def test_search_options_that_would_hang_or_mislead(kw, name):
    with pytest.raises(ValueError, match=name):
        min_stride_frequency(BENCHMARK, "fixed_hip", **kw)


# ---------------------------------------------------------------- clear errors
def test_negative_gain_names_the_gain():
    with pytest.raises(ValueError, match=r"control\['kp'\].*allowed range \[0, inf\)"):
        periodic_orbit(BENCHMARK, "fixed_hip", 20.0, control={"kp": -10})


@pytest.mark.parametrize("field, value", [("mass", True), ("mass", 1e-300), ("mass", "80"),
                                          ("stiffness", None), ("hip_width", math.inf),
                                          ("leg_length", -0.9), ("profile", 3)])
def test_model_params_refuses(field, value):
    with pytest.raises(ValueError, match=field):
        ModelParams(**{**BASE, field: value})


def test_hip_width_beyond_leg_length_warns():
    with pytest.warns(UserWarning, match="hip_width"):
        ModelParams(**{**BASE, "hip_width": 1.2})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ModelParams(**BASE)


@pytest.mark.parametrize("model, omegas, match", [("fixd_hip", [20.0], "model"),
                                                  ("fixed_hip", [math.nan], "omegas"),
                                                  ("fixed_hip", [-3.0], "omegas")])
def test_stability_map_errors(model, omegas, match):
    with pytest.raises(ValueError, match=match):
        stability_map(BENCHMARK, model, omegas, executor="serial", progress=False,
                      hip_width=[0.45])


def test_failed_map_column_keeps_its_grid_value():
    # a hip width that ModelParams refuses: the column fails, its value stays in the table
    df = stability_map(BENCHMARK, "fixed_hip", [25.0, 30.0], executor="serial", progress=False,
                       leg_length=[0.9, 2000.0])
    bad = df[df.leg_length == 2000.0]
    assert len(bad) == 2 and (bad.status == -1).all() and bad.reason.str.contains("leg_length").all()
    assert (df[df.leg_length == 0.9].status == 0).all()


def test_corrupt_checkpoint_names_the_file(tmp_path):
    p = tmp_path / "ck.pkl"
    p.write_bytes(b"\x80\x05garbage")
    with pytest.raises(ValueError, match="ck.pkl"):
        load_checkpoint(p)


@pytest.mark.parametrize("kw, name", [(dict(batch_size=0), "batch_size"),
                                      (dict(batch_size=1.5), "batch_size"),
                                      (dict(max_pending=-1), "max_pending"),
                                      (dict(checkpoint_interval=math.nan), "checkpoint_interval"),
                                      (dict(resolution=0), "resolution"),
                                      (dict(control={"kpp": 1}), "known keys")])
def test_sweep_options(kw, name):
    with pytest.raises(ValueError, match=name):
        sweep([BENCHMARK], "fixed_hip", executor="serial", progress=False, **kw)


def test_sweep_unknown_keyword_is_a_type_error():
    with pytest.raises(TypeError, match="resoluton"):
        sweep([BENCHMARK], "fixed_hip", executor="serial", progress=False, resoluton=0.1)


# ---------------------------------------------------------------- one bad point
def test_none_and_text_points_become_error_rows():
    df = sweep([BENCHMARK, None, "abc", {"mass": 80.0}], "fixed_hip", executor="serial",
               progress=False, resolution=0.5)
    assert len(df) == 4
    assert df.ok.tolist() == [True, False, False, False]
    assert df.found.tolist()[0]
    assert "hip_width" in df.reason[3] or "stiffness" in df.reason[3]


# ---------------------------------------------------------------- command line
def _cli(*args):
    return subprocess.run([sys.executable, "-m", "frontal", *args], capture_output=True,
                          text=True, timeout=300)


BASE_ARGS = ["--mass", "80", "--stiffness", "1e4", "--leg-length", "0.9", "--hip-width", "0.45"]


@pytest.mark.parametrize("extra, word", [(["--resolution", "1e-20"], "resolution"),
                                         (["--mass", "nan"], "mass"),
                                         (["--control", "-5"], "kp"),
                                         (["--model", "fixd-hip"], "model")])
def test_cli_bad_values_exit_2_one_line(extra, word):
    r = _cli("min-frequency", *BASE_ARGS, *extra)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and word in r.stderr


def test_reproduce_chapter_matching():
    from frontal.book.reproduce import _select, chapters

    chs = chapters()
    assert [c.stem for c in _select(chs, ["3"])] == ["03_mass_inertia"]
    assert [c.stem for c in _select(chs, ["13"])] == ["13_design"]
    assert [c.stem for c in _select(chs, ["05_hip_width"])] == ["05_hip_width"]
    r = _cli("reproduce", "--chapter", "99", "--no-build")
    assert r.returncode == 2 and "matches no chapter" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


# ---------------------------------------------------------------- committed data/
@pytest.fixture
def fake_repo(tmp_path, monkeypatch):
    """The committed data/ and the untracked quick/scratch directories, in a temp dir."""
    from frontal.book import cache as C

    dirs = {n: tmp_path / n for n in ("data", "quick", "scratch")}
    monkeypatch.setattr(C, "DATA_DIR", dirs["data"])
    monkeypatch.setattr(C, "QUICK_DIR", dirs["quick"])
    monkeypatch.setattr(C, "SCRATCH_DIR", dirs["scratch"])
    import frontal.book.claims as claims

    monkeypatch.setattr(claims, "QUICK_DIR", dirs["quick"])
    monkeypatch.setattr(claims, "SCRATCH_DIR", dirs["scratch"])
    monkeypatch.delenv("FRONTAL_DATA", raising=False)
    monkeypatch.setattr(C, "_RECOMPUTE_REQUESTED", False)
    return dirs


def _files(d):
    return sorted(p.name for p in d.iterdir()) if d.exists() else []


def test_quick_and_normal_runs_never_write_committed_data(fake_repo, capsys):
    from frontal.book import cache as C
    from frontal.book import claims

    frame = lambda: pd.DataFrame({"a": [1.0]})  # noqa: E731
    C.cached("s", {"n": 1}, frame, quick=True)
    C.cached("s", {"n": 1}, frame, quick=True, recompute=True)
    row = {"id": "C1", "paper": "p", "ours": "o", "difference": "", "verdict": "partly",
           "criterion": "c"}
    claims.record([row], chapter="03", quick=True)
    assert _files(fake_repo["data"]) == []
    assert _files(fake_repo["quick"]) == ["claims.quick.csv", "s.quick.csv", "s.quick.json"]
    # a full run that did not ask for a recompute: the result goes to scratch, with a note
    e = C.cached("s", {"n": 1}, frame)
    assert not e.hit and "data/ is rewritten only by" in capsys.readouterr().err
    claims.record([row], chapter="03")
    assert _files(fake_repo["data"]) == []
    assert _files(fake_repo["scratch"]) == ["claims.csv", "s.csv", "s.json"]
    assert C.cached("s", {"n": 1}, frame).hit  # reused from scratch
    # the why sentences follow the ledger's policy (a quick run once wrote them into data/)
    why = {"id": "C1", "verdict": "partly", "why": "because", "section": "s"}
    claims.record_why([why], quick=True)
    claims.record_why([why])
    assert _files(fake_repo["data"]) == []
    assert "claims_why.quick.csv" in _files(fake_repo["quick"])
    assert "claims_why.csv" in _files(fake_repo["scratch"])
    # an explicit full recompute writes data/, and the ledger follows it
    C.cached("s", {"n": 1}, frame, recompute=True)
    claims.record([row], chapter="03")
    claims.record_why([why])
    assert _files(fake_repo["data"]) == ["claims.csv", "claims_why.csv", "s.csv", "s.json"]


def test_relative_frontal_data_is_pinned(monkeypatch, tmp_path):
    import os

    from frontal.book import cache as C
    from frontal.book import reproduce

    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("FRONTAL_DATA", "rel/data")
    assert C.data_dir() == tmp_path / "rel" / "data"
    monkeypatch.setattr(reproduce, "check", lambda: 0)
    assert reproduce.main(["--check"]) == 0
    assert os.environ["FRONTAL_DATA"] == str(tmp_path / "rel" / "data")


def test_run_chapter_refuses_stray_parameters():
    from frontal.book.reproduce import ROOT, run_chapter

    with pytest.raises(ValueError, match="no parameter"):
        run_chapter(ROOT / "book" / "04_stiffness.ipynb", ROOT / "_build" / "x",
                    extra={"recompte": True})
    with pytest.raises(ValueError, match="recompute"):
        run_chapter(ROOT / "book" / "04_stiffness.ipynb", ROOT / "_build" / "x",
                    recompute="false")


@pytest.mark.parametrize("d, rg", [(1e-38, 0.0), (1e-8, 0.0), (0.0, 1e-9)])
def test_nearly_singular_fixed_ankle_is_refused(d, rg):
    # found by the property test: such bodies made the integrator divide by zero
    p = ModelParams(**{**BASE, "torso_offset": d, "gyration_radius": rg})
    with pytest.raises(ValueError, match="singular"):
        periodic_orbit(p, "fixed_ankle", 20.0)


@pytest.mark.parametrize("kw, name", [({"resolution": 0.0}, "resolution"),
                                      ({"resolution": float("nan")}, "resolution"),
                                      ({"resolution": 1e-30}, "resolution"),
                                      ({"lo": -0.1}, "lo"), ({"hi": float("inf")}, "hi")])
def test_min_hip_width_refuses_unresolvable_brackets(kw, name):
    # resolution = 0 used to bisect forever
    from frontal import min_hip_width

    with pytest.raises(ValueError, match=name):
        min_hip_width(ModelParams(**BASE), "fixed_hip", **kw)


@pytest.mark.parametrize("kw, name", [({"rtol": 1e-2}, "rtol"), ({"atol": 0.5}, "atol"),
                                      ({"rtol": 0.5, "atol": 0.5}, "rtol")])
def test_tolerances_too_loose_to_resolve_a_cycle_are_refused(kw, name):
    # rtol = 0.5 once let Newton stop at a residual of 1.8 (the map's "noise") and call it an orbit
    with pytest.raises(ValueError, match=name):
        periodic_orbit(ModelParams(**BASE), "fixed_hip", 20.0, **kw)
