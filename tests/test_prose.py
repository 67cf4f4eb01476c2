"""frontal.book.tables.prose: generated sentences shown as the text they are."""
import html
import re

from hypothesis import given, settings, strategies as st
from markdown_it import MarkdownIt
from mdit_py_plugins.dollarmath import dollarmath_plugin

from frontal.book.tables import escape_markdown, prose

# the parser the book's Markdown goes through (MyST is markdown-it with these plugins)
_MD = MarkdownIt("commonmark").enable("table").use(dollarmath_plugin)


def _shown(markdown: str) -> str:
    """The text a reader sees: the rendered HTML without tags, entities decoded."""
    out = _MD.render(markdown)
    assert "class=\"math" not in out, out  # nothing became dollar math
    return html.unescape(re.sub(r"<[^>]+>", "", out)).strip()


@settings(max_examples=300, deadline=None)
@given(st.text(alphabet="ab 019_*$[]()<>|#~`\\-+=×ω−^!.", min_size=1, max_size=40))
def test_escaped_text_shows_as_written(text):
    """Any one line (prose strips them) shows as written: inline markup, dollar math, and a
    start that would open a list, a heading or a thematic break ("- ", "1. ", "# ", "---")."""
    text = text.strip()
    if text:
        assert _shown(escape_markdown(text)) == text


def test_sentences_of_the_book_render_literally():
    s = ("C4 Our threshold is 0.424 m: the sensitivity grows as (w/w_thr − 1)^-0.87; "
         "*not* [a link](x) and $2 not math$ | no table")
    md = prose(s).data
    assert md.startswith("**C4** ")
    assert _shown(md) == s
    boxed = prose("one\n\ntwo", title="Why").data
    assert boxed.startswith(":::{admonition} Why") and boxed.endswith(":::")
    assert "one\n\ntwo" in boxed
