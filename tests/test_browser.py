"""The built book as a reader's browser shows it: every page in headless Chromium, at a
desktop width (1400 px) and a phone's (390 px).

The pages are served from the built HTML by a local HTTP server (nothing is fetched
from the network: MathJax is the book's own copy) and inspected through Playwright,
driving the system's Chromium (``/usr/bin/chromium``; Playwright downloads nothing).
A page fails on

- a visible ``nan`` or ``inf`` in its text (code excluded);
- raw markup left unrendered: ``{glue``, ``:::``, ``\\[``, ``\\(``, ``$$``, ``\\begin{``;
- a formula that MathJax did not typeset, or typeset with an error;
- a table, code block, image or displayed formula wider than the text column without a
  box that scrolls it, or cut by a box that hides its overflow; a page wider than the
  window;
- an internal link to a page or an anchor that does not exist.

The book tested is ``$FRONTAL_BOOK_HTML`` when set, else ``_build/html`` when it is newer
than every source (``make book`` writes it), else one built here into a temporary
directory (a few minutes). Without Chromium or Playwright the test is skipped, saying
how to install them (a failure when ``FRONTAL_REQUIRE_BROWSER`` is set, as ``.ci/run`` does).
"""
from __future__ import annotations

import functools
import http.server
import os
import shutil
import subprocess
import sys
import threading
import urllib.parse
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
WIDTHS = {"desktop": (1400, 900), "phone": (390, 844)}
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                  "--no-first-run", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync"]
INSTALL = ("install Chromium from the Debian packages (`apt-get update && apt-get install -y "
           "chromium`) and Playwright from requirements.txt (`pip install -r requirements.txt`)")


def _chromium() -> str | None:
    for name in (os.environ.get("FRONTAL_CHROMIUM"), "/usr/bin/chromium", shutil.which("chromium"),
                 shutil.which("chromium-browser")):
        if name and Path(name).exists():
            return name
    return None


def _sources():
    yield from (ROOT / "book").glob("*.ipynb")
    yield from (ROOT / "book").glob("*.md")
    yield from (ROOT / "book" / "_static").glob("*")
    yield from (ROOT / "frontal").rglob("*.py")
    yield from (ROOT / "data").glob("*")
    yield from (ROOT / f for f in ("_toc.yml", "_config.yml"))


def _current(html: Path) -> bool:
    index = html / "book" / "index.html"
    if not index.exists():
        return False
    built = index.stat().st_mtime
    return all(p.stat().st_mtime <= built for p in _sources())


@pytest.fixture(scope="module")
def book_html(tmp_path_factory) -> Path:
    if os.environ.get("FRONTAL_BOOK_HTML"):
        html = Path(os.environ["FRONTAL_BOOK_HTML"])
        assert (html / "book" / "index.html").exists(), f"no built book in {html}"
        return html
    html = ROOT / "_build" / "html"
    if _current(html):
        return html
    out = tmp_path_factory.mktemp("browser-book")
    exe = Path(sys.executable).with_name("jupyter-book")
    r = subprocess.run([str(exe) if exe.exists() else "jupyter-book", "build", "--all", str(ROOT),
                        "--builder", "html", "--path-output", str(out)],
                       capture_output=True, text=True, timeout=1800)
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr[-4000:]
    return out / "_build" / "html"


@pytest.fixture(scope="module")
def server(book_html):
    handler = functools.partial(_QuietHandler, directory=str(book_html))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    t = threading.Thread(target=httpd.serve_forever, daemon=True)
    t.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}"
    httpd.shutdown()
    httpd.server_close()


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


@pytest.fixture(scope="module")
def browser():
    missing = pytest.fail if os.environ.get("FRONTAL_REQUIRE_BROWSER") else pytest.skip
    exe = _chromium()
    if exe is None:
        missing(f"Chromium not found: {INSTALL}")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        missing(f"Playwright not installed: {INSTALL}")
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=exe, headless=True, args=CHROMIUM_FLAGS)
        yield b
        b.close()


def _pages():
    from frontal.book.reproduce import chapters

    return [p.relative_to(ROOT).with_suffix(".html").as_posix() for p in chapters(ROOT)]


# JavaScript run in each page after MathJax has finished: returns what a reader would see wrong
INSPECT = r"""
async () => {
  if (window.MathJax && MathJax.startup && MathJax.startup.promise) {
    await MathJax.startup.promise;
  }
  const out = {text: [], math: [], overflow: [], links: [], pageWidth: null};
  const skip = "pre, code, script, style, mjx-container, .math, kbd, samp, textarea";
  const walker = document.createTreeWalker(document.body, NodeFilter.SHOW_TEXT);
  const chunks = [];
  for (let n = walker.nextNode(); n; n = walker.nextNode()) {
    const el = n.parentElement;
    if (!el || el.closest(skip)) continue;
    if (!n.textContent.trim()) continue;
    if (!el.getClientRects().length) continue;              // not displayed
    const cs = getComputedStyle(el);
    if (cs.visibility === "hidden") continue;
    chunks.push(n.textContent);
  }
  out.text = chunks;
  // formulas: every Sphinx math element holds a typeset MathJax container, without errors
  for (const el of document.querySelectorAll(".math")) {
    if (!el.querySelector("mjx-container")) out.math.push("not typeset: " + el.textContent.slice(0, 80));
  }
  for (const el of document.querySelectorAll("mjx-merror, mjx-container [data-mjx-error]")) {
    out.math.push("error: " + (el.getAttribute("data-mjx-error") || el.textContent).slice(0, 80));
  }
  if (document.querySelector(".math") && !window.MathJax) out.math.push("MathJax did not load");
  // wide things: inside the text column, or in a box that scrolls them, never clipped
  const article = document.querySelector("article.bd-article") || document.querySelector("main");
  const col = article.getBoundingClientRect();
  const sel = "table, div.highlight pre, .cell_output pre, .output pre, img, mjx-container[display='true']";
  for (const el of article.querySelectorAll(sel)) {
    if (!el.getClientRects().length) continue;
    const r = el.getBoundingClientRect();
    const wide = el.scrollWidth > el.clientWidth + 1 && el.clientWidth > 0;
    let ok = true, why = "";
    for (let a = el; a && a !== article.parentElement; a = a.parentElement) {
      const cs = getComputedStyle(a);
      const ar = a.getBoundingClientRect();
      const scrolls = cs.overflowX === "auto" || cs.overflowX === "scroll";
      const clips = cs.overflowX === "hidden" || cs.overflowX === "clip";
      if (scrolls && ar.right <= col.right + 1 && ar.left >= col.left - 1) { why = ""; break; }
      if (a === el && wide && !scrolls) { ok = false; why = "content wider than its box"; break; }
      if (clips && a !== el && r.right > ar.right + 1) { ok = false; why = "cut by " + a.tagName.toLowerCase() + "." + a.className; break; }
      if (a === article && (r.right > col.right + 1 || r.left < col.left - 1)) { ok = false; why = "wider than the text column"; }
    }
    if (!ok) out.overflow.push(`${el.tagName.toLowerCase()}.${el.className} (${Math.round(r.width)} px): ${why}: ` +
                               (el.textContent || el.getAttribute("src") || "").trim().slice(0, 60));
  }
  out.pageWidth = [document.documentElement.scrollWidth, window.innerWidth];
  out.links = [...document.querySelectorAll("a[href]")].map(a => a.href);
  return out;
}
"""

NAN_INF = r"(?<![\w.-])[-−+]?(nan|NaN|NAN|inf|Inf|INF|infinity)(?![\w])"
RAW = ("{glue", ":::", "\\[", "\\(", "$$", "\\begin{", "{ref}`", "{doc}`")


def _problems(result: dict, page: str, width: str) -> list[str]:
    import re

    bad = []
    text = " ".join(result["text"])
    for m in re.finditer(NAN_INF, text):
        bad.append(f"visible {m.group(0)!r}: …{text[max(0, m.start() - 40):m.end() + 40]}…")
    for raw in RAW:
        i = text.find(raw)
        if i >= 0:
            bad.append(f"raw markup {raw!r}: …{text[max(0, i - 40):i + 60]}…")
    bad += [f"formula {m}" for m in result["math"]]
    bad += [f"overflow {o}" for o in result["overflow"]]
    sw, w = result["pageWidth"]
    if sw > w + 1:
        bad.append(f"page is {sw} px wide in a {w} px window")
    return [f"{page} at {width}: {b}" for b in bad]


def _check_links(links, page_url, base, html: Path, ids_cache: dict) -> list[str]:
    from bs4 import BeautifulSoup

    bad = []
    for href in links:
        u = urllib.parse.urlsplit(href)
        if not href.startswith(base):
            continue  # external
        path = html / urllib.parse.unquote(u.path).lstrip("/")
        if path.is_dir():
            path = path / "index.html"
        if not path.exists():
            bad.append(f"{page_url}: broken link {href[len(base):]}")
            continue
        if u.fragment and path.suffix == ".html":
            if path not in ids_cache:
                soup = BeautifulSoup(path.read_text(errors="replace"), "html.parser")
                ids_cache[path] = {t.get("id") for t in soup.find_all(id=True)} | {
                    t.get("name") for t in soup.find_all("a", attrs={"name": True})}
            if urllib.parse.unquote(u.fragment) not in ids_cache[path]:
                bad.append(f"{page_url}: link to a missing anchor {href[len(base):]}")
    return bad


def test_every_page_reads_right_in_a_browser(book_html, server, browser):
    problems, ids_cache = [], {}
    pages = _pages()
    for width, (w, h) in WIDTHS.items():
        ctx = browser.new_context(viewport={"width": w, "height": h})
        # nothing leaves the machine: any request outside the local server is refused
        ctx.route("**/*", lambda route: route.continue_() if route.request.url.startswith(server)
                  or route.request.url.startswith("data:") else route.abort())
        pg = ctx.new_page()
        for page in pages:
            url = f"{server}/{page}"
            resp = pg.goto(url, wait_until="load")
            assert resp is not None and resp.ok, f"{page}: HTTP {resp and resp.status}"
            result = pg.evaluate(INSPECT)
            problems += _problems(result, page, width)
            if width == "desktop":
                problems += _check_links(result["links"], page, server, book_html, ids_cache)
        ctx.close()
    assert not problems, f"{len(problems)} problems:\n" + "\n".join(problems[:80])


def test_the_check_fails_on_what_it_looks_for():
    """The page inspection flags a nan, raw markup, a math error and a wide page."""
    result = {"text": ["ω = nan rad/s", "see {glue:text}`x`"], "math": ["not typeset: x"],
              "overflow": ["table. (900 px): wider than the text column"], "pageWidth": [500, 390]}
    found = _problems(result, "p.html", "phone")
    assert len(found) == 5, found
    clean = {"text": ["finance, Infinite, nano: 3.5 rad/s", "inflow"], "math": [], "overflow": [],
             "pageWidth": [390, 390]}
    assert _problems(clean, "p.html", "phone") == []
