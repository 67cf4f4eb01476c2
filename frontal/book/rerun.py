"""The "rerun this chapter" box at the top of each chapter.

:func:`rerun_box` returns Markdown (MyST) for a ``{admonition}``: the
papermill command that reruns the chapter with one's own values, what each
parameter means with its default (read from the chapter's ``parameters``
cell), how long a quick and a full run take and where the results go, with
links to the CSV tables behind the chapter's figures.

Times are never typed: the full computation time is the sum of the run times
recorded in the metadata of the chapter's caches (``runtime_s``); the quick
run's time is that of the quick caches when they exist, else the wall time
that ``python -m frontal reproduce --quick`` measured and wrote to
``book/run_times.json`` (see :func:`record_run_time`).
"""
from __future__ import annotations

import datetime as _dt
import json
import math
import os
from pathlib import Path

from .cache import ROOT, data_dir

RUN_TIMES = ROOT / "book" / "run_times.json"
"""Measured wall times of whole chapter runs, written by ``python -m frontal reproduce``."""


def _duration(s: float) -> str:
    if s is None or not math.isfinite(s):
        return "not measured"
    if s < 1:
        return "under 1 s"
    if s < 90:
        return f"{s:.0f} s"
    if s < 5400:
        return f"{s / 60:.0f} min"
    return f"{s / 3600:.1f} h"


def record_run_time(chapter: str, mode: str, seconds: float, path: Path | None = None,
                    extra: dict | None = None) -> None:
    """Store the wall time of one chapter run (``mode``: ``"quick"``, ``"cached"`` or ``"recompute"``).

    ``extra``: more fields stored with it (e.g. how many chapters ran at a time).
    """
    if mode not in ("quick", "cached", "recompute"):
        raise ValueError(f"mode must be 'quick', 'cached' or 'recompute', got {mode!r}")
    path = Path(path or RUN_TIMES)
    try:
        times = json.loads(path.read_text())
    except (FileNotFoundError, json.JSONDecodeError):
        times = {}
    times.setdefault(chapter, {})[mode] = {
        "seconds": round(float(seconds), 1),
        "date": _dt.datetime.now(_dt.timezone.utc).date().isoformat(), **(extra or {})}
    path.write_text(json.dumps(dict(sorted(times.items())), indent=1, ensure_ascii=False) + "\n")


def run_times(chapter: str, path: Path | None = None) -> dict:
    """``{mode: {"seconds", "date"}}`` recorded for ``chapter`` (empty if none)."""
    try:
        return json.loads(Path(path or RUN_TIMES).read_text()).get(chapter, {})
    except (FileNotFoundError, json.JSONDecodeError):
        return {}


def _defaults(chapter: str) -> dict:
    """The chapter's parameters and their default values (from its ``parameters`` cell)."""
    nb = ROOT / "book" / f"{chapter}.ipynb"
    try:
        cells = json.loads(nb.read_text())["cells"]
    except (OSError, ValueError, KeyError):
        return {}
    for c in cells:
        if "parameters" in c.get("metadata", {}).get("tags", []):
            out = {}
            for line in "".join(c["source"]).splitlines():
                code = line.split("#", 1)[0].strip()
                if "=" in code:
                    k, v = (x.strip() for x in code.split("=", 1))
                    if k.isidentifier():
                        out[k] = v
            return out
    return {}


PARAMETER_MEANINGS = {
    "recompute": "recompute the results and overwrite the caches",
    "quick": "small grids, separate caches: a fast check",
}


def _csv_link(path: Path, book_dir: Path) -> str:
    path = Path(path)
    try:
        path.resolve().relative_to((ROOT / "data").resolve())
    except ValueError:  # a cache outside the repository (e.g. $FRONTAL_DATA): name it only
        return f"`{path}`"
    rel = os.path.relpath(path.resolve(), book_dir.resolve())
    return f"{{download}}`{path.name} <{rel}>`"


def rerun_command(chapter: str, defaults: dict | None = None) -> str:
    """The papermill command that recomputes ``chapter`` at full size with its default
    parameters, run from the repository root (the kernel starts in ``book/``), one or two
    options a line so that it fits a phone's width."""
    defaults = _defaults(chapter) if defaults is None else defaults
    opts = [f"-p {k} {v}" for k, v in defaults.items()
            if k not in ("recompute", "quick") and v != "None"]
    lines = [f"papermill book/{chapter}.ipynb out.ipynb",
             "--cwd book -p recompute True -p quick False"]
    lines += [" ".join(opts[i:i + 2]) for i in range(0, len(opts), 2)]
    return " \\\n    ".join(lines)


def rerun_box(chapter: str, entries, meanings: dict | None = None, quick: bool = False) -> str:
    """Markdown for the chapter's rerun box.

    Parameters
    ----------
    chapter : str
        Notebook stem, for example ``"03_mass_inertia"``.
    entries : iterable of CacheEntry
        The cached results the chapter shows (their metadata give the run times
        and the CSV files).
    meanings : dict, optional
        ``{parameter: meaning}`` for the chapter's own parameters (``recompute`` and
        ``quick`` are described already).
    quick : bool
        Whether this run is a quick one (then ``entries`` are the quick caches).
    """
    entries = [e for e in entries if e is not None]
    meanings = {**PARAMETER_MEANINGS, **(meanings or {})}
    defaults = _defaults(chapter)
    cmd = rerun_command(chapter, defaults)
    rows = "\n".join(f"| `{k}` | `{v}` | {meanings.get(k, '')} |" for k, v in defaults.items())
    computed = sum(e.runtime for e in entries if math.isfinite(e.runtime))
    dates = sorted({e.meta.get("date", "")[:10] for e in entries if e.meta.get("date")})
    times = run_times(chapter)
    if quick:
        time_lines = [f"this quick run's results took {_duration(computed)} to compute"]
    else:
        time_lines = [f"full run: computing its results takes {_duration(computed)} "
                      f"(the run times recorded with its caches, {', '.join(dates) or 'undated'})"
                      if entries else "full run: nothing heavy to compute"]
        q = times.get("quick")
        time_lines.append(f"quick run: {_duration(q['seconds'])} for the whole chapter "
                          f"(measured {q['date']})" if q else "quick run: not measured yet")
        c = times.get("cached")
        if c:
            time_lines.append(f"reading the committed caches: {_duration(c['seconds'])}")
    book_dir = ROOT / "book"
    csvs = ", ".join(_csv_link(getattr(e, "path", None) or _table_path(e), book_dir)
                     for e in entries)
    where = ("`data/` as `<key>.csv` plus `<key>.json` (parameters, code fingerprint, "
             "version, commit, date, run time) on a full run; quick runs go to the untracked "
             "`_build/quick-data/` (or to `$FRONTAL_DATA` when set), so they never overwrite "
             "the committed results.")
    body = [
        "::::{admonition} Rerun this chapter",
        ":class: tip",
        "",
        "```bash",
        cmd,
        "```",
        "",
        "Run it from the repository root; `-p NAME VALUE` sets any parameter "
        "({ref}`Getting started <rerun-a-chapter>` says more). **Time** (measured on a "
        f"2-core machine): {'; '.join(time_lines)}.",
        "",
    ]
    if csvs:
        body += [f"**Tables behind the figures:** {csvs}.", ""]
    body += [
        ":::{dropdown} Parameters, and where the results go",
        "| parameter | default | meaning |",
        "|---|---|---|",
        rows,
        "",
        f"**Results** go to {where}",
        ":::",
        "::::",
    ]
    return "\n".join(body)


def _table_path(entry) -> Path:
    key = entry.meta.get("key", "")
    fmt = entry.meta.get("format", "csv")
    return data_dir() / f"{key}.{fmt}"
