"""frontal.analysis.sweeps: serial vs dask cluster, resumable checkpoints, recorded failures."""
import math
import os

import numpy as np
import pandas as pd
import pytest
from pathlib import Path

import frontal.analysis.search as search
import frontal.analysis.sweeps as sw
from frontal import BENCHMARK
from frontal.analysis.sweeps import load_checkpoint, map_points, sweep

FAST = dict(resolution=0.2)
POINTS = [BENCHMARK.replace(stiffness=k) for k in (10_000.0, 12_000.0, 14_000.0)]
TOO_SOFT = dict(mass=80.0, stiffness=500.0, leg_length=0.9, hip_width=0.45)  # l_eq < 0


def _drop_timing(df):
    return df.drop(columns=["time_s"]).reset_index(drop=True)


@pytest.fixture(scope="module")
def serial_result():
    return sweep(POINTS + [TOO_SOFT], "fixed_hip", executor="serial", progress=False, **FAST)


def test_serial_sweep_physics_and_failure(serial_result):
    df = serial_result
    assert len(df) == 4
    ok = df.iloc[:3]
    assert ok.ok.all() and ok.found.all()
    # a stiffer leg (higher omega_n) needs a higher stride frequency (paper eq. 4)
    assert np.all(np.diff(ok.omega_min.to_numpy()) > 0.5)
    assert ok.stiffness.tolist() == [10_000.0, 12_000.0, 14_000.0]
    assert (ok.crossing == "flip").all()
    # the invalid point is recorded with its reason, not raised
    bad = df.iloc[3]
    assert not bad.ok and not bad.found and math.isnan(bad.omega_min)
    assert "stiffness" in bad.reason and bad.stiffness == 500.0


def test_dask_cluster_gives_the_same_table(serial_result):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        df = sweep(POINTS + [TOO_SOFT], "fixed_hip", executor=client.get_executor(),
                   progress=False, batch_size=1, **FAST)
    pd.testing.assert_frame_equal(_drop_timing(df), _drop_timing(serial_result))


# --------------------------------------------------------------------------- checkpoints
CALLS = []


def _square(x):
    CALLS.append(x)
    if x == 3:
        raise ValueError("three is not allowed")
    return {"x": x, "y": x * x}


def _square_interrupted(x):
    if x == 6:
        raise KeyboardInterrupt  # as if the user pressed Ctrl-C here
    return _square(x)


def test_map_points_records_failures_in_order():
    CALLS.clear()
    df = map_points(_square, [5, 3, 1], executor="serial", progress=False)
    assert df.x.tolist()[0] == 5 and df.ok.tolist() == [True, False, True]
    assert df.y.tolist()[0] == 25 and df.y.tolist()[2] == 1
    assert "ValueError" in df.reason[1] and "three" in df.reason[1]
    assert CALLS == [5, 3, 1]


def test_resume_skips_finished_points(tmp_path):
    ck = tmp_path / "ck.pkl"
    items = list(range(10))
    CALLS.clear()
    with pytest.raises(KeyboardInterrupt):
        map_points(_square_interrupted, items, executor="serial", progress=False,
                   checkpoint=ck, batch_size=1, checkpoint_interval=0)
    _, rows = load_checkpoint(ck)
    assert sorted(rows) == [repr(i) for i in range(6)]  # everything before the interrupt
    CALLS.clear()
    df = map_points(_square, items, executor="serial", progress=False, checkpoint=ck,
                    batch_size=1, checkpoint_interval=0)
    assert CALLS == [6, 7, 8, 9]  # finished points are not recomputed
    assert df.y.tolist()[:3] == [0, 1, 4] and df.y.tolist()[9] == 81
    assert not df.ok[3] and "three" in df.reason[3]  # the checkpointed failure is kept
    CALLS.clear()
    again = map_points(_square, items, executor="serial", progress=False, checkpoint=ck)
    assert CALLS == []
    pd.testing.assert_frame_equal(again, df)


def test_interrupted_write_leaves_old_checkpoint(tmp_path, monkeypatch):
    ck = tmp_path / "ck.pkl"
    map_points(_square, [0, 1], executor="serial", progress=False, checkpoint=ck)
    before = ck.read_bytes()

    real_fdopen = os.fdopen

    class HalfFile:
        """Writes half of what it is given, then the disk fills up."""

        def __init__(self, fh):
            self.fh = fh

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.fh.close()

        def write(self, data):
            self.fh.write(data[: len(data) // 2])
            raise OSError(28, "No space left on device")

    def fdopen(fd, mode):  # only the checkpoint's own folder is full
        full = Path(os.readlink(f"/proc/self/fd/{fd}")).parent == tmp_path
        return HalfFile(real_fdopen(fd, mode)) if full else real_fdopen(fd, mode)

    monkeypatch.setattr(sw.os, "fdopen", fdopen)
    monkeypatch.setattr(sw, "SCRATCH_DIR", tmp_path / "scratch")
    with pytest.warns(RuntimeWarning, match="scratch"):
        df = map_points(_square, [0, 1, 2, 4], executor="serial", progress=False, checkpoint=ck)
    monkeypatch.undo()
    assert list(df.y) == [0, 1, 4, 16]  # the computed rows are returned
    assert ck.read_bytes() == before
    _, rows = load_checkpoint(ck)
    assert sorted(rows) == ["0", "1"]
    assert sorted(os.listdir(tmp_path)) == ["ck.pkl", "scratch"]  # no temporary file left
    (rescued,) = (tmp_path / "scratch").iterdir()
    _, rows = load_checkpoint(rescued)
    assert sorted(rows) == ["0", "1", "2", "4"]


def test_sweep_resume_and_settings_guard(tmp_path, monkeypatch):
    ck = tmp_path / "sweep.pkl"
    first = sweep(POINTS[:2], "fixed_hip", executor="serial", progress=False, checkpoint=ck,
                  **FAST)
    calls = []
    real = search.min_stride_frequency

    def counting(params, *a, **k):
        calls.append(params.stiffness)
        return real(params, *a, **k)

    monkeypatch.setattr(search, "min_stride_frequency", counting)
    df = sweep(POINTS, "fixed_hip", executor="serial", progress=False, checkpoint=ck, **FAST)
    assert calls == [14_000.0]
    pd.testing.assert_frame_equal(df.iloc[:2].reset_index(drop=True), first)
    # another resolution must not reuse these rows
    with pytest.raises(ValueError, match="different settings"):
        sweep(POINTS, "fixed_hip", executor="serial", progress=False, checkpoint=ck,
              resolution=0.05)


def test_default_process_pool_matches_serial():
    items = list(range(12))
    par = map_points(_square, items, progress=False, batch_size=2)  # ProcessPoolExecutor
    ser = map_points(_square, items, executor="serial", progress=False)
    pd.testing.assert_frame_equal(_drop_timing(par), _drop_timing(ser))
    assert par.ok.sum() == 11


def test_warm_engines_calls_each_warmer_once_per_process_and_never_raises():
    from frontal.analysis import sweeps as sw

    calls = []

    def warmer():
        calls.append(1)

    def broken():
        calls.append("broken")
        raise RuntimeError("a warmer that fails must not stop a sweep")

    sw.warm_engines((warmer, broken, "no_such_model"))
    sw.warm_engines((warmer, broken))
    import multiprocessing as mp
    expected = [1, "broken"] if mp.get_start_method() == "fork" else []
    assert calls == expected
