"""Fault tests: killed runs resume to the same result, damaged caches are detected,
reported and recomputed, and two writers at once lose nothing.

Every run here is cheap (tiny sweeps of a cheap function); the random kill
times come from a fixed seed, so a failure can be replayed.
"""
from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pandas as pd
import pytest

from frontal.book import cache as C
from frontal.book import claims

ROOT = Path(__file__).resolve().parent.parent
RNG = random.Random(20260101)


def _env(**extra):
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    env.pop("FRONTAL_DATA", None)
    env.update({k: str(v) for k, v in extra.items()})
    return env


def _start(code: str, **env):
    return subprocess.Popen([sys.executable, "-c", textwrap.dedent(code)], env=_env(**env),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _run(code: str, timeout=120, **env):
    p = _start(code, **env)
    out, err = p.communicate(timeout=timeout)
    assert p.returncode == 0, err
    return out, err


# --------------------------------------------------------------------------- sweeps
SWEEP = """
import os, sys, time
from frontal.analysis.sweeps import map_points

def slow_square(x):
    time.sleep(0.02)
    with open(os.environ["PIDS"], "a") as fh:
        fh.write(f"{os.getpid()}\\n")
    return {"x": x, "y": x * x, "odd": x % 2 == 1}

if __name__ == "__main__":
    ex = None if os.environ.get("POOL") == "1" else "serial"
    kw = {"max_workers": 2} if ex is None else {}
    df = map_points(slow_square, list(range(60)), executor=ex, progress=False,
                    checkpoint=os.environ["CKPT"], checkpoint_interval=0, batch_size=2)
    df.drop(columns=["time_s"]).to_json(os.environ["OUT"], orient="records")
"""


def _sweep_script(tmp_path):
    script = tmp_path / "sweep_script.py"
    script.write_text(SWEEP)
    return script


def _sweep(tmp_path, name, kill_after=None, sig=signal.SIGKILL, pool=False):
    script = _sweep_script(tmp_path)
    env = _env(CKPT=tmp_path / f"{name}.ckpt", OUT=tmp_path / f"{name}.json",
               PIDS=tmp_path / f"{name}.pids", POOL="1" if pool else "0")
    p = subprocess.Popen([sys.executable, str(script)], env=env, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    if kill_after is None:
        _, err = p.communicate(timeout=300)
        assert p.returncode == 0, err
        return pd.read_json(tmp_path / f"{name}.json", orient="records")
    # wait until the run has done some work (its checkpoint exists), then kill it
    t_end = time.monotonic() + 120
    while not (tmp_path / f"{name}.ckpt").exists() and time.monotonic() < t_end \
            and p.poll() is None:
        time.sleep(0.01)
    time.sleep(kill_after)
    p.send_signal(sig)
    p.communicate(timeout=60)
    return None


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    return _sweep(tmp_path_factory.mktemp("ref"), "ref")


@pytest.mark.parametrize("run", range(4))
def test_killed_sweep_resumes_to_the_same_table(tmp_path, reference, run):
    sig = [signal.SIGKILL, signal.SIGINT][run % 2]
    for _ in range(2):  # killed twice at random points, then left to finish
        _sweep(tmp_path, "run", kill_after=RNG.uniform(0.0, 0.6), sig=sig)
    df = _sweep(tmp_path, "run")
    pd.testing.assert_frame_equal(df, reference)
    # nothing computed twice after a clean stop: every point once in the final run's rows
    assert df.x.tolist() == list(range(60))


def test_killed_parent_takes_its_pool_workers_along(tmp_path, reference):
    _sweep(tmp_path, "pool", kill_after=0.5, sig=signal.SIGKILL, pool=True)
    pids = {int(x) for x in (tmp_path / "pool.pids").read_text().split()}
    parent_gone = time.monotonic() + 15
    alive = set(pids)
    while alive and time.monotonic() < parent_gone:
        time.sleep(0.2)
        alive = {pid for pid in alive if _alive(pid)}
    assert not alive, f"orphaned workers {sorted(alive)}"
    df = _sweep(tmp_path, "pool", pool=True)
    pd.testing.assert_frame_equal(df, reference)


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie is dead for our purpose
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split()[2] != "Z"
    except OSError:
        return True


# --------------------------------------------------------------------------- chapter recompute
RECOMPUTE = """
import os, time
import pandas as pd
from frontal.book.cache import cached

def compute():
    time.sleep(float(os.environ["SLEEP"]))
    return pd.DataFrame({"omega": [float(i) / 7 for i in range(2000)], "tag": "new"})

e = cached("study", {"n": 2000}, compute, recompute=os.environ.get("RECOMPUTE") == "1",
           directory=os.environ["DIR"])
print(e.hit)
"""


@pytest.mark.parametrize("run", range(4))
def test_killed_recompute_leaves_old_or_new_cache(tmp_path, run):
    old = pd.DataFrame({"omega": [1.0], "tag": "old"})
    C.cached("study", {"n": 2000}, lambda: old, directory=tmp_path)
    p = _start(RECOMPUTE, DIR=tmp_path, SLEEP=0.3, RECOMPUTE=1)
    time.sleep(RNG.uniform(0.2, 1.2))  # during the import, the computation or the write
    p.send_signal(signal.SIGKILL)
    p.communicate(timeout=60)
    entry, state = C.Cache("study", directory=tmp_path).inspect({"n": 2000})
    assert entry is not None and state == "current", state  # the old table or the new one
    assert set(entry.frame.tag) in ({"old"}, {"new"})
    assert len(entry.frame) == (1 if set(entry.frame.tag) == {"old"} else 2000)
    out, _ = _run(RECOMPUTE, DIR=tmp_path, SLEEP=0.0, RECOMPUTE=1)
    fresh = C.Cache("study", directory=tmp_path).load({"n": 2000})
    assert set(fresh.frame.tag) == {"new"} and len(fresh.frame) == 2000


# --------------------------------------------------------------------------- damaged caches
def _frame():
    return pd.DataFrame({"omega": [1.5, 2.5], "name": ["a", "b"]})


CORRUPTIONS = {
    "meta null": ("json", b"null"),
    "meta list": ("json", b"[]"),
    "meta number": ("json", b"3"),
    "meta bad utf-8": ("json", b"\xff\xfe{\x00"),
    "meta truncated": ("json", None),
    "meta no checksum": ("json", b'{"parameters": {"n": 1}}'),
    "meta wrong sha": ("json", "sha"),
    "meta deleted": ("json", "delete"),
    "table truncated": ("csv", None),
    "table garbage": ("csv", b"\x00\x01\x02"),
    "table deleted": ("csv", "delete"),
    "table empty": ("csv", b""),
}


@pytest.mark.parametrize("kind", sorted(CORRUPTIONS))
def test_damaged_cache_is_reported_and_recomputed(tmp_path, kind, capsys):
    C.cached("k", {"n": 1}, _frame, directory=tmp_path)
    suffix, payload = CORRUPTIONS[kind]
    path = tmp_path / f"k.{suffix}"
    if payload == "delete":
        path.unlink()
    elif payload == "sha":
        meta = json.loads(path.read_text())
        meta["sha256"] = "0" * 64
        path.write_text(json.dumps(meta))
    elif payload is None:
        path.write_bytes(path.read_bytes()[: len(path.read_bytes()) // 2])
    else:
        path.write_bytes(payload)
    capsys.readouterr()
    calls = []
    e = C.cached("k", {"n": 1}, lambda: calls.append(1) or _frame(), directory=tmp_path)
    err = capsys.readouterr().err
    assert not e.hit and calls == [1]
    pd.testing.assert_frame_equal(e.frame, _frame())
    lines = [ln for ln in err.splitlines() if "frontal.book.cache" in ln]
    if kind != "meta deleted":  # a table without a record is damaged too
        assert len(lines) == 1 and "damaged" in lines[0], err
    assert C.cached("k", {"n": 1}, _frame, directory=tmp_path).hit


@pytest.mark.parametrize("payload", [b"\x80\x05garbage", b"", b"\x80\x04N."])
def test_damaged_checkpoint_is_named(tmp_path, payload):
    from frontal.analysis.sweeps import map_points

    ck = tmp_path / "points.ckpt"
    ck.write_bytes(payload)
    with pytest.raises(ValueError, match="points.ckpt"):
        map_points(abs, [1, 2], executor="serial", progress=False, checkpoint=ck)


# --------------------------------------------------------------------------- two writers
LEDGER = """
import os, time
from frontal.book import claims
t0 = float(os.environ["T0"])
while time.time() < t0:
    time.sleep(0.001)
ids = os.environ["IDS"].split(",")
for i in range(int(os.environ["N"])):
    for cid in ids:
        claims.record([{"id": cid, "paper": "p", "ours": str(i), "difference": "",
                        "verdict": "reproduced", "criterion": "c"}], chapter=os.environ["CH"],
                      directory=os.environ["DIR"])
"""


@pytest.mark.parametrize("run", range(2))
def test_two_chapters_record_the_ledger_at_once(tmp_path, run):
    t0 = time.time() + 3.0
    a = _start(LEDGER, T0=t0, IDS="C1,C2,C3", N=8, CH="03", DIR=tmp_path)
    b = _start(LEDGER, T0=t0, IDS="C10,C11", N=8, CH="07", DIR=tmp_path)
    for p in (a, b):
        _, err = p.communicate(timeout=120)
        assert p.returncode == 0, err
    df = claims.load(directory=tmp_path)
    assert sorted(df.id) == sorted(["C1", "C2", "C3", "C10", "C11"])
    assert set(df.ours) == {"7"}


CACHE_WRITER = """
import os, time
import pandas as pd
from frontal.book.cache import cached
t0 = float(os.environ["T0"])
while time.time() < t0:
    time.sleep(0.001)

def compute():
    with open(os.environ["LOG"], "a") as fh:
        fh.write("computed\\n")
    time.sleep(0.3)
    return pd.DataFrame({"writer": [os.environ["W"]] * 500, "v": range(500)})

e = cached("shared", {"n": 500}, compute, directory=os.environ["DIR"])
print(e.frame.writer.iloc[0], e.hit)
"""


@pytest.mark.parametrize("run", range(2))
def test_two_processes_writing_one_cache(tmp_path, run):
    t0 = time.time() + 3.0
    log = tmp_path / "log.txt"
    ps = [_start(CACHE_WRITER, T0=t0, W=w, LOG=log, DIR=tmp_path) for w in "AB"]
    outs = []
    for p in ps:
        out, err = p.communicate(timeout=120)
        assert p.returncode == 0, err
        outs.append(out.split())
    # one computed, the other waited for the lock and read the result
    assert log.read_text().count("computed") == 1
    assert outs[0][0] == outs[1][0] and sorted(o[1] for o in outs) == ["False", "True"]
    entry, state = C.Cache("shared", directory=tmp_path).inspect({"n": 500})
    assert entry is not None and set(entry.frame.writer) == {outs[0][0]}


PARENT = """
import os, subprocess, sys
env = {**os.environ, "FRONTAL_PARENT_PID": str(os.getpid())}
child = ("from frontal.analysis.sweeps import tie_to_parent; tie_to_parent(); "
         "import time; time.sleep(120)")
p = subprocess.Popen([sys.executable, "-c", child], env=env)
open(os.environ["PIDS"], "w").write(str(p.pid))
p.wait()
"""


def test_killed_parent_takes_its_commands_along(tmp_path):
    """A command started with FRONTAL_PARENT_PID (as the design study starts ``python -m
    frontal design``) ends when that process is killed."""
    from frontal.analysis.sweeps import PARENT_ENV

    assert PARENT_ENV == "FRONTAL_PARENT_PID"  # the name the script below sets
    script = tmp_path / "parent.py"
    script.write_text(PARENT)
    pids = tmp_path / "child.pids"
    p = subprocess.Popen([sys.executable, str(script)], env=_env(PIDS=pids))
    t_end = time.monotonic() + 60
    while not pids.exists() and time.monotonic() < t_end:
        time.sleep(0.01)
    time.sleep(1.5)  # the child has imported the package and tied itself to the parent
    child = int(pids.read_text())
    assert _alive(child)
    p.send_signal(signal.SIGKILL)
    p.wait(timeout=30)
    t_end = time.monotonic() + 15
    while _alive(child) and time.monotonic() < t_end:
        time.sleep(0.1)
    assert not _alive(child), "the command outlived its parent"


def test_commands_tie_themselves_to_the_parent(monkeypatch):
    import frontal.analysis.sweeps as sweeps
    import frontal.cli as cli

    calls = []
    monkeypatch.setattr(sweeps, "tie_to_parent", lambda: calls.append(1))
    assert cli.main(["min-frequency", "--mass", "-1", "--stiffness", "1", "--leg-length", "1",
                     "--hip-width", "0.4"]) == 2
    assert calls == [1]


def test_design_study_hands_its_pid_to_the_commands(monkeypatch):
    import frontal.book.studies_maps as SM
    from frontal.analysis.sweeps import PARENT_ENV

    seen = []

    def fake_run(cmd, **kw):
        seen.append(kw["env"].get(PARENT_ENV))
        return subprocess.CompletedProcess(cmd, 0, stdout="[]", stderr="")

    monkeypatch.setattr(SM.subprocess, "run", fake_run)
    SM._run_design({"a": ({"mass": 80.0}, "x"), "b": ({"mass": 90.0}, "y")}, "fixed-hip")
    assert seen == [str(os.getpid())] * 2
