"""``python -m frontal reproduce``: rerun the book's chapters, then build the book.

Each chapter listed in ``_toc.yml`` is executed with papermill, passing its
``parameters`` cell ``recompute`` and ``quick``. With ``--recompute`` every
chapter recomputes its results and rewrites its caches under ``data/``;
without it, chapters read their caches (recomputing only what is missing or
was made with other parameters). The introduction, whose claims ledger is
assembled from the other chapters' results, runs last. Finally
``jupyter-book build --all`` renders the HTML book into ``_build/html``.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

from .rerun import record_run_time

ROOT = Path(__file__).resolve().parent.parent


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


def _select(chs: list[Path], names) -> list[Path]:
    if not names:
        return chs
    sel = []
    for n in names:
        hit = [c for c in chs if c.stem == n or c.stem.startswith(n) or n in c.stem]
        if not hit:
            raise SystemExit(f"reproduce: no chapter matches {n!r}; chapters: "
                             f"{', '.join(c.stem for c in chs)}")
        sel += [h for h in hit if h not in sel]
    return sel


def run_chapter(nb: Path, out_dir: Path, recompute=False, quick=False, kernel="python3",
                extra: dict | None = None) -> Path:
    """Execute one chapter with papermill; returns the executed copy's path."""
    import papermill as pm

    out_dir.mkdir(parents=True, exist_ok=True)
    out = out_dir / nb.name
    params = {"recompute": bool(recompute), "quick": bool(quick), **(extra or {})}
    declared = pm.inspect_notebook(str(nb))
    params = {k: v for k, v in params.items() if k in declared}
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


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m frontal reproduce",
                                 description="Rerun the book's chapters and build the book.")
    ap.add_argument("--recompute", action="store_true",
                    help="recompute every result (rewrites the caches under data/)")
    ap.add_argument("--quick", action="store_true",
                    help="small grids into separate cache keys (as CI does)")
    ap.add_argument("--chapter", action="append", default=[], metavar="NAME",
                    help="run only this chapter (file stem or a prefix such as 05); repeatable")
    ap.add_argument("--no-build", action="store_true", help="do not build the HTML book")
    ap.add_argument("--output", default=str(ROOT / "_build" / "reproduce"),
                    help="where the executed notebooks go (default _build/reproduce)")
    a = ap.parse_args(argv)
    chs = chapters()
    sel = _select(chs, a.chapter)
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
