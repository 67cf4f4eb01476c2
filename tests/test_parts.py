"""Three parts: the paper section by section, then what goes beyond it, then the
reference pages; one numbering runs through the first two."""
from __future__ import annotations

from frontal.book import claims
from frontal.book import reproduce as R


def test_paper_part_then_beyond_part_then_reference():
    parts = R.parts()
    numbered = [p for p in parts if p["numbered"]]
    assert [p["caption"] for p in numbered] == ["The paper, section by section", "Beyond the paper"]
    # the numbered parts come first, the unnumbered (reference) pages after them
    assert [p["numbered"] for p in parts] == sorted((p["numbered"] for p in parts), reverse=True)
    nums = R.chapter_numbers()
    paper = [nums[p] for p in numbered[0]["pages"]]
    beyond = [nums[p] for p in numbered[1]["pages"]]
    assert paper == list(range(1, len(paper) + 1))
    assert beyond == list(range(len(paper) + 1, len(paper) + len(beyond) + 1))


def test_every_claim_is_tested_in_the_papers_part():
    paper = {p.stem for p in R.parts()[0]["pages"]}
    outside = {c: ch for c, ch in claims.TESTED_IN.items() if ch not in paper}
    assert not outside, outside
