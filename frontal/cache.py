"""Result caches under ``data/``: a table plus a JSON metadata record.

A cached result is ``data/<key>.csv`` (or ``.parquet``) beside
``data/<key>.json``, which records the parameters that produced it, the
package version, the git commit, the date and the run time. A chapter asks
:func:`cached` for its result: the file is read when the recorded
parameters equal the requested ones, and recomputed (then rewritten) when
they differ or when ``recompute=True``. Quick runs (small grids, used by CI)
live under their own key (``<key>.quick``), so they never overwrite the
full-size results committed with the book.

Writes are atomic: each file is written to a temporary name in ``data/`` and
moved into place with :func:`os.replace`; the metadata carries the SHA-256 of
the table, so a table and a record from different runs never pass as a
match.
"""
from __future__ import annotations

import datetime as _dt
import hashlib
import io
import json
import math
import os
import subprocess
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

DATA_DIR = Path(__file__).resolve().parent.parent / "data"
"""Default cache directory: ``data/`` at the repository root."""

FORMATS = ("csv", "parquet")


def data_dir(path=None) -> Path:
    """The cache directory: ``path``, else ``$FRONTAL_DATA``, else :data:`DATA_DIR`."""
    if path is not None:
        return Path(path)
    env = os.environ.get("FRONTAL_DATA")
    return Path(env) if env else DATA_DIR


def _normalise(obj):
    """JSON-ready form of parameters, so equal parameters compare equal after a round trip."""
    if hasattr(obj, "to_dict") and not isinstance(obj, (pd.DataFrame, pd.Series)):
        return _normalise(obj.to_dict())
    if isinstance(obj, dict):
        return {str(k): _normalise(v) for k, v in sorted(obj.items(), key=lambda kv: str(kv[0]))}
    if isinstance(obj, (list, tuple, np.ndarray)):
        return [_normalise(v) for v in list(obj)]
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        if not math.isfinite(v):
            return str(v)
        # 12 significant digits: immune to float noise such as 0.1 + 0.2
        return float(f"{v:.12g}")
    if obj is None or isinstance(obj, str):
        return obj
    return str(obj)


def git_commit(repo: Path | None = None) -> str:
    """The current git commit (``"unknown"`` outside a repository)."""
    repo = repo or Path(__file__).resolve().parent.parent
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=repo, capture_output=True,
                             text=True, timeout=10)
        return out.stdout.strip() or "unknown"
    except Exception:  # pragma: no cover - no git
        return "unknown"


def _atomic_write_bytes(path: Path, payload: bytes) -> None:
    """Write ``payload`` to ``path`` via a temporary file and :func:`os.replace`."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".tmp")
    try:
        os.chmod(tmp, 0o644)  # mkstemp creates 0600; caches are shared files
        with os.fdopen(fd, "wb") as fh:
            fh.write(payload)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def _table_bytes(df: pd.DataFrame, fmt: str) -> bytes:
    buf = io.BytesIO()
    if fmt == "csv":
        buf.write(df.to_csv(index=False, float_format="%.10g").encode())
    elif fmt == "parquet":
        df.to_parquet(buf, index=False)
    else:
        raise ValueError(f"format must be one of {FORMATS}, got {fmt!r}")
    return buf.getvalue()


def _read_table(payload: bytes, fmt: str) -> pd.DataFrame:
    if fmt == "csv":
        return pd.read_csv(io.BytesIO(payload))
    return pd.read_parquet(io.BytesIO(payload))


@dataclass
class CacheEntry:
    """A result table and its metadata record."""

    frame: pd.DataFrame
    meta: dict
    hit: bool

    @property
    def runtime(self) -> float:
        """Run time of the computation that produced the table (s)."""
        return float(self.meta.get("runtime_s", math.nan))


class Cache:
    """One cached table, ``<dir>/<key>.<fmt>`` + ``<dir>/<key>.json``.

    Parameters
    ----------
    key : str
        Name of the result (for example ``"mass_sweep"``).
    quick : bool
        Use the separate quick key ``<key>.quick`` (small grids).
    directory : path, optional
        Cache directory (default :func:`data_dir`).
    fmt : {"csv", "parquet"}
    """

    def __init__(self, key: str, quick: bool = False, directory=None, fmt: str = "csv"):
        if fmt not in FORMATS:
            raise ValueError(f"format must be one of {FORMATS}, got {fmt!r}")
        if not key or "/" in key or key.startswith("."):
            raise ValueError(f"invalid cache key {key!r}")
        self.key = key + (".quick" if quick else "")
        self.dir = data_dir(directory)
        self.fmt = fmt

    @property
    def table_path(self) -> Path:
        return self.dir / f"{self.key}.{self.fmt}"

    @property
    def meta_path(self) -> Path:
        return self.dir / f"{self.key}.json"

    def load(self, params=None) -> CacheEntry | None:
        """The cached entry, or ``None`` if absent, inconsistent or for other parameters."""
        try:
            meta = json.loads(self.meta_path.read_text())
            payload = self.table_path.read_bytes()
        except (FileNotFoundError, json.JSONDecodeError):
            return None
        if meta.get("sha256") != hashlib.sha256(payload).hexdigest():
            return None
        if params is not None and meta.get("parameters") != _normalise(params):
            return None
        return CacheEntry(_read_table(payload, self.fmt), meta, hit=True)

    def save(self, frame: pd.DataFrame, params, runtime: float = math.nan,
             extra: dict | None = None) -> CacheEntry:
        """Write ``frame`` and its metadata atomically (table first, record last)."""
        from . import __version__

        payload = _table_bytes(frame, self.fmt)
        meta = {"key": self.key, "parameters": _normalise(params),
                "package_version": __version__, "git_commit": git_commit(),
                "date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
                "runtime_s": round(float(runtime), 3), "rows": int(len(frame)),
                "format": self.fmt, "sha256": hashlib.sha256(payload).hexdigest()}
        if extra:
            meta["extra"] = _normalise(extra)
        _atomic_write_bytes(self.table_path, payload)
        _atomic_write_bytes(self.meta_path, (json.dumps(meta, indent=1) + "\n").encode())
        return CacheEntry(_read_table(payload, self.fmt), meta, hit=False)


def cached(key: str, params, compute: Callable[[], pd.DataFrame], recompute: bool = False,
           quick: bool = False, directory=None, fmt: str = "csv") -> CacheEntry:
    """Read the result ``key`` from the cache, or compute and store it.

    Parameters
    ----------
    key : str
        Result name; the files are ``data/<key>[.quick].csv|.json``.
    params : dict
        Everything the result depends on (grids, seeds, model parameters).
        A cached table is used only when its recorded parameters are equal.
    compute : callable
        ``compute() -> DataFrame``, run on a miss or when ``recompute``.
    recompute : bool
        Ignore the cache and recompute (the new result replaces the old).
    quick : bool
        Small-grid run under its own key (never overwrites the full cache).

    Returns
    -------
    CacheEntry
        ``.frame`` (the table), ``.meta`` (the record), ``.hit``.
    """
    cache = Cache(key, quick=quick, directory=directory, fmt=fmt)
    if not recompute:
        entry = cache.load(params)
        if entry is not None:
            return entry
    t0 = time.perf_counter()
    frame = compute()
    if not isinstance(frame, pd.DataFrame):
        raise TypeError(f"compute() must return a pandas DataFrame, got {type(frame).__name__}")
    return cache.save(frame, params, runtime=time.perf_counter() - t0)
