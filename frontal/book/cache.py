"""Result caches under ``data/``: a table plus a JSON metadata record.

A cached result is ``data/<key>.csv`` (or ``.parquet``) beside
``data/<key>.json``, which records the parameters that produced it, a
fingerprint of the code that computed it, the package version, the git
commit, the date and the run time. Per-row wall times (:data:`TIMING_COLUMNS`)
are not results: the stored table leaves them out and the record keeps their
total and maximum, so a recompute whose results are identical writes an
identical table. A chapter asks :func:`cached` for its
result: the file is read when the recorded parameters equal the requested
ones, and recomputed when they differ, when the files are damaged, or when
``recompute=True``.

Where results are written
-------------------------
The committed ``data/`` directory is written only on an explicit full
recompute (``recompute=True, quick=False``). Quick runs (small grids, used by
CI) read and write :data:`QUICK_DIR` instead, unless a directory is given
(argument or ``$FRONTAL_DATA``); a full run that is not a recompute but finds
a missing, damaged or mismatched cache computes it into :data:`SCRATCH_DIR`
and says so in one line. Neither directory is tracked by git.

Fingerprints
------------
Each record carries :func:`fingerprint`: a hash of the sources of the
numerical core (:data:`CORE_MODULES`, file contents in sorted, path-independent
order) and of the study function that computed the table (found from the
``compute`` callable, with the package functions it calls). A cache whose
parameters match but whose fingerprint differs is *stale*: it is used, with a
one-line note; ``python -m frontal reproduce --check`` lists every such cache.

Safety
------
Writes are atomic: each file is written to a temporary name and moved into
place with :func:`os.replace`; the metadata carries the SHA-256 of the
table. A per-key file lock (outside the data directory) makes "read, compute
if needed, write table and record" one step across processes, so two runs at
once never leave a table and a record from different writers, and the second
run reuses the first one's result. Damaged files (bad JSON, ``null``, a list,
bad UTF-8, a truncated table, a wrong checksum, a table whose columns are not
those its record lists) are reported in one line and recomputed.

The folder a result goes to is checked before it is computed: one that is a
file, or cannot be written, is refused in one line naming it. A write that
fails after the computation (a full disk) keeps the result: it is returned and
written to :data:`RESCUE_DIR`, named in a note.
"""
from __future__ import annotations

import contextlib
import datetime as _dt
import dis
import functools
import importlib
import hashlib
import inspect
import io
import json
import math
import os
import subprocess
import sys
import tempfile
import time
import types
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

PKG_DIR = Path(__file__).resolve().parent.parent
"""The package directory (``frontal/``): :data:`CORE_MODULES` are paths inside it."""
ROOT = PKG_DIR.parent
DATA_DIR = ROOT / "data"
"""Default cache directory: ``data/`` at the repository root (committed with the book)."""

QUICK_DIR = ROOT / "_build" / "quick-data"
"""Quick-run caches when no directory is given (untracked)."""

SCRATCH_DIR = ROOT / "_build" / "data-scratch"
"""Full-size results computed by a run that did not ask for a recompute (untracked)."""

CORE_MODULES = ("dynamics/_jit", "dynamics/checks", "dynamics/params", "dynamics/gait", "dynamics/layout",
                "dynamics/engine", "dynamics/variational", "dynamics/validation", "analysis/orbits",
                "analysis/search", "analysis/continuation", "analysis/margins",
                "dynamics/status", "analysis/predict", "analysis/design", "dynamics/models/*",
                "analysis/linear", "analysis/linear_sway", "analysis/_linear_eom",
                "analysis/_fixed_step")
"""The numerical core: modules (``dynamics/models/*``: every
file of ``frontal/dynamics/models``) whose
source is hashed into every cache's fingerprint. Every module of the package that
these import is among them (a test checks it): the search's predictor and edges
(``continuation``), the event margins that name its edges and ends (``margins``)
and its default scan and step (``validation``) decide what it computes; the
bounce's resonance edge (``predict``) is computed by the linear theory's upright
gait (``linear``), whose scan of the swaying theory is ``linear_sway``'s."""

FORMATS = ("csv", "parquet")

TIMING_COLUMNS = ("time_s", "seconds")
"""Columns of per-row wall time that sweeps and studies report (seconds spent on the row)."""


def data_dir(path=None) -> Path:
    """The cache directory: ``path``, else ``$FRONTAL_DATA``, else :data:`DATA_DIR` (absolute)."""
    if path is not None:
        return Path(path).expanduser().absolute()
    env = os.environ.get("FRONTAL_DATA")
    return Path(env).expanduser().absolute() if env else DATA_DIR


def is_committed(directory) -> bool:
    """Whether ``directory`` is the committed :data:`DATA_DIR`."""
    try:
        return Path(directory).resolve() == DATA_DIR.resolve()
    except OSError:
        return False


_RECOMPUTE_REQUESTED = False


def recompute_requested() -> bool:
    """Whether this process asked for a full recompute into ``data/`` (ledger writes follow it)."""
    return _RECOMPUTE_REQUESTED


def note(message: str) -> None:
    """One line on stderr about a cache (damaged, stale, recomputed elsewhere)."""
    print(f"frontal.book.cache: {message}", file=sys.stderr, flush=True)


# ---------------------------------------------------------------------------
# locks
# ---------------------------------------------------------------------------
LOCK_DIR = Path(tempfile.gettempdir()) / "frontal-locks"
"""Lock files live here, never in a data directory."""


@contextlib.contextmanager
def file_lock(directory, name: str, shared: bool = False, timeout: float = 3600.0):
    """An advisory lock on ``name`` in ``directory`` across processes (``fcntl.flock``).

    Waits at most ``timeout`` seconds, then raises ``TimeoutError``.
    """
    LOCK_DIR.mkdir(parents=True, exist_ok=True)
    tag = hashlib.sha1(str(Path(directory).absolute()).encode()).hexdigest()[:16]
    path = LOCK_DIR / f"{tag}-{name}.lock"
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX: no cross-process lock
        yield
        return
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    try:
        mode = (fcntl.LOCK_SH if shared else fcntl.LOCK_EX) | fcntl.LOCK_NB
        t_end = time.monotonic() + timeout
        while True:
            try:
                fcntl.flock(fd, mode)
                break
            except BlockingIOError:
                if time.monotonic() > t_end:
                    raise TimeoutError(f"could not lock {name} in {directory} within "
                                       f"{timeout:g} s") from None
                time.sleep(0.05)
        yield
    finally:
        os.close(fd)  # closing releases the lock


# ---------------------------------------------------------------------------
# fingerprints
# ---------------------------------------------------------------------------
INFRASTRUCTURE = ("frontal.book.cache", "frontal.book.pools", "frontal.book.reproduce", "frontal.book.claims",
                  "frontal.book.plots", "frontal.cli")
"""Modules that store, check or show results without changing them: left out of the
study part of a fingerprint."""


def core_files(pkg=None) -> list[Path]:
    """The source files of :data:`CORE_MODULES` in package directory ``pkg`` (default:
    this package), sorted by their path inside the package."""
    pkg = Path(pkg) if pkg is not None else PKG_DIR
    out = set()
    for m in CORE_MODULES:
        if m.endswith("/*"):
            out.update(p for p in (pkg / m[:-2]).glob("*.py"))
        else:
            out.add(pkg / f"{m}.py")
    return sorted(out, key=lambda p: p.relative_to(pkg).as_posix())


def core_hash(pkg=None) -> str:
    """SHA-256 of the numerical core's sources (contents and package-relative paths)."""
    pkg = Path(pkg) if pkg is not None else PKG_DIR
    h = hashlib.sha256()
    for p in core_files(pkg):
        h.update(p.relative_to(pkg).as_posix().encode() + b"\0")
        h.update(p.read_bytes() + b"\0")
    return h.hexdigest()


def _core_module_names() -> set:
    names = set()
    for p in core_files():
        rel = p.relative_to(PKG_DIR).with_suffix("")
        names.add("frontal." + ".".join(rel.parts))
    return names


def _referenced(fn, core, home="frontal") -> list:
    """Functions of the package (outside the core), or of the study's own module
    ``home``, that ``fn``'s code refers to by name."""
    out = []
    codes = [fn.__code__]
    mod_globals = getattr(fn, "__globals__", {})
    names = set()
    while codes:
        co = codes.pop()
        names.update(co.co_names)
        imported = None
        for ins in dis.get_instructions(co):
            if ins.opname == "IMPORT_NAME":
                imported = ins.argval
            elif ins.opname == "IMPORT_FROM" and imported is not None:
                names.add((imported, ins.argval))
        codes.extend(c for c in co.co_consts if isinstance(c, types.CodeType))
    for cell in getattr(fn, "__closure__", None) or ():
        with contextlib.suppress(ValueError):
            if callable(cell.cell_contents):
                out.append(cell.cell_contents)
    for n in names:
        obj = None
        if isinstance(n, tuple):
            mod, attr = n
            # relative imports: from the study's own package first, then from frontal
            own = (getattr(fn, "__module__", "") or "").rpartition(".")[0]
            cands = [f"{own}.{mod}"] if own.startswith("frontal") and mod else []
            cands += [f"frontal.{mod}", mod] if mod else [own or "frontal", "frontal"]
            for cand in dict.fromkeys(cands):
                if not cand.startswith("frontal"):
                    continue
                try:
                    m = importlib.import_module(cand)
                except ImportError:
                    continue
                obj = getattr(m, attr, None)
                if obj is not None:
                    break
        else:
            obj = mod_globals.get(n)
        if obj is not None:
            out.append(obj)
    funcs = []
    for obj in out:
        obj = inspect.unwrap(obj) if callable(obj) else obj
        if isinstance(obj, functools.partial):
            obj = obj.func
        mod = getattr(obj, "__module__", "") or ""
        if inspect.isfunction(obj) and (mod.startswith("frontal") or mod == home) \
                and mod not in core and mod not in INFRASTRUCTURE:
            funcs.append(obj)
    return funcs


def study_function(compute: Callable):
    """The module-level function in which ``compute`` was defined (itself if it is one)."""
    fn = compute.func if isinstance(compute, functools.partial) else compute
    mod = sys.modules.get(getattr(fn, "__module__", "") or "")
    qual = getattr(fn, "__qualname__", "")
    outer = qual.split(".<locals>.")[0] if ".<locals>." in qual else qual
    cand = getattr(mod, outer.split(".")[0], None) if mod is not None else None
    return cand if inspect.isfunction(cand) else fn


def study_hash(compute: Callable) -> tuple[str, str]:
    """``(name, sha256)`` of the study function's source and of the package functions it
    calls (hashed in sorted order of their qualified names, so the hash is the same in
    every process)."""
    core = _core_module_names()
    root = study_function(compute)
    home = getattr(root, "__module__", "frontal")
    sources, todo = {}, [root]
    if compute is not root and inspect.isfunction(compute):
        todo.append(compute)
    while todo:
        fn = todo.pop()
        ident = f"{getattr(fn, '__module__', '')}.{getattr(fn, '__qualname__', repr(fn))}"
        if ident in sources:
            continue
        try:
            sources[ident] = inspect.getsource(fn)
        except (OSError, TypeError):
            sources[ident] = ident
        if inspect.isfunction(fn):
            todo.extend(_referenced(fn, core, home))
    h = hashlib.sha256()
    for ident in sorted(sources):
        h.update(ident.encode() + b"\0" + sources[ident].encode() + b"\0")
    name = f"{home}.{getattr(root, '__qualname__', repr(root))}"
    return name, h.hexdigest()


def fingerprint(compute: Callable) -> dict:
    """What the cache records about the code: core hash, study name and hash."""
    name, sh = study_hash(compute)
    return {"core": core_hash(), "study": name, "study_sha256": sh,
            "core_modules": list(CORE_MODULES)}


def same_code(recorded, current) -> bool:
    if not isinstance(recorded, dict):
        return False
    return all(recorded.get(k) == current.get(k) for k in ("core", "study", "study_sha256"))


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
    repo = repo or ROOT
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


def _split_timing(frame: pd.DataFrame) -> tuple[pd.DataFrame, dict]:
    """``frame`` without its :data:`TIMING_COLUMNS`, and ``{column: {"total", "max"}}`` of them."""
    cols = [c for c in TIMING_COLUMNS if c in frame.columns]
    summary = {}
    for c in cols:
        v = pd.to_numeric(frame[c], errors="coerce")
        summary[c] = {"total": round(float(v.sum()), 3),
                      "max": round(float(v.max()), 3) if v.notna().any() else None}
    return (frame.drop(columns=cols) if cols else frame), summary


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
        Use the separate quick key ``<key>.quick`` (small grids); with the
        default directory, quick caches live in :data:`QUICK_DIR`.
    directory : path, optional
        Cache directory (default :func:`data_dir`).
    fmt : {"csv", "parquet"}
    """

    def __init__(self, key: str, quick: bool = False, directory=None, fmt: str = "csv"):
        from ..dynamics import validation

        quick = validation.flag("quick", quick)
        validation.choice("fmt", fmt, FORMATS)
        if not isinstance(key, str) or not key or "/" in key or "\\" in key \
                or key.startswith(".") or "\0" in key:
            raise ValueError(f"cache key must be a non-empty file name without '/' or a "
                             f"leading '.', got {key!r}")
        self.key = key + (".quick" if quick else "")
        self.dir = data_dir(directory)
        if quick and directory is None and is_committed(self.dir):
            self.dir = QUICK_DIR  # quick results never land in the committed data/
        self.fmt = fmt

    @property
    def table_path(self) -> Path:
        return self.dir / f"{self.key}.{self.fmt}"

    @property
    def meta_path(self) -> Path:
        return self.dir / f"{self.key}.json"

    def lock(self, shared=False):
        return file_lock(self.dir, self.key, shared=shared)

    def read_meta(self):
        """``(meta, problem)``: the record, or ``None`` and why it cannot be used."""
        try:
            raw = self.meta_path.read_bytes()
        except FileNotFoundError:
            return None, "absent"
        except OSError as exc:
            return None, f"damaged: cannot read {self.meta_path.name} ({exc})"
        try:
            meta = json.loads(raw.decode("utf-8"))
        except UnicodeDecodeError:
            return None, f"damaged: {self.meta_path.name} is not UTF-8"
        except json.JSONDecodeError as exc:
            return None, f"damaged: {self.meta_path.name} is not valid JSON ({exc.msg})"
        if not isinstance(meta, dict):
            return None, f"damaged: {self.meta_path.name} holds {type(meta).__name__}, not a record"
        if not isinstance(meta.get("sha256"), str) or "parameters" not in meta:
            return None, f"damaged: {self.meta_path.name} lacks its checksum or parameters"
        return meta, None

    def inspect(self, params=None, code: dict | None = None):
        """``(entry, state)``; ``state`` is ``"current"``, ``"stale"`` (code changed),
        ``"absent"``, ``"parameters differ"`` or ``"damaged: ..."``; ``entry`` is
        ``None`` unless the table can be used (current or ``"stale: ..."``)."""
        meta, problem = self.read_meta()
        if meta is None:
            if problem == "absent" and self.table_path.exists():
                problem = f"damaged: {self.table_path.name} has no record"
            return None, problem
        try:
            payload = self.table_path.read_bytes()
        except FileNotFoundError:
            return None, f"damaged: {self.table_path.name} is missing"
        except OSError as exc:
            return None, f"damaged: cannot read {self.table_path.name} ({exc})"
        if meta["sha256"] != hashlib.sha256(payload).hexdigest():
            return None, f"damaged: {self.table_path.name} does not match its checksum"
        if params is not None and meta.get("parameters") != _normalise(params):
            return None, "parameters differ"
        try:
            frame = _read_table(payload, self.fmt)
        except Exception as exc:  # noqa: BLE001 - a table that passes its checksum but won't parse
            return None, f"damaged: {self.table_path.name} cannot be parsed ({type(exc).__name__})"
        cols = meta.get("columns")
        if isinstance(cols, list) and [str(c) for c in frame.columns] != cols:
            lacks = [c for c in cols if c not in set(map(str, frame.columns))]
            return None, (f"damaged: {self.table_path.name} lacks the column(s) "
                          f"{', '.join(lacks)} its study wrote" if lacks else
                          f"damaged: {self.table_path.name} has other columns than its study wrote")
        state = "current"
        if code is not None and not same_code(meta.get("fingerprint"), code):
            rec = meta.get("fingerprint")
            if not isinstance(rec, dict):
                state = "stale: no code fingerprint recorded"
            else:
                what = [n for n, k in (("numerical core", "core"), ("study code", "study_sha256"),
                                       ("study function", "study")) if rec.get(k) != code.get(k)]
                state = f"stale: {' and '.join(what)} changed"
        return CacheEntry(frame, meta, hit=True), state

    def load(self, params=None) -> CacheEntry | None:
        """The cached entry, or ``None`` if absent, inconsistent or for other parameters."""
        with self.lock(shared=True):
            return self.inspect(params)[0]

    def save(self, frame: pd.DataFrame, params, runtime: float = math.nan,
             extra: dict | None = None, code: dict | None = None) -> CacheEntry:
        """Write ``frame`` and its metadata atomically (table first, record last).

        The per-row wall times (:data:`TIMING_COLUMNS`) go to the record's
        ``row_times`` (total and maximum), not into the table."""
        from .._version import __version__

        frame, row_times = _split_timing(frame)
        payload = _table_bytes(frame, self.fmt)
        meta = {"key": self.key, "parameters": _normalise(params),
                "package_version": __version__, "git_commit": git_commit(),
                "date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
                "runtime_s": round(float(runtime), 3), "rows": int(len(frame)),
                "format": self.fmt, "columns": [str(c) for c in frame.columns],
                "sha256": hashlib.sha256(payload).hexdigest()}
        if row_times:
            meta["row_times"] = row_times
        if code is not None:
            meta["fingerprint"] = code
        if extra:
            meta["extra"] = _normalise(extra)
        _atomic_write_bytes(self.table_path, payload)
        _atomic_write_bytes(self.meta_path, (json.dumps(meta, indent=1) + "\n").encode())
        return CacheEntry(_read_table(payload, self.fmt), meta, hit=False)


class _DryRun:
    """Collects what :func:`cached` would read, without computing (see :func:`dry_run`)."""

    def __init__(self):
        self.records = []


_DRY: _DryRun | None = None


@contextlib.contextmanager
def dry_run():
    """Inside this context :func:`cached` computes nothing: it records
    ``(cache, params, fingerprint, state)`` for each call and returns the cached
    table (or an empty one). ``python -m frontal reproduce --check`` uses it."""
    global _DRY
    prev, _DRY = _DRY, _DryRun()
    try:
        yield _DRY.records
    finally:
        _DRY = prev


def cached(key: str, params, compute: Callable[[], pd.DataFrame], recompute: bool = False,
           quick: bool = False, directory=None, fmt: str = "csv") -> CacheEntry:
    """Read the result ``key`` from the cache, or compute and store it.

    Parameters
    ----------
    key : str
        Result name; the files are ``<dir>/<key>[.quick].csv|.json``.
    params : dict
        Everything the result depends on (grids, seeds, model parameters).
        A cached table is used only when its recorded parameters are equal.
    compute : callable
        ``compute() -> DataFrame``, run on a miss or when ``recompute``.
    recompute : bool
        Ignore the cache and recompute (the new result replaces the old).
    quick : bool
        Small-grid run under its own key (never overwrites the full cache).
    directory : path, optional
        Cache directory (default ``$FRONTAL_DATA``, else the committed ``data/``).

    Returns
    -------
    CacheEntry
        ``.frame`` (the table), ``.meta`` (the record), ``.hit``.

    Notes
    -----
    The committed ``data/`` is written only when ``recompute=True`` and
    ``quick=False``; otherwise a result missing there is computed into
    :data:`SCRATCH_DIR` (see the module docstring). A damaged or stale cache
    is reported in one line.
    """
    from ..dynamics import validation

    global _RECOMPUTE_REQUESTED
    recompute = validation.flag("recompute", recompute)
    quick = validation.flag("quick", quick)
    if not callable(compute):
        raise ValueError(f"compute must be a callable returning a DataFrame, got {compute!r}")
    cache = Cache(key, quick=quick, directory=directory, fmt=fmt)
    code = fingerprint(compute)
    if _DRY is not None:
        entry, state = cache.inspect(params, code)
        _DRY.records.append({"key": cache.key, "path": cache.meta_path, "params": params,
                             "fingerprint": code, "state": state})
        return entry or CacheEntry(pd.DataFrame(), {}, hit=False)
    if cache.dir.exists() and not cache.dir.is_dir():
        raise ValueError(f"results folder {cache.dir} is not a directory"
                         + (" (FRONTAL_DATA)" if directory is None and os.environ.get("FRONTAL_DATA")
                            else ""))
    committed = is_committed(cache.dir)
    if committed and recompute:
        _RECOMPUTE_REQUESTED = True
    with cache.lock():
        if not recompute:
            entry, state = cache.inspect(params, code)
            if entry is not None:
                if state != "current":
                    note(f"{cache.meta_path.name} is {state}; using it. Refresh with "
                         "'python -m frontal reproduce --recompute'")
                return entry
            if state.startswith("damaged"):
                note(f"{cache.key}: {state}; recomputing")
            if committed:
                return _scratch(cache, key, params, compute, code, state, fmt)
        return _compute_and_save(cache, params, compute, code)


RESCUE_DIR = Path(tempfile.gettempdir()) / "frontal-scratch"
"""Where a computed table goes when its own cache directory cannot be written after all."""


def _compute_and_save(cache: Cache, params, compute, code) -> CacheEntry:
    """Compute the table and store it; where it goes is checked first.

    A directory that cannot take the result is refused (``ValueError``, one
    line naming it) before anything is computed. A write that still fails after
    the computation (a full disk) does not lose the result: it is written to
    :data:`RESCUE_DIR` instead (named in a note) and returned.
    """
    from ..dynamics import validation
    from . import pools

    validation.writable_directory("results folder", cache.dir)
    t0 = time.perf_counter()
    with pools.shared():  # one process pool for all of a chapter's sweeps (when enabled)
        frame = compute()
    if not isinstance(frame, pd.DataFrame):
        raise TypeError(f"compute() must return a pandas DataFrame, got {type(frame).__name__}")
    runtime = time.perf_counter() - t0
    try:
        return cache.save(frame, params, runtime=runtime, code=code)
    except OSError as exc:
        rescue = Cache(cache.key, directory=RESCUE_DIR, fmt=cache.fmt)
        try:
            entry = rescue.save(frame, params, runtime=runtime, code=code)
            note(f"could not write {cache.table_path} ({exc.strerror or exc}); the result is "
                 f"in {rescue.table_path}")
            return entry
        except OSError as exc2:
            note(f"could not write {cache.table_path} ({exc.strerror or exc}) nor "
                 f"{rescue.table_path} ({exc2.strerror or exc2}); the result is kept in memory "
                 "only")
            frame, _ = _split_timing(frame)
            return CacheEntry(frame, {"key": cache.key, "parameters": _normalise(params),
                                      "runtime_s": round(runtime, 3), "unsaved": True}, hit=False)


def _scratch(committed: Cache, key, params, compute, code, state, fmt) -> CacheEntry:
    """A full-size result the committed cache lacks, computed into :data:`SCRATCH_DIR`."""
    scratch = Cache(key, directory=SCRATCH_DIR, fmt=fmt)
    with scratch.lock():
        entry, sstate = scratch.inspect(params, code)
        if entry is not None and sstate == "current":
            return entry
        note(f"{committed.meta_path.name} in data/ is {state.split(':')[0]}; computing into "
             f"{SCRATCH_DIR} (data/ is rewritten only by 'python -m frontal reproduce "
             "--recompute')")
        return _compute_and_save(scratch, params, compute, code)
