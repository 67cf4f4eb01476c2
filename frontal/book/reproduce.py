"""``python -m frontal reproduce``: rerun the book's chapters, then build the book.

Each chapter listed in ``_toc.yml`` is executed with papermill, passing its
``parameters`` cell ``recompute`` and ``quick``. With ``--recompute`` every
chapter recomputes its results and rewrites its caches under ``data/``;
without it, chapters read their caches (recomputing only what is missing or
was made with other parameters). ``--jobs`` chapters (default 2) run at the
same time, each in its own process and only after the chapters whose caches or
claims it reads (:func:`dependencies`, derived from the chapters' code); the
first page, whose claims ledger is assembled from the other chapters'
results, runs last. Finally
``jupyter-book build --all`` renders the HTML book into ``_build/html``.

``--check`` recomputes nothing: it asks every study (:data:`STUDIES`) which
caches it would read, with which parameters and code fingerprint, and lists
each committed cache that is missing, damaged, made with other parameters or
by other code (exit 1), or prints ``all N caches current`` (exit 0). It lists
every cache whatever the state of the others: a study that cannot read its
caches (one is absent, so it was handed an empty table) is named as not
checked, and a cache whose table lacks what its readers read is damaged.

Bad options exit with status 2 and one line.
"""
from __future__ import annotations

import argparse
import importlib
import os
import re
import subprocess
import sys
import time
from pathlib import Path

from .rerun import record_run_time

ROOT = Path(__file__).resolve().parents[2]

ALL_CHAPTERS = "all_chapters"
"""Key of a whole run's wall time in ``book/run_times.json``."""


def _resolve(root: Path, f: str) -> Path:
    p = root / f
    if p.suffix == "":
        p = p.with_suffix(".ipynb") if p.with_suffix(".ipynb").exists() else p.with_suffix(".md")
    return p


def parts(root: Path = ROOT) -> list[dict]:
    """The book's parts in ``_toc.yml`` order: ``{"caption", "numbered", "pages"}`` each
    (``pages``: paths, sections included). The root page is not in a part."""
    import yaml

    toc = yaml.safe_load((root / "_toc.yml").read_text())

    def walk(entries, out):
        for e in entries or []:
            if "file" in e:
                out.append(_resolve(root, e["file"]))
            walk(e.get("sections"), out)
        return out

    groups = toc.get("parts") or [{"caption": None, "chapters": toc.get("chapters")}]
    return [{"caption": g.get("caption"), "numbered": bool(g.get("numbered", False)),
             "pages": walk(g.get("chapters"), [])} for g in groups]


def chapter_numbers(root: Path = ROOT) -> dict:
    """``{path: number}`` for the pages of numbered parts, counted across parts as the
    book's sidebar and titles number them (the root page has none)."""
    out, n = {}, 0
    for part in parts(root):
        for p in part["pages"] if part["numbered"] else []:
            n += 1
            out[p] = n
    return out


def chapters(root: Path = ROOT) -> list[Path]:
    """Every page in ``_toc.yml`` order (root first)."""
    import yaml

    toc = yaml.safe_load((root / "_toc.yml").read_text())
    return [_resolve(root, toc["root"])] + [p for part in parts(root) for p in part["pages"]]


def _matches(stem: str, name: str) -> bool:
    """A chapter name matches its whole stem, or its number ("3", "03") / prefix before "_"."""
    if name == stem:
        return True
    num = stem.split("_", 1)[0]
    if name.isdigit() and num.isdigit():
        return int(name) == int(num)
    return stem.startswith(name + "_") or (len(name) > 2 and stem.startswith(name))


def _select(chs: list[Path], names) -> list[Path]:
    if not names:
        return chs
    sel = []
    for n in names:
        hit = [c for c in chs if _matches(c.stem, n)]
        if not hit:
            raise ValueError(f"--chapter {n!r} matches no chapter; chapters: "
                             f"{', '.join(c.stem for c in chs)}")
        sel += [h for h in hit if h not in sel]
    return sel


def chapter_parameters(nb: Path, recompute=False, quick=False, extra: dict | None = None) -> dict:
    """The papermill parameters a chapter is run with: ``recompute``, ``quick`` and
    ``extra``, kept to those its ``parameters`` cell declares."""
    import papermill as pm

    from ..dynamics import validation

    params = {"recompute": validation.flag("recompute", recompute),
              "quick": validation.flag("quick", quick)}
    declared = pm.inspect_notebook(str(nb))
    stray = sorted(set(extra or {}) - set(declared))
    if stray:
        raise ValueError(f"chapter {nb.stem} has no parameter(s) {stray}; its parameters: "
                         f"{', '.join(declared)}")
    checked = validation.chapter_parameters(**(extra or {}))  # counts typed and bounded
    params.update({k: checked[k] for k in (extra or {})})
    return {k: v for k, v in params.items() if k in declared}


def _execute(nb: str, out: str, params: dict, kernel: str) -> None:
    """papermill's run of one chapter (its working directory is the chapter's folder)."""
    import papermill as pm

    pm.execute_notebook(nb, out, parameters=params, kernel_name=kernel,
                        cwd=str(Path(nb).parent), progress_bar=False)


def run_chapter(nb: Path, out_dir: Path, recompute=False, quick=False, kernel="python3",
                extra: dict | None = None) -> Path:
    """Execute one chapter with papermill; returns the executed copy's path."""
    params = chapter_parameters(nb, recompute, quick, extra)
    out_dir.mkdir(parents=True, exist_ok=True)
    out = out_dir / nb.name
    _execute(str(nb), str(out), params, kernel)
    return out


_CALL = re.compile(r"(?<![\w.])(?:\w+\.)?(\w+_study)\(([^\n]*)")
AGGREGATE_CALLS = {"record_why(": "claims.record(", "edge_kinds(": "_study(",
                   "grazing_events(": "_study("}
"""Calls that read other chapters' results wholesale -> what those chapters call:
the ledger's "why" table needs every chapter that records claims, the edge kinds
of every cached study every chapter that runs a study."""


def _code(nb: Path) -> str:
    import json

    return "\n".join("".join(c["source"]) for c in json.loads(nb.read_text())["cells"]
                     if c.get("cell_type") == "code")


def study_calls(nb: Path, code: str | None = None) -> tuple[set, set]:
    """``(produces, reads)``: the study functions a chapter's code cells call.

    A call that passes ``recompute=recompute`` produces (it recomputes its
    cache when the chapter is run with ``recompute``); any other call reads a
    cache that some chapter produces. ``code``: the chapter's code if read already.
    """
    produces, reads = set(), set()
    for m in _CALL.finditer(_code(nb) if code is None else code):
        (produces if "recompute=recompute" in m.group(2) else reads).add(m.group(1))
    return produces, reads


def dependencies(chs: list[Path]) -> dict:
    """Chapter -> the chapters whose caches it reads (and so must run first).

    Derived from :func:`study_calls`. A chapter that aggregates runs after
    every chapter that does not; the root page (the first page, which
    assembles the claims ledger) after all.
    """
    nbs = [c for c in chs if c.suffix == ".ipynb"]
    code = {c: _code(c) for c in nbs}
    calls = {c: study_calls(c, code[c]) for c in nbs}
    deps = {}
    for c, (_prod, reads) in calls.items():
        deps[c] = {o for o, (prod, _r) in calls.items() if o != c and prod & reads}
        for agg, needs in AGGREGATE_CALLS.items():
            if agg in code[c]:
                deps[c] |= {o for o in nbs if o not in (c, chs[0]) and needs in code[o]
                            and not any(a in code[o] for a in AGGREGATE_CALLS)}
    if chs and chs[0] in deps:
        deps[chs[0]] = set(calls) - {chs[0]}
    return deps


def _run_in_process(nb: Path, out_dir: Path, recompute: bool, quick: bool):
    """Run one chapter in a fresh interpreter: ``(returncode, output, wall seconds)``.

    The parameters are checked here; the interpreter imports only papermill (not
    this package) and starts the chapter's kernel, in which all of a chapter's
    sweeps share one process pool (:mod:`frontal.book.pools`).
    """
    import inspect
    import json

    from . import pools

    t0 = time.perf_counter()
    params = chapter_parameters(nb, recompute, quick)
    out_dir.mkdir(parents=True, exist_ok=True)
    code = (f"from pathlib import Path\n{inspect.getsource(_execute)}\n"
            f"_execute({str(nb)!r}, {str(out_dir / nb.name)!r}, "
            f"__import__('json').loads({json.dumps(params)!r}), 'python3')")
    env = {**os.environ, pools.ENV: "1"}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    return proc.returncode, (proc.stderr or proc.stdout), time.perf_counter() - t0


def _run_chapters(sel, deps, out_dir, recompute, quick, jobs, log=print, runner=None):
    """Run the notebooks in ``sel`` with up to ``jobs`` at a time, each after its dependencies.

    Each chapter runs in its own process (its own papermill kernel; ``runner``
    replaces :func:`_run_in_process`); returns ``{chapter: wall seconds}`` in
    completion order. A failure stops the scheduling of new chapters; it is
    raised (``RuntimeError``) once the running ones have ended.
    """
    import concurrent.futures as cf

    from .rerun import run_times

    mode = "quick" if quick else "recompute" if recompute else "cached"
    nbs = [c for c in sel if c.suffix == ".ipynb"]
    chosen = set(nbs)
    # list scheduling on the critical path: a chapter's priority is its own
    # (last recorded) time plus the longest chain of chapters waiting for it
    own = {c: run_times(c.stem).get(mode, {}).get("seconds", 10.0) for c in nbs}
    waiting = {c: [d for d in nbs if c in deps.get(d, ())] for c in nbs}
    level: dict = {}

    def chain(c, seen=()):
        if c not in level:
            if c in seen:  # a cycle: reported below when nothing can start
                return own[c]
            level[c] = own[c] + max((chain(d, seen + (c,)) for d in waiting[c]), default=0.0)
        return level[c]

    pending = sorted(nbs, key=lambda c: -chain(c))
    done, times = set(), {}
    # dependencies outside the selection are taken as already run (their caches are read)
    need = {c: {d for d in deps.get(c, ()) if d in chosen} for c in pending}
    running = {}
    error = None

    run = runner or _run_in_process

    def launch(nb):
        try:
            return run(nb, out_dir, recompute, quick)
        except Exception as exc:  # noqa: BLE001 - reported as the chapter's failure, one line
            return 1, f"{type(exc).__name__}: {exc}", 0.0

    with cf.ThreadPoolExecutor(max_workers=jobs) as pool:
        while pending or running:
            if error is None:
                for nb in [c for c in pending if need[c] <= done][:max(0, jobs - len(running))]:
                    pending.remove(nb)
                    log(f"[reproduce] {nb.relative_to(ROOT) if nb.is_relative_to(ROOT) else nb} "
                        f"(recompute={recompute}, quick={quick})")
                    running[pool.submit(launch, nb)] = nb
            elif not running:
                break
            if not running:  # nothing runnable: a dependency cycle
                raise RuntimeError("chapters wait on each other: "
                                   + ", ".join(c.stem for c in pending))
            fin, _ = cf.wait(running, return_when=cf.FIRST_COMPLETED)
            for f in fin:
                nb = running.pop(f)
                rc, output, dt = f.result()
                if rc != 0:
                    tail = str(output).strip().splitlines()[-25:]
                    log(f"[reproduce]   {nb.stem} FAILED after {dt:.0f} s:\n" + "\n".join(tail))
                    error = error or RuntimeError(f"chapter {nb.stem} failed")
                    continue
                log(f"[reproduce]   {nb.stem} done in {dt:.0f} s")
                done.add(nb)
                times[nb] = dt
    if error is not None:
        raise error
    return times


def build_book(root: Path = ROOT, builddir: Path | None = None, extra_args=()) -> int:
    """``jupyter-book build`` of ``root``; returns its exit status."""
    exe = Path(sys.executable).with_name("jupyter-book")
    # --all: Sphinx rereads (so re-executes) only changed sources otherwise, and a
    # chapter whose notebook is unchanged but whose data/ cache changed would go stale
    cmd = [str(exe) if exe.exists() else "jupyter-book", "build", "--all", str(root)]
    if builddir is not None:
        cmd += ["--path-output", str(builddir)]
    cmd += list(extra_args)
    return subprocess.call(cmd, cwd=root)


STUDIES = [
    ("frontal.book.studies", "branch_study", {}),
    ("frontal.book.studies", "mass_study", {}),
    ("frontal.book.studies", "stiffness_study", {}),
    ("frontal.book.studies", "hip_width_study", {}),
    ("frontal.book.studies", "leg_length_study", {}),
    ("frontal.book.studies", "random_study", {"n_models": 50, "seed": 1}),
    ("frontal.book.studies", "random_study", {"n_models": 10, "seed": 2}),
    ("frontal.book.studies", "same_omega_study", {}),
    ("frontal.book.studies", "convention_study", {}),
    ("frontal.book.studies_compare", "comparison_study", {"active": False}),
    ("frontal.book.studies_compare", "comparison_study", {"active": True}),
    ("frontal.book.studies_compare", "gain_study", {}),
    ("frontal.book.studies_compare", "leg_mass_offset_study", {}),
    ("frontal.book.studies_compare", "c18_tolerance_study", {}),
    ("frontal.book.studies_extended", "friction_study", {}),
    ("frontal.book.studies_maps", "map_study", {}),
    ("frontal.book.studies_maps", "design_study", {}),
    ("frontal.book.studies_edges", "edge_margin_study", {}),
    ("frontal.book.studies_edges", "liftoff_tangency_study", {}),
    ("frontal.book.studies_edges", "tolerance_study", {}),
    ("frontal.book.studies_edges", "sampling_study", {}),
    ("frontal.book.studies_why", "far_gain_study", {}),
    ("frontal.book.studies_why", "inverse_study", {}),
    ("frontal.book.studies_robust", "robustness_study", {}),
    ("frontal.book.studies_linear", "branch_study", {}),
    ("frontal.book.studies_linear", "convergence_study", {}),
    ("frontal.book.studies_linear", "cohort_study", {"n_models": 50, "seed": 1}),
    ("frontal.book.studies_linear", "scaling_study", {}),
    ("frontal.book.studies_predict", "bounce_chart_study", {}),
    ("frontal.book.studies_predict", "bounce_width_study", {"n_models": 50, "seed": 1}),
    ("frontal.book.studies_linear", "sway_cohort_study", {"n_models": 50, "seed": 1}),
    ("frontal.book.studies_linear", "sway_convergence_study", {}),
]
"""Every study a chapter runs at full size, with the arguments the chapters pass
(chapters 7-8: the 50-model cohort, seed 1, and the 10 validation models, seed 2)."""

NOT_CACHES = ("claims",)
"""Files in ``data/`` that are not study caches (the claims ledger)."""


def cache_report(directory=None) -> tuple[list[dict], list[str]]:
    """What every study would read, without computing: ``(records, orphans)``.

    Each record has ``key``, ``path``, ``state`` (``current``, ``stale``,
    ``absent``, ``parameters differ``, ``damaged: ...``) and the current
    ``fingerprint``; ``orphans`` are records in the directory that no study reads.
    """
    from . import cache

    d = cache.data_dir(directory)
    with cache.dry_run() as recs:
        old = os.environ.get("FRONTAL_DATA")
        os.environ["FRONTAL_DATA"] = str(d)
        try:
            for mod, fn, kw in STUDIES:
                n0 = len(recs)
                try:
                    getattr(importlib.import_module(mod), fn)(recompute=False, quick=False, **kw)
                except Exception as exc:  # noqa: BLE001 - a study that cannot read its caches
                    _study_failed(recs, n0, fn, kw, exc)
        finally:
            if old is None:
                os.environ.pop("FRONTAL_DATA", None)
            else:
                os.environ["FRONTAL_DATA"] = old
    keys = {r["key"] for r in recs}
    try:
        found = list(d.glob("*.json")) if d.is_dir() else []
    except OSError:
        found = []
    if any(r["state"].startswith("not checked") for r in recs):
        found = []  # a study not checked may read any of them: none is called an orphan
    orphans = sorted(p.stem for p in found
                     if p.stem not in keys and p.stem not in NOT_CACHES
                     and not p.stem.endswith(".quick"))
    return recs, orphans


def _study_failed(recs: list, n0: int, fn: str, kw: dict, exc: Exception) -> None:
    """A study raised while reading its caches in a dry run (``--check``).

    When one of the caches it read could not be used (absent, damaged, other
    parameters), that explains the error (the study got an empty table in its
    place), and the caches it would read next cannot be named. Otherwise the last cache
    it read holds a table that lacks what the study reads from it (a column):
    that cache is damaged, whatever its checksum says.
    """
    mine = recs[n0:]
    why = f"{type(exc).__name__}: {exc}".splitlines()[0][:120]
    name = fn + "(" + ", ".join(f"{k}={v!r}" for k, v in kw.items()) + ")"
    # a stale cache is still read (its table is used): only the others leave a study empty
    upstream = [r for r in mine if r["state"] != "current" and not r["state"].startswith("stale")]
    if upstream:  # its own caches' parameters come from these: they cannot be checked now
        u = upstream[-1]
        recs.append({"key": name, "path": None, "params": kw, "fingerprint": None,
                     "state": f"not checked: it reads {u['key']}, which is "
                              f"{u['state'].split(':')[0]}"})
    elif mine:
        mine[-1]["state"] = f"damaged: its table lacks what {fn} reads from it ({why})"
        recs.append({"key": name, "path": None, "params": kw, "fingerprint": None,
                     "state": f"not checked: it reads {mine[-1]['key']}, which is damaged"})
    else:
        recs.append({"key": name, "path": None, "params": kw, "fingerprint": None,
                     "state": f"damaged: {fn} cannot read its caches ({why})"})


def check(directory=None, out=sys.stdout) -> int:
    """``reproduce --check``: 0 if every cache is current, 1 (with a list) otherwise."""
    from . import cache

    d = cache.data_dir(directory)
    if not d.is_dir():
        print(f"{d}: {'not a directory' if d.exists() else 'no such directory'}; every cache "
              "is absent", file=out)
    recs, orphans = cache_report(directory)
    bad = [r for r in recs if r["state"] != "current"]
    for r in bad:
        print(f"{r['key']}: {r['state']}", file=out)
    for o in orphans:
        print(f"{o}: no study reads this cache", file=out)
    if bad or orphans:
        print(f"{len(bad) + len(orphans)} of {len(recs) + len(orphans)} caches not current; "
              "refresh with 'python -m frontal reproduce --recompute'", file=out)
        return 1
    print(f"all {len(recs)} caches current", file=out)
    return 0


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, no traceback
        self.exit(2, f"{self.prog}: error: {message}\n")


def main(argv=None) -> int:
    from ..dynamics import validation

    ap = _Parser(prog="python -m frontal reproduce",
                 description="Rerun the book's chapters and build the book.")
    ap.add_argument("--recompute", action="store_true",
                    help="recompute every result (rewrites the caches under data/)")
    ap.add_argument("--quick", action="store_true",
                    help="small grids into separate cache keys (as CI does)")
    ap.add_argument("--chapter", action="append", default=[], metavar="NAME",
                    help="run only this chapter (file stem, or its number such as 5 or 05); "
                         "repeatable")
    ap.add_argument("--no-build", action="store_true", help="do not build the HTML book")
    ap.add_argument("--jobs", type=int, default=2, metavar="N",
                    help="chapters run at the same time, each after the chapters whose "
                         "caches it reads (default 2; 1 runs them one by one)")
    ap.add_argument("--check", action="store_true",
                    help="recompute nothing; list caches that are missing, damaged, or made "
                         "with other parameters or code (exit 1 if any)")
    ap.add_argument("--output", default=str(ROOT / "_build" / "reproduce"),
                    help="where the executed notebooks go (default _build/reproduce)")
    a = ap.parse_args(argv)
    if os.environ.get("FRONTAL_DATA"):  # chapters run in book/: pin a relative path here
        os.environ["FRONTAL_DATA"] = str(Path(os.environ["FRONTAL_DATA"]).expanduser().absolute())
    if not 1 <= a.jobs <= 64:
        ap.error(f"--jobs must be an integer in [1, 64], got {a.jobs}")
    if a.check:
        if a.recompute or a.quick or a.chapter:
            ap.error("--check takes no other option")
        return check()
    try:
        sel = _select(chapters(), a.chapter)
        # where the executed notebooks go is checked before any chapter runs
        validation.writable_directory("--output", a.output)
    except ValueError as exc:
        ap.error(str(exc))
    chs = chapters()
    # the first page assembles the ledger from the others: it runs last
    t0 = time.perf_counter()
    try:
        times = _run_chapters(sel, dependencies(chs), Path(a.output), a.recompute, a.quick,
                              a.jobs, log=lambda m: print(m, flush=True))
    except RuntimeError as exc:
        print(f"[reproduce] {exc}", file=sys.stderr, flush=True)
        return 1
    total = time.perf_counter() - t0
    print(f"[reproduce] {len(times)} chapters in {total:.0f} s ({a.jobs} at a time)", flush=True)
    mode = "quick" if a.quick else "recompute" if a.recompute else "cached"
    for nb, dt in times.items():
        # the chapters' rerun boxes quote these wall times (book/run_times.json)
        record_run_time(nb.stem, mode, dt)
    if not a.chapter:  # every chapter: the whole run's wall time (benchmarks/bench_targets.py)
        record_run_time(ALL_CHAPTERS, mode, total,
                        extra={"jobs": a.jobs, "cores": len(os.sched_getaffinity(0))
                               if hasattr(os, "sched_getaffinity") else os.cpu_count()})
    if a.no_build:
        return 0
    print("[reproduce] jupyter-book build .", flush=True)
    return build_book()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
