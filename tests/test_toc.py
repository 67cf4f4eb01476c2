"""One chapter numbering: the book's sidebar, the file names, ``reproduce --chapter N`` and
the prose's cross-references all give a chapter the same number."""
from __future__ import annotations

import json
import re
from pathlib import Path

from frontal.book import reproduce as R

ROOT = Path(__file__).resolve().parent.parent


def _markdown(path: Path) -> str:
    if path.suffix == ".md":
        return path.read_text()
    return "\n".join("".join(c["source"]) for c in json.loads(path.read_text())["cells"]
                     if c["cell_type"] == "markdown")


def test_sidebar_numbers_are_the_file_numbers():
    nums = R.chapter_numbers()
    assert nums, "no numbered part"
    for path, n in nums.items():
        assert path.stem.split("_", 1)[0].isdigit(), f"{path.name}: numbered page without a number"
        assert int(path.stem.split("_", 1)[0]) == n, f"{path.name} is numbered {n} in the book"
        assert R._select(R.chapters(), [str(n)]) == [path]  # reproduce --chapter N
    numbered_files = {p for p in (ROOT / "book").glob("[0-9][0-9]_*.ipynb")}
    assert numbered_files == set(nums), numbered_files ^ set(nums)


def test_root_page_and_reference_pages_are_unnumbered():
    chs = R.chapters()
    nums = R.chapter_numbers()
    assert chs[0].stem == "index" and chs[0] not in nums
    ref = [p for part in R.parts() if not part["numbered"] for p in part["pages"]]
    assert ref and not any(p.stem[:2].isdigit() for p in ref)
    assert (ROOT / "book" / "getting_started.md") in ref


def test_beyond_the_paper_chapters_say_so_first():
    beyond = [p for part in R.parts() if (part["caption"] or "").startswith("Beyond the paper")
              for p in part["pages"]]
    assert beyond
    for p in beyond:
        body = [ln for ln in _markdown(p).splitlines() if ln.strip() and not ln.startswith(("#", "("))]
        assert body[0].startswith("*Beyond the paper"), f"{p.name} opens with {body[0][:60]!r}"


def test_chapter_cross_references_use_the_same_numbers():
    """'chapter N' linked to a chapter file names that file's number."""
    link = re.compile(r"[Cc]hapters? (\d+)\]\((\d\d)_[a-z_]+\.ipynb")
    seen = 0
    for p in R.chapters():
        for n, f in link.findall(_markdown(p)):
            seen += 1
            assert int(n) == int(f), f"{p.name}: 'chapter {n}' links chapter {f}"
    assert seen


def test_a_chapter_gives_one_rerun_instruction():
    """The rerun box is a chapter's only rerun recipe: its prose gives no second command
    (the getting-started page and the introduction explain the options)."""
    for p in R.chapter_numbers():
        if p.stem == "01_introduction":
            continue
        text = _markdown(p)
        for recipe in ("papermill book/", "reproduce --chapter", "reproduce --recompute"):
            assert recipe not in text, f"{p.name} gives a second rerun instruction: {recipe}"
