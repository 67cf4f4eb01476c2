"""The executable book: every chapter runs with its quick parameters, and the HTML builds.

Slow (a few minutes on 2 cores): selected with ``-m book``, e.g.
``pytest -m book tests/test_book.py``. Quick caches go to a temporary data
directory (``FRONTAL_DATA``), so the committed full-size results are never
touched; the book is then built from the executed notebooks (execution off)
into a temporary directory.
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

pytestmark = pytest.mark.book

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def built_book(tmp_path_factory):
    from frontal.reproduce import chapters, run_chapter

    tmp = tmp_path_factory.mktemp("book")
    data = tmp / "data"
    data.mkdir()
    old = os.environ.get("FRONTAL_DATA")
    os.environ["FRONTAL_DATA"] = str(data)  # inherited by the papermill kernels
    try:
        chs = chapters(ROOT)
        (tmp / "book").mkdir()
        # every chapter except the introduction first: it shows the ledger they fill
        order = chs[1:] + chs[:1]
        for nb in order:
            if nb.suffix == ".ipynb":
                run_chapter(nb, tmp / "book", quick=True)
            else:
                shutil.copy(nb, tmp / "book" / nb.name)
    finally:
        if old is None:
            os.environ.pop("FRONTAL_DATA", None)
        else:
            os.environ["FRONTAL_DATA"] = old
    cfg = yaml.safe_load((ROOT / "_config.yml").read_text())
    cfg["execute"]["execute_notebooks"] = "off"  # already executed above
    (tmp / "_config.yml").write_text(yaml.safe_dump(cfg, sort_keys=False))
    shutil.copy(ROOT / "_toc.yml", tmp / "_toc.yml")
    exe = Path(sys.executable).with_name("jupyter-book")
    r = subprocess.run([str(exe) if exe.exists() else "jupyter-book", "build", str(tmp),
                        "--path-output", str(tmp / "out")], capture_output=True, text=True,
                       timeout=900)
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr[-4000:]
    return chs, tmp / "out" / "_build" / "html"


def test_every_chapter_built(built_book):
    chs, html = built_book
    for nb in chs:
        page = html / nb.relative_to(ROOT).with_suffix(".html")
        assert page.exists(), f"missing page {page}"


def test_figures_embedded(built_book):
    chs, html = built_book
    for nb in chs[1:]:  # the introduction has tables, not figures
        if nb.suffix != ".ipynb":  # text appendix pages (architecture) have no figures
            continue
        text = (html / nb.relative_to(ROOT).with_suffix(".html")).read_text()
        assert re.search(r"<img[^>]+src=", text), f"no figure in {nb.name}"


def test_claims_ledger_rendered(built_book):
    chs, html = built_book
    text = (html / chs[0].relative_to(ROOT).with_suffix(".html")).read_text()
    assert "<table" in text
    for i in range(1, 20):
        assert f">C{i}<" in text, f"C{i} missing from the ledger"
    assert re.search(r">(reproduced|partly|not|not yet computed)<", text)


def test_glued_numbers_resolved(built_book):
    chs, html = built_book
    for nb in chs:
        text = (html / nb.relative_to(ROOT).with_suffix(".html")).read_text()
        assert "{glue" not in text, f"unresolved glue role in {nb.name}"
