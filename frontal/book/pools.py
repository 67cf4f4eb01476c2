"""One process pool per process for the studies a chapter run computes.

Every sweep of :mod:`frontal.analysis.sweeps` that is given no executor starts
its own process pool (:func:`frontal.analysis.sweeps.process_pool`) and shuts
it down at its end; a chapter whose studies run a few dozen sweeps starts as
many pools, and every fresh worker pays again for what the first tasks of a
process load (compiled code, imports, pages touched after the fork).

:func:`shared` is a context manager that, while it is active, hands those
sweeps one pool kept for the whole process instead: it installs a
:func:`frontal.analysis.sweeps.pool_provider`, so each sweep's ``process_pool``
warms the engines as before and returns a view of the shared pool whose
``shutdown`` leaves it running. The pool is started at
the first sweep, replaced if it breaks (a lost worker), and ended when the
process exits. Which items a worker computes never changes a row (a row
depends only on its item), so the results are the same as with fresh pools.

It is switched on only where :data:`ENV` is set (``python -m frontal
reproduce`` sets it for the chapters it runs); :mod:`frontal.book.cache`
enters it around each study's computation.
"""
from __future__ import annotations

import atexit
import concurrent.futures as cf
import contextlib
import os
import threading

ENV = "FRONTAL_SHARED_POOL"
"""Environment variable: ``1`` makes :func:`shared` active in this process."""

_LOCK = threading.Lock()
_POOL: cf.ProcessPoolExecutor | None = None
STATS = {"requested": 0, "started": 0}
"""Pools the sweeps asked for, and pools actually started, in this process."""


def enabled() -> bool:
    """Whether :data:`ENV` asks for one shared pool in this process."""
    return os.environ.get(ENV, "").strip().lower() in ("1", "true", "yes", "on")


class _View(cf.Executor):
    """The shared pool as a sweep sees it: ``submit`` goes to the pool, ``shutdown`` does not."""

    def __init__(self, pool: cf.ProcessPoolExecutor):
        self._pool = pool
        self._max_workers = pool._max_workers

    def submit(self, fn, /, *args, **kwargs):
        return self._pool.submit(fn, *args, **kwargs)

    def shutdown(self, wait=True, *, cancel_futures=False):  # the pool outlives the sweep
        pass


def _workers(max_workers) -> int:
    return max_workers or os.cpu_count() or 1


def pool(max_workers=None) -> cf.ProcessPoolExecutor:
    """The process's shared pool (started, or restarted if broken, here)."""
    global _POOL
    from ..analysis import sweeps

    with _LOCK:
        if _POOL is None or getattr(_POOL, "_broken", False) \
                or getattr(_POOL, "_shutdown_thread", False):
            if _POOL is not None:
                _POOL.shutdown(wait=False, cancel_futures=True)
            _POOL = sweeps.new_process_pool(max_workers=_workers(max_workers), warm=())
            STATS["started"] += 1
        return _POOL


def close() -> None:
    """End the shared pool (if any); the next sweep under :func:`shared` starts a new one."""
    global _POOL
    with _LOCK:
        p, _POOL = _POOL, None
    if p is not None:
        p.shutdown(wait=True, cancel_futures=True)


atexit.register(close)


def provide(max_workers=None, warm=None):
    """The pool provider that :func:`shared` installs: a view of the shared pool."""
    from ..analysis import sweeps

    STATS["requested"] += 1
    sweeps.warm_engines(sweeps.ENGINE_MODELS if warm is None else warm)
    p = pool()
    if _workers(max_workers) != p._max_workers:  # another size: a pool of its own, as before
        STATS["started"] += 1
        return sweeps.new_process_pool(max_workers=max_workers, warm=())
    return _View(p)


@contextlib.contextmanager
def shared(active: bool | None = None):
    """Within this block, sweeps without an executor share one process pool.

    ``active``: default :func:`enabled`; ``False`` leaves the sweeps as they are.
    Re-entrant; not meant for several threads running sweeps at once.
    """
    if not (enabled() if active is None else active):
        yield
        return
    from ..analysis import sweeps

    with sweeps.pool_provider(provide):
        yield
