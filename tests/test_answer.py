"""The first page's answer in words: each sentence's direction holds for the cached data."""
from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from frontal.book import answer

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def facts():
    return answer.facts()


def test_every_statement_holds_for_the_committed_results(facts):
    held = answer.statements_hold(facts)
    assert held and all(held.values()), {k: v for k, v in held.items() if not v}


def test_the_statements_can_fail(facts):
    """Each check turns false when its numbers turn the other way (none is vacuous)."""
    flips = {"eq5_fails": {"maxdev_fixed_hip": 0.5},
             "ankle_worse": {"maxdev_fixed_ankle": facts["maxdev_fixed_hip"] - 0.1},
             "scaling": {"a_fixed_hip": 0.9},
             "bounce_above_natural": {"bounce_ratio_lo": 0.95},
             "bounce_beats_eq5": {"bmaxdev_fixed_hip": facts["maxdev_fixed_hip"] + 0.1},
             "ankle_below_bounce": {"bounce_edge_median_fixed_ankle": 0.2},
             "edge_at_bounce": {"bounce_edge_median_fixed_hip": 1.5}}
    assert set(flips) == set(answer.STATEMENTS)
    for name, change in flips.items():
        assert not answer.statements_hold({**facts, **change})[name], name


def test_the_numbers_are_the_chapters_own(facts):
    """The answer's numbers are those chapters 8 and 16 show: the fit of the dimensionless
    cohort and eq. 5's largest miss on the fresh models, in their ranges."""
    assert 1.0 < facts["a_fixed_hip"] < 2.0 and 0.0 <= facts["c_fixed_hip"] < 1.0
    assert facts["maxdev_fixed_ankle"] > facts["maxdev_fixed_hip"] > 1.0
    assert 1.0 < facts["bounce_ratio_lo"] <= facts["bounce_ratio_hi"] < 2.0


def test_the_first_page_states_the_answer_before_the_figure():
    """The answer is the first cell's prose, with every glued number of the answer, and
    comes before the at-a-glance figure."""
    cells = json.loads((ROOT / "book" / "index.ipynb").read_text())["cells"]
    first = "".join(cells[0]["source"])
    code = "".join("".join(c["source"]) for c in cells if c["cell_type"] == "code")
    used = set(re.findall(r"\{glue:text\}`ans_(\w+?)(?::|`)", first))
    for k in used:  # glued as "ans_<fact>" from answer.facts(), or by its own name
        assert f'"{k}"' in code or f'"ans_{k}"' in code, f"ans_{k} is not glued"
    facts_used = {"maxdev_fixed_hip", "maxdev_fixed_ankle", "a_fixed_hip", "c_fixed_hip",
                  "bounce_ratio_lo", "bounce_ratio_hi", "tol", "bmaxdev_fixed_hip",
                  "bmedrel_fixed_hip", "bmaxdev_fixed_ankle"}
    assert facts_used <= used, facts_used - used
    fig = next(i for i, c in enumerate(cells) if "glue:figure" in "".join(c["source"]))
    assert fig > 0
