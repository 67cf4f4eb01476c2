"""``python -m frontal reproduce``: rerun the book's chapters, then build the book.

Each chapter listed in ``_toc.yml`` is executed with papermill, passing its
``parameters`` cell ``recompute`` and ``quick``. With ``--recompute`` every
chapter recomputes its results and rewrites its caches under ``data/``;
without it, chapters read their caches (recomputing only what is missing or
was made with other parameters). The introduction, whose claims ledger is
assembled from the other chapters' results, runs last. Finally
``jupyter-book build --all`` renders the HTML book into ``_build/html``.

``--check`` recomputes nothing: it asks every study (:data:`STUDIES`) which
caches it would read, with which parameters and code fingerprint, and lists
each committed cache that is missing, damaged, made with other parameters or
by other code (exit 1), or prints ``all N caches current`` (exit 0).

Bad options exit with status 2 and one line.
"""
from __future__ import annotations

import argparse
import importlib
import os
import subprocess
import sys
import time
from pathlib import Path

from .rerun import record_run_time

ROOT = Path(__file__).resolve().parents[2]


def chapters(root: Path = ROOT) -> list[Path]:
    """Notebook chapters in ``_toc.yml`` order (root first)."""
    import yaml

    toc = yaml.safe_load((root / "_toc.yml").read_text())
    files = [toc["root"]]

    def walk(entries):
        for e in entries or []:
            if "file" in e:
                files.append(e["file"])
            walk(e.get("sections"))
            for part in e.get("parts", []) if isinstance(e, dict) else []:
                walk(part.get("chapters"))

    walk(toc.get("chapters"))
    for part in toc.get("parts", []):
        walk(part.get("chapters"))
    out = []
    for f in files:
        p = root / f
        if p.suffix == "":
            p = p.with_suffix(".ipynb") if p.with_suffix(".ipynb").exists() else p.with_suffix(".md")
        out.append(p)
    return out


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


def run_chapter(nb: Path, out_dir: Path, recompute=False, quick=False, kernel="python3",
                extra: dict | None = None) -> Path:
    """Execute one chapter with papermill; returns the executed copy's path."""
    import papermill as pm

    from ..dynamics import validation

    params = {"recompute": validation.flag("recompute", recompute),
              "quick": validation.flag("quick", quick)}
    declared = pm.inspect_notebook(str(nb))
    stray = sorted(set(extra or {}) - set(declared))
    if stray:
        raise ValueError(f"chapter {nb.stem} has no parameter(s) {stray}; its parameters: "
                         f"{', '.join(declared)}")
    params.update(extra or {})
    params = {k: v for k, v in params.items() if k in declared}
    out_dir.mkdir(parents=True, exist_ok=True)
    out = out_dir / nb.name
    pm.execute_notebook(str(nb), str(out), parameters=params, kernel_name=kernel,
                        cwd=str(nb.parent), progress_bar=False)
    return out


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
    ("frontal.book.studies_maps", "map_study", {}),
    ("frontal.book.studies_maps", "design_study", {}),
    ("frontal.book.studies_edges", "edge_margin_study", {}),
    ("frontal.book.studies_why", "far_gain_study", {}),
    ("frontal.book.studies_why", "inverse_study", {}),
    ("frontal.book.studies_linear", "branch_study", {}),
    ("frontal.book.studies_linear", "convergence_study", {}),
    ("frontal.book.studies_linear", "cohort_study", {"n_models": 50, "seed": 1}),
    ("frontal.book.studies_linear", "scaling_study", {}),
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
                getattr(importlib.import_module(mod), fn)(recompute=False, quick=False, **kw)
        finally:
            if old is None:
                os.environ.pop("FRONTAL_DATA", None)
            else:
                os.environ["FRONTAL_DATA"] = old
    keys = {r["key"] for r in recs}
    orphans = sorted(p.stem for p in d.glob("*.json")
                     if p.stem not in keys and p.stem not in NOT_CACHES
                     and not p.stem.endswith(".quick"))
    return recs, orphans


def check(directory=None, out=sys.stdout) -> int:
    """``reproduce --check``: 0 if every cache is current, 1 (with a list) otherwise."""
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
    ap.add_argument("--check", action="store_true",
                    help="recompute nothing; list caches that are missing, damaged, or made "
                         "with other parameters or code (exit 1 if any)")
    ap.add_argument("--output", default=str(ROOT / "_build" / "reproduce"),
                    help="where the executed notebooks go (default _build/reproduce)")
    a = ap.parse_args(argv)
    if os.environ.get("FRONTAL_DATA"):  # chapters run in book/: pin a relative path here
        os.environ["FRONTAL_DATA"] = str(Path(os.environ["FRONTAL_DATA"]).expanduser().absolute())
    if a.check:
        if a.recompute or a.quick or a.chapter:
            ap.error("--check takes no other option")
        return check()
    try:
        sel = _select(chapters(), a.chapter)
    except ValueError as exc:
        ap.error(str(exc))
    chs = chapters()
    # the introduction assembles the ledger from the others: run it last
    sel = sorted(sel, key=lambda p: p == chs[0])
    for nb in sel:
        if nb.suffix != ".ipynb":
            continue
        t0 = time.perf_counter()
        print(f"[reproduce] {nb.relative_to(ROOT)} (recompute={a.recompute}, quick={a.quick})",
              flush=True)
        run_chapter(nb, Path(a.output), recompute=a.recompute, quick=a.quick)
        dt = time.perf_counter() - t0
        print(f"[reproduce]   done in {dt:.0f} s", flush=True)
        # the chapters' rerun boxes quote these wall times (book/run_times.json)
        record_run_time(nb.stem, "quick" if a.quick else "recompute" if a.recompute else "cached", dt)
    if a.no_build:
        return 0
    print("[reproduce] jupyter-book build .", flush=True)
    return build_book()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
