"""Parameter sweeps on many cores or a cluster, with progress and resumable checkpoints.

:func:`map_points` is the generic layer: it applies a picklable function to
many items on any :class:`concurrent.futures.Executor` (a local process pool by
default, ``dask.distributed.Client(...).get_executor()`` for a cluster, or
``"serial"``), in batches so that per-task overhead stays small, and keeps
only the returned rows (small dicts). :func:`sweep` is a thin layer on it
that runs :func:`frontal.analysis.search.min_stride_frequency` for each
:class:`~frontal.dynamics.params.ModelParams`.

Checkpoints
-----------
With ``checkpoint=path`` every finished row is recorded under its item's key.
The file is JSON lines (a header with the settings, then one line per row;
:func:`checkpoint_bytes`), so loading one never runs code. One sweep at a time
writes a checkpoint: a second sweep given the same file while the first runs
is refused with :class:`CheckpointInUse` (a lock outside the checkpoint's
folder). The checkpoint's folder is checked before anything is computed (a
``ValueError`` naming it when it cannot be written); a write that fails later
(a full disk) does not lose the rows: they are returned, and written to
:data:`SCRATCH_DIR` (named in a warning). The file is rewritten atomically (a temporary file in the same directory,
flushed and fsynced, then :func:`os.replace`), so a crash or an interrupt at
any moment leaves either the old or the new complete file, never a half
written one. Rewrites are throttled to one per ``checkpoint_interval``
seconds (and one at the end, also on an interrupt or an error), so a long
sweep does not spend its time rewriting the file. A rerun with the same
checkpoint skips every point already in it.

Failures
--------
An exception raised by the function for one item is caught in the worker and
recorded as that item's row (``ok = False``, ``error`` = the exception,
``reason`` = ``"error: ..."``); it is deterministic, so it is checkpointed. A
failure of the worker itself (a killed process, a lost cluster worker) is
recorded for the items of that batch too, but not checkpointed, so a rerun
tries them again.
"""
from __future__ import annotations

import concurrent.futures as cf
import contextlib
import functools
import math
import hashlib
import json
import os
import tempfile
import time
import traceback
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd

CHECKPOINT_VERSION = 2


class SerialExecutor(cf.Executor):
    """An executor that runs each task at once in the calling process (debugging, profiling).

    An exception goes into the returned future; ``KeyboardInterrupt`` and
    ``SystemExit`` propagate at once, so Ctrl-C stops a serial sweep.
    """

    _max_workers = 1

    def submit(self, fn, /, *args, **kwargs):
        f = cf.Future()
        try:
            f.set_result(fn(*args, **kwargs))
        except Exception as exc:  # noqa: BLE001 - handed to the caller via the future
            f.set_exception(exc)
        return f


# ---------------------------------------------------------------------------
# checkpoint file
# ---------------------------------------------------------------------------
CHECKPOINT_FORMAT = "frontal.analysis.sweeps checkpoint"
"""First line's ``format`` field of a checkpoint file (JSON lines)."""

LOCK_DIR = Path(tempfile.gettempdir()) / "frontal-locks"
"""Lock files of checkpoints in use live here, never beside the checkpoint."""

SCRATCH_DIR = Path(tempfile.gettempdir()) / "frontal-scratch"
"""Where a checkpoint goes when its own path cannot be written after the rows were computed."""


class CheckpointInUse(RuntimeError):
    """Another sweep (in this or another process) is writing the same checkpoint file."""


def _encode(obj):
    """``obj`` as plain JSON: containers and non-JSON scalars tagged, so loading restores them.

    Dicts become ``{"__dict__": [[key, value], ...]}`` (any keys), tuples
    ``{"__tuple__": [...]}``, non-finite floats ``{"__float__": "nan"}``,
    complex numbers ``{"__complex__": [re, im]}``, numpy arrays
    ``{"__array__": [...], "dtype": ...}``; anything else is kept as its
    ``repr`` (``{"__repr__": ...}``). Nothing in the file is ever executed.
    """
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, np.generic):
        obj = obj.item()
        if not isinstance(obj, (bool, int, float, complex, str)):
            return {"__repr__": repr(obj)}
        return _encode(obj)
    if isinstance(obj, int):
        return obj
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else {"__float__": repr(obj)}
    if isinstance(obj, complex):
        return {"__complex__": [_encode(obj.real), _encode(obj.imag)]}
    if isinstance(obj, tuple):
        return {"__tuple__": [_encode(v) for v in obj]}
    if isinstance(obj, list):
        return [_encode(v) for v in obj]
    if isinstance(obj, Mapping):
        return {"__dict__": [[_encode(k), _encode(v)] for k, v in obj.items()]}
    if isinstance(obj, np.ndarray):
        return {"__array__": _encode(obj.tolist()), "dtype": str(obj.dtype)}
    return {"__repr__": repr(obj)}


def _decode(obj):
    """Inverse of :func:`_encode` (pure data: lists, dicts, numbers, strings)."""
    if isinstance(obj, list):
        return [_decode(v) for v in obj]
    if not isinstance(obj, dict):
        return obj
    if "__dict__" in obj:
        return {_hashable(_decode(k)): _decode(v) for k, v in obj["__dict__"]}
    if "__tuple__" in obj:
        return tuple(_decode(v) for v in obj["__tuple__"])
    if "__float__" in obj:
        return float(obj["__float__"])
    if "__complex__" in obj:
        re_, im = (_decode(v) for v in obj["__complex__"])
        return complex(re_, im)
    if "__array__" in obj:
        return np.asarray(_decode(obj["__array__"]), dtype=np.dtype(str(obj["dtype"])))
    if "__repr__" in obj:
        return str(obj["__repr__"])
    raise ValueError(f"unknown tag(s) {sorted(obj)}")


def _hashable(v):
    return tuple(_hashable(x) for x in v) if isinstance(v, list) else v


def checkpoint_bytes(meta: dict, rows: dict) -> bytes:
    """A checkpoint as JSON lines: a header with the settings, then one line per row."""
    lines = [json.dumps({"format": CHECKPOINT_FORMAT, "version": CHECKPOINT_VERSION,
                         "meta": _encode(meta)}, allow_nan=False)]
    lines += [json.dumps({"key": _encode(k), "row": _encode(r)}, allow_nan=False)
              for k, r in rows.items()]
    return ("\n".join(lines) + "\n").encode()


def atomic_write_bytes(path, payload: bytes) -> None:
    """Write ``payload`` to ``path`` so that the file is always complete (temp file + os.replace)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(payload)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def load_checkpoint(path) -> tuple[dict, dict]:
    """``(meta, rows)`` stored in checkpoint ``path``; empty if there is no file yet.

    ``rows`` maps each finished item's key to its row. The file is JSON lines
    (:func:`checkpoint_bytes`): reading it never runs code. A file that is not
    such a checkpoint (an older binary one too) is refused with a ``ValueError``
    naming it.
    """
    path = Path(path)
    if not path.exists():
        return {}, {}
    if not path.is_file():
        raise ValueError(f"checkpoint {path} is not a file")
    what = (f"checkpoint {path} is not a frontal.analysis.sweeps checkpoint (JSON lines, "
            f"version {CHECKPOINT_VERSION}); delete it or use another file")
    try:
        text_ = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError:
        raise ValueError(what) from None
    lines = text_.splitlines()
    try:
        head = json.loads(lines[0]) if lines else None
    except json.JSONDecodeError:
        raise ValueError(what) from None
    if not isinstance(head, dict) or head.get("format") != CHECKPOINT_FORMAT \
            or head.get("version") != CHECKPOINT_VERSION:
        raise ValueError(what)
    try:
        meta = _decode(head.get("meta", {"__dict__": []}))
        rows = {}
        for ln in lines[1:]:
            rec = json.loads(ln)
            key, row = _hashable(_decode(rec["key"])), _decode(rec["row"])
            if not isinstance(row, dict):
                raise ValueError("a row is not a dict")
            rows[key] = row
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"checkpoint {path} is damaged and cannot be read "
                         f"({type(exc).__name__}: {exc}); delete it to start afresh") from None
    if not isinstance(meta, dict):
        raise ValueError(what)
    return meta, rows


class _Checkpoint:
    """The rows of one sweep and their checkpoint file, held under a lock for the sweep's run."""

    def __init__(self, path, meta, interval):
        from ..dynamics import validation

        self.path = None if path is None else Path(path).expanduser().absolute()
        # the settings as a round trip through the file gives them back
        self.meta = _decode(_encode(dict(meta or {})))
        self.interval = float(interval)
        self.rows = {}
        self.dirty = False
        self.last = time.monotonic()
        self.writes = 0
        self.error = None
        self._lock_fd = None
        if self.path is None:
            return
        if self.path.is_dir():
            raise ValueError(f"checkpoint {self.path} is a directory, not a file")
        # where the rows go is checked before any is computed
        validation.writable_directory("checkpoint folder", self.path.parent)
        if self.path.exists() and not os.access(self.path, os.W_OK):
            raise ValueError(f"checkpoint {self.path} is not writable")
        self._lock()
        try:
            old_meta, rows = load_checkpoint(self.path)
            if rows and old_meta != self.meta:
                raise ValueError(
                    f"checkpoint {self.path} was made with different settings:\n"
                    f"  stored {old_meta!r}\n  now    {self.meta!r}\n"
                    "use another checkpoint file or delete this one")
        except BaseException:
            self.release()
            raise
        self.rows = rows

    def _lock(self):
        try:
            import fcntl
        except ImportError:  # pragma: no cover - not POSIX: no cross-process lock
            return
        LOCK_DIR.mkdir(parents=True, exist_ok=True)
        tag = hashlib.sha1(str(self.path).encode()).hexdigest()[:16]
        fd = os.open(LOCK_DIR / f"checkpoint-{tag}.lock", os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise CheckpointInUse(f"checkpoint {self.path} is in use by another sweep; wait for "
                                  "it to end or give this one another checkpoint file") from None
        self._lock_fd = fd

    def release(self):
        if self._lock_fd is not None:
            os.close(self._lock_fd)  # closing releases the lock
            self._lock_fd = None

    def add(self, key, row):
        self.rows[key] = row
        self.dirty = True

    def maybe_flush(self):
        if time.monotonic() - self.last >= self.interval:
            self.flush()

    def flush(self, final=False):
        """Rewrite the file. A write error is kept, not raised, until the end; then the rows
        go to :data:`SCRATCH_DIR` (named in a warning) so that nothing computed is lost."""
        if self.path is None or not self.dirty:
            return
        payload = checkpoint_bytes(self.meta, self.rows)
        try:
            atomic_write_bytes(self.path, payload)
        except OSError as exc:
            self.error = exc
            if final:
                self._rescue(payload)
            return
        self.error = None
        self.dirty = False
        self.last = time.monotonic()
        self.writes += 1

    def _rescue(self, payload):
        import warnings

        where = SCRATCH_DIR / f"{self.path.name}.{os.getpid()}.{int(time.time())}.jsonl"
        try:
            atomic_write_bytes(where, payload)
            msg = (f"could not write checkpoint {self.path} ({self.error}); its rows are in "
                   f"{where} (and in the returned table)")
        except OSError as exc:
            msg = (f"could not write checkpoint {self.path} ({self.error}) nor {where} ({exc}); "
                   "its rows are only in the returned table")
        warnings.warn(msg, RuntimeWarning, stacklevel=3)
        self.rescued = where


# ---------------------------------------------------------------------------
# workers
# ---------------------------------------------------------------------------
def _error_row(exc: BaseException, where: str) -> dict:
    return {"ok": False, "reason": f"{where}: {type(exc).__name__}: {exc}",
            "error": "".join(traceback.format_exception_only(type(exc), exc)).strip()}


def _run_batch(func, batch):
    """Run ``func`` on each ``(index, item)``; an exception becomes that item's error row."""
    out = []
    for i, item in batch:
        t0 = time.perf_counter()
        try:
            row = func(item)
            if not isinstance(row, Mapping):
                raise TypeError(f"the function must return a dict row, got {type(row).__name__}")
            row = dict(row)
            row.setdefault("ok", True)
        except Exception as exc:  # noqa: BLE001 - recorded, never raised
            row = _error_row(exc, "error")
        row["time_s"] = time.perf_counter() - t0
        out.append((i, row))
    return out


def _die_with_parent(parent_pid: int) -> None:
    """Process-pool initializer: end this worker when the parent process goes away.

    On Linux the kernel sends SIGTERM at the parent's death (``PR_SET_PDEATHSIG``);
    elsewhere, and as a fallback, a daemon thread polls the parent's pid.
    """
    import signal
    import threading

    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGTERM), 0, 0, 0)  # PR_SET_PDEATHSIG
    except Exception:  # noqa: BLE001 - not Linux: the thread below does it
        pass
    if os.getppid() != parent_pid:  # the parent died before prctl took effect
        os._exit(1)

    def watch():
        while True:
            time.sleep(1.0)
            if os.getppid() != parent_pid:
                os._exit(1)

    threading.Thread(target=watch, daemon=True, name="frontal-parent-watch").start()


ENGINE_MODELS = ("fixed_hip", "fixed_ankle", "extended")
_WARM: set = set()


def warm_engines(models=ENGINE_MODELS) -> None:
    """Load the compiled engines of ``models`` into this process.

    ``models``: model names, or callables that call the compiled code to load
    (each called once per process).

    numba loads each compiled function from its on-disk cache at its first
    call, about a second of CPU per model family. A process pool that forks
    its workers from a warm process hands them the loaded code; from a cold
    one, every worker of every pool loads it again (a study that runs a dozen
    sweeps spent half its time there). One periodic orbit per model, once per
    process; a no-op where pools do not fork.
    """
    import multiprocessing as mp

    if mp.get_start_method() != "fork":  # the method the default pool will use
        return
    from ..dynamics.params import BENCHMARK
    from .orbits import periodic_orbit

    for m in models:
        name = f"{m.__module__}.{m.__qualname__}" if callable(m) else m
        if name in _WARM or not (callable(m) or m in ENGINE_MODELS):
            continue
        _WARM.add(name)
        try:
            m() if callable(m) else periodic_orbit(BENCHMARK, m, 20.0)
        except Exception:  # noqa: BLE001 - warming is an optimisation, never an error
            pass


PARENT_ENV = "FRONTAL_PARENT_PID"
"""Environment variable: a process id. A ``python -m frontal`` command started with it ends
when that process does (the design study runs its commands so)."""


def tie_to_parent() -> None:
    """End this process when the process named by :data:`PARENT_ENV` ends (if it is set)."""
    parent = os.environ.get(PARENT_ENV, "").strip()
    if parent.isdigit():
        _die_with_parent(int(parent))


_POOL_PROVIDER = []
"""The active :func:`pool_provider` (innermost last)."""


@contextlib.contextmanager
def pool_provider(provider):
    """Within this block, :func:`process_pool` returns ``provider(max_workers, warm)``.

    For a caller that keeps one pool for many sweeps (:mod:`frontal.book.pools`):
    the provider may hand out a view of a long-lived pool whose ``shutdown`` leaves
    it running. Blocks nest; the innermost provider is used.
    """
    _POOL_PROVIDER.append(provider)
    try:
        yield
    finally:
        _POOL_PROVIDER.remove(provider)


def new_process_pool(max_workers=None, warm=ENGINE_MODELS) -> cf.ProcessPoolExecutor:
    """A fresh process pool whose workers end when this process ends (even on SIGKILL).

    ``warm``: models whose engines are loaded here first, so the forked
    workers inherit them (:func:`warm_engines`); ``()`` for none.
    """
    warm_engines(warm)
    return cf.ProcessPoolExecutor(max_workers=max_workers or os.cpu_count() or 1,
                                  initializer=_die_with_parent, initargs=(os.getpid(),))


def process_pool(max_workers=None, warm=ENGINE_MODELS) -> cf.Executor:
    """The pool a sweep given no executor runs on: a fresh one (:func:`new_process_pool`),
    or what the active :func:`pool_provider` hands out. The sweep shuts it down at its end."""
    if _POOL_PROVIDER:
        return _POOL_PROVIDER[-1](max_workers, warm)
    return new_process_pool(max_workers, warm)


def _n_workers(executor) -> int:
    for attr in ("_max_workers", "max_workers"):
        n = getattr(executor, attr, None)
        if isinstance(n, int) and n > 0:
            return n
    client = getattr(executor, "_client", None)  # dask ClientExecutor
    if client is not None:
        try:
            return max(1, sum(client.nthreads().values()))
        except Exception:  # noqa: BLE001
            pass
    return os.cpu_count() or 1


def _default_key(item):
    return repr(item)


def map_points(func, items, executor=None, progress=True, checkpoint=None, key=None,
               batch_size=None, meta=None, checkpoint_interval=5.0, desc=None,
               max_pending=None, warm=ENGINE_MODELS) -> pd.DataFrame:
    """Apply ``func`` to every item in parallel, one row per item.

    Parameters
    ----------
    func : callable
        ``func(item) -> dict``, picklable (a module-level function or a
        :func:`functools.partial` of one) when the executor uses processes.
    items : iterable
        The points. Items with equal keys are computed once.
    executor : concurrent.futures.Executor or "serial", optional
        Default: a :class:`~concurrent.futures.ProcessPoolExecutor` with
        ``os.cpu_count()`` workers, created and shut down here. A
        ``dask.distributed`` cluster: ``Client(...).get_executor()``.
        A given executor is left running.
    progress : bool
        Show a tqdm bar (points done, rate, time left).
    checkpoint : path, optional
        Resumable checkpoint file (see the module docstring).
    key : callable, optional
        ``key(item) -> hashable`` naming an item in the checkpoint; default
        ``repr(item)``.
    batch_size : int, optional
        Items per task; default about 1/4 of an even share per worker, at
        most 16, so per-task overhead is small while the load still balances.
    meta : dict, optional
        Settings stored with the checkpoint; resuming with different ``meta``
        raises ``ValueError`` (so a checkpoint is never mixed across settings).
    checkpoint_interval : float
        Minimum seconds between checkpoint rewrites (0: after every batch).
    desc : str, optional
        Progress-bar label.
    max_pending : int, optional
        Batches in flight at once (default 4 per worker), which bounds memory.
    warm : tuple of str
        Models whose engines are loaded before the default pool forks its
        workers (:func:`warm_engines`); ignored for a given executor.

    Returns
    -------
    pandas.DataFrame
        One row per item, in the order of ``items``, with the columns of the
        returned dicts plus ``ok`` (False for a failure), ``reason``/``error``
        for failures and ``time_s`` (seconds spent on the item).
    """
    from tqdm.auto import tqdm

    from ..dynamics import validation

    if not callable(func):
        raise ValueError(f"func must be callable, got {func!r}")
    opts = validation.sweep_options(batch_size=batch_size, checkpoint_interval=checkpoint_interval,
                                    max_pending=max_pending, progress=progress)
    batch_size, max_pending = opts["batch_size"], opts["max_pending"]
    checkpoint_interval = opts["checkpoint_interval"]
    if executor is not None and executor != "serial" and not hasattr(executor, "submit"):
        raise ValueError(f"executor must be None, 'serial' or a concurrent.futures.Executor, "
                         f"got {executor!r}")
    try:
        items = list(items)
    except TypeError:
        raise ValueError(f"items must be an iterable of points, got {items!r}") from None
    key = key or _default_key
    keys = [key(it) for it in items]
    ckpt = _Checkpoint(checkpoint, meta, checkpoint_interval)
    try:
        results = {}  # key -> row, this run
        todo = []
        seen = set()
        for i, (k, it) in enumerate(zip(keys, items)):
            if k in ckpt.rows or k in seen:
                continue
            seen.add(k)
            todo.append((i, it))
        n_total = len(set(keys))
        own = executor is None
        if executor == "serial":
            executor = SerialExecutor()
        elif own and todo:
            executor = process_pool(warm=warm)
        workers = _n_workers(executor) if todo else 1
        if batch_size is None:
            batch_size = max(1, min(16, math.ceil(len(todo) / (4 * workers))))
        batches = [todo[j:j + batch_size] for j in range(0, len(todo), batch_size)]
        if isinstance(executor, SerialExecutor):
            max_pending = 1  # run and record one batch at a time
        max_pending = max_pending or 4 * workers
        bar = tqdm(total=n_total, initial=n_total - len(todo), disable=not progress,
                   desc=desc, unit="pt", smoothing=0.1, dynamic_ncols=True)
    except BaseException:
        ckpt.release()
        raise
    pending = {}
    nxt = 0
    try:
        while nxt < len(batches) or pending:
            while nxt < len(batches) and len(pending) < max_pending:
                batch = batches[nxt]
                nxt += 1
                try:
                    fut = executor.submit(_run_batch, func, batch)
                except Exception as exc:  # noqa: BLE001 - e.g. a broken process pool
                    for i, _ in batch:
                        results[keys[i]] = _error_row(exc, "worker failure")
                    bar.update(len(batch))
                    continue
                pending[fut] = batch
            if not pending:
                continue
            done, _ = cf.wait(list(pending), return_when=cf.FIRST_COMPLETED)
            for fut in done:
                batch = pending.pop(fut)
                try:
                    out = fut.result()
                    for i, row in out:
                        results[keys[i]] = row
                        ckpt.add(keys[i], row)
                except Exception as exc:  # noqa: BLE001 - worker lost: record, don't checkpoint
                    for i, _ in batch:
                        results[keys[i]] = _error_row(exc, "worker failure")
                bar.update(len(batch))
            ckpt.maybe_flush()
    except BaseException:
        for fut in pending:
            fut.cancel()
        raise
    finally:
        bar.close()
        try:
            ckpt.flush(final=True)
        finally:
            ckpt.release()
            if own and isinstance(executor, cf.Executor):
                executor.shutdown(wait=True, cancel_futures=True)
    rows = []
    for k in keys:
        row = results.get(k)
        if row is None:
            row = ckpt.rows[k]
        rows.append(row)
    return pd.DataFrame.from_records(rows)


# ---------------------------------------------------------------------------
# minimum stride frequency sweep
# ---------------------------------------------------------------------------
SEARCH_KEYS = ("control", "omega_max", "omega_min", "step", "resolution", "rtol", "atol")
"""Keyword arguments of :func:`sweep` passed on to the search."""
MAP_KEYS = ("batch_size", "checkpoint_interval", "desc", "max_pending")
"""Keyword arguments of :func:`sweep` passed on to :func:`map_points`."""


def _check_search_kwargs(model, kwargs):
    """Options shared by every point are checked once, before any point runs."""
    from ..dynamics import validation
    from ..dynamics.params import BENCHMARK

    validation.search_kwargs("sweep()", kwargs, SEARCH_KEYS + MAP_KEYS)
    validation.model(model).default_gains(BENCHMARK, kwargs.get("control"))
    if kwargs.get("omega_max") is not None:  # otherwise it depends on the point
        validation.search_options(omega_max=kwargs["omega_max"], omega_min=kwargs.get("omega_min"),
                                  step=kwargs.get("step"), resolution=kwargs.get("resolution", 0.01))
    else:
        validation.number("resolution", kwargs.get("resolution", 0.01), 0, None, lo_open=True)
        if kwargs.get("step") is not None:
            validation.number("step", kwargs["step"], 0, None, lo_open=True)


def _as_params(point):
    from ..dynamics.params import ModelParams

    if isinstance(point, ModelParams):
        return point
    if isinstance(point, Mapping):
        return ModelParams.from_dict(dict(point))
    raise TypeError(f"a sweep point must be ModelParams or a dict, got {type(point).__name__}")


def _point_fields(point) -> dict:
    from ..dynamics.params import ModelParams

    if isinstance(point, Mapping):
        return dict(point)
    if isinstance(point, ModelParams):
        return point.to_dict()
    return {"point": repr(point)}  # not a point at all: kept for its error row


def min_frequency_row(point, model="fixed_hip", kwargs=None) -> dict:
    """One sweep row: the parameters' fields and ``min_stride_frequency(...).to_dict()``.

    Parameters
    ----------
    point : ModelParams or dict
        Parameters (a dict is validated by :meth:`ModelParams.from_dict`).
    model : str
    kwargs : dict, optional
        Passed to :func:`frontal.analysis.search.min_stride_frequency`.
    """
    from .search import min_stride_frequency

    row = _point_fields(point)
    try:
        res = min_stride_frequency(_as_params(point), model, **(kwargs or {}))
    except Exception as exc:  # noqa: BLE001 - keep the parameters in the error row
        row.update({"model": model, "omega_min": math.nan, "found": False})
        row.update(_error_row(exc, "error"))
        return row
    row.update(res.to_dict())
    row["ok"] = True
    return row


def _params_key(point):
    """Key of a sweep point: all ModelParams fields (defaults filled in) when valid."""
    try:
        fields = _as_params(point).to_dict()
    except Exception:  # noqa: BLE001 - an invalid point is keyed by what was given
        fields = _point_fields(point)
    return tuple(sorted((str(k), repr(v)) for k, v in fields.items()))


def sweep(params_list, model="fixed_hip", executor=None, progress=True, checkpoint=None,
          **kwargs) -> pd.DataFrame:
    """omega_s,min for each parameter set, in parallel.

    Parameters
    ----------
    params_list : iterable of ModelParams (or dicts of their fields)
    model : str
        ``"fixed_hip"``, ``"fixed_ankle"`` or ``"extended"``.
    executor, progress, checkpoint
        See :func:`map_points`. The checkpoint remembers ``model`` and
        ``kwargs``; resuming with other settings raises ``ValueError``.
    **kwargs
        Passed to :func:`frontal.analysis.search.min_stride_frequency` (``control``,
        ``resolution``, ``omega_max``, ...) and, for the keys
        ``batch_size``, ``checkpoint_interval``, ``desc`` and ``max_pending``,
        to :func:`map_points`.

    Returns
    -------
    pandas.DataFrame
        One row per point: the :class:`ModelParams` fields, the fields of
        :meth:`MinFrequencyResult.to_dict` (``omega_min`` in rad/s, ``found``,
        ``crossing``, ``reason``, ...), ``ok`` (False when the point raised;
        ``reason`` then says why) and ``time_s``.
    """
    from ..dynamics import validation
    from ..dynamics.models import Model, canonical_name
    from ..dynamics.params import ModelParams

    if isinstance(params_list, (ModelParams, Mapping, str, bytes)) or params_list is None:
        raise ValueError("params_list must be an iterable of ModelParams (or dicts of their "
                         f"fields), got {params_list!r:.80}")
    mp_kw = {k: kwargs.pop(k) for k in ("batch_size", "checkpoint_interval", "desc",
                                         "max_pending") if k in kwargs}
    model = model.name if isinstance(model, Model) else canonical_name(
        validation.text("model", model))
    _check_search_kwargs(model, kwargs)
    func = functools.partial(min_frequency_row, model=model, kwargs=kwargs)
    meta = {"task": "min_stride_frequency", "model": model, "kwargs": repr(sorted(kwargs.items()))}
    mp_kw.setdefault("desc", f"omega_min {model}")
    return map_points(func, params_list, executor=executor, progress=progress,
                      checkpoint=checkpoint, key=_params_key, meta=meta, warm=(model,), **mp_kw)


__all__ = ["map_points", "sweep", "min_frequency_row", "SerialExecutor", "load_checkpoint",
           "atomic_write_bytes", "checkpoint_bytes", "CheckpointInUse", "process_pool", "new_process_pool", "pool_provider",
           "warm_engines"]
