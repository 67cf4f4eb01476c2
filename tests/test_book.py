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
    from frontal.book.reproduce import chapters, run_chapter

    tmp = tmp_path_factory.mktemp("book")
    data = tmp / "data"
    data.mkdir()
    old = os.environ.get("FRONTAL_DATA")
    os.environ["FRONTAL_DATA"] = str(data)  # inherited by the papermill kernels
    try:
        chs = chapters(ROOT)
        (tmp / "book").mkdir()
        # every chapter before the first page: it shows the ledger they fill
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
    for d in ("_static", "_ext"):  # the book's CSS and its Sphinx hook (book/_ext)
        if (ROOT / "book" / d).exists():
            shutil.copytree(ROOT / "book" / d, tmp / "book" / d)
    if (ROOT / "book" / "figures").exists():
        shutil.copytree(ROOT / "book" / "figures", tmp / "book" / "figures")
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


def _page(html, nb):
    return (html / nb.relative_to(ROOT).with_suffix(".html")).read_text()


def test_figures_embedded(built_book):
    chs, html = built_book
    for nb in chs:
        if nb.suffix == ".ipynb" and _has_code(nb):  # a page of prose only shows no figure
            assert re.search(r"<img[^>]+src=", _page(html, nb)), f"no figure in {nb.name}"


def _has_code(nb):
    import json

    return any(c["cell_type"] == "code" for c in json.loads(nb.read_text())["cells"])


def test_claims_ledger_rendered(built_book):
    chs, html = built_book
    text = (html / chs[0].relative_to(ROOT).with_suffix(".html")).read_text()
    assert "<table" in text
    for i in range(1, 20):
        assert f">C{i}<" in text, f"C{i} missing from the ledger"
    assert re.search(r">(reproduced|partly|not|not yet computed)<", text)


# --- the built HTML as a reader sees it -----------------------------------
def _soup(path):
    from bs4 import BeautifulSoup

    return BeautifulSoup(path.read_text(), "html.parser")


def test_every_page_has_a_title(built_book):
    chs, html = built_book
    for nb in chs:
        soup = _soup(html / nb.relative_to(ROOT).with_suffix(".html"))
        h1 = soup.find("h1")
        assert h1 is not None and h1.get_text(strip=True), f"{nb.name}: no <h1> title"
        assert soup.title and soup.title.get_text(strip=True), f"{nb.name}: no <title>"


def test_every_figure_has_alt_text(built_book):
    chs, html = built_book
    for nb in chs:
        for img in _soup(html / nb.relative_to(ROOT).with_suffix(".html")).find_all("img"):
            alt = (img.get("alt") or "").strip()
            src = img.get("src", "")
            if "logo" in " ".join(img.get("class", [])) or "_static" in src:
                continue  # theme images
            # myst-nb falls back to the file name when a cell gives no alt text
            assert alt and not re.search(r"\.(png|jpe?g|svg)$", alt), \
                f"{nb.name}: figure {src} has no alt text ({alt!r})"


def test_ledger_links_resolve(built_book):
    chs, html = built_book
    page = html / chs[0].relative_to(ROOT).with_suffix(".html")
    links = [a["href"] for a in _soup(page).select("table.ledger a[href]")]
    assert len(links) >= 2 * 19, f"ledger has {len(links)} links"
    for href in links:
        target, _, frag = href.partition("#")
        dest = (page.parent / target).resolve()
        assert dest.exists(), f"ledger link {href}: no page {dest.name}"
        if frag:
            assert _soup(dest).find(id=frag) is not None, f"ledger link {href}: no #{frag}"


def test_no_cell_holds_a_traceback(built_book):
    chs, html = built_book
    for nb in chs:
        soup = _soup(html / nb.relative_to(ROOT).with_suffix(".html"))
        for out in soup.select(".cell_output, .output"):
            text = out.get_text(" ")
            assert "Traceback (most recent call last)" not in text, f"traceback in {nb.name}"
        assert not soup.select(".output.traceback, .output.error"), f"error output in {nb.name}"


def test_glued_numbers_resolved(built_book):
    chs, html = built_book
    for nb in chs:
        text = (html / nb.relative_to(ROOT).with_suffix(".html")).read_text()
        assert "{glue" not in text, f"unresolved glue role in {nb.name}"
