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
- an internal link to a page or an anchor that does not exist;
- at 1400 px, a table wider than the text column (one the reader would scroll sideways),
  unless it sits in a dropdown or a box marked ``wide-table``.

The book tested is ``$FRONTAL_BOOK_HTML`` when set, else ``_build/html`` when it is newer
than every source (``make book`` writes it), else one built here into a temporary
directory (a few minutes). Without Chromium or Playwright the test is skipped, saying
how to install them (a failure when ``FRONTAL_REQUIRE_BROWSER`` is set, as ``.ci/run`` does).
"""
from __future__ import annotations

import functools
import http.server
import json
import math
import os
import re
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
    yield from (ROOT / "book" / "_ext").glob("*.py")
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
  const chunks = [], apiChunks = [];
  for (let n = walker.nextNode(); n; n = walker.nextNode()) {
    const el = n.parentElement;
    if (!el || el.closest(skip)) continue;
    if (!n.textContent.trim()) continue;
    if (!el.getClientRects().length) continue;              // not displayed
    const cs = getComputedStyle(el);
    if (cs.visibility === "hidden") continue;
    // the API reference describes values ("nan where none was found"): no nan check there
    (el.closest("dl.py") ? apiChunks : chunks).push(n.textContent);
  }
  out.text = chunks;
  out.apiText = apiChunks;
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
  // tables a reader must scroll sideways to read: wider than the text column, outside a
  // dropdown (a <details> box) or a box marked "wide-table" that the reader opens or expects
  out.scrolled = [];
  for (const el of article.querySelectorAll("table")) {
    if (!el.getClientRects().length) continue;
    if (el.closest("details, .dropdown, .toggle-details, .wide-table")) continue;
    // a table in a scroll box (or itself one: display block) is as wide as its content
    let w = Math.max(el.getBoundingClientRect().width, el.scrollWidth);
    for (let a = el.parentElement; a && a !== article; a = a.parentElement) {
      const cs = getComputedStyle(a);
      if (cs.overflowX === "auto" || cs.overflowX === "scroll") { w = Math.max(w, a.scrollWidth); break; }
    }
    if (w > col.width + 1) {
      const cap = el.querySelector("caption");
      out.scrolled.push(`${Math.round(w)} px in a ${Math.round(col.width)} px column: ` +
                        ((cap && cap.textContent) || el.textContent || "").trim().slice(0, 80));
    }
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
    text += " " + " ".join(result.get("apiText", []))
    for raw in RAW:
        i = text.find(raw)
        if i >= 0:
            bad.append(f"raw markup {raw!r}: …{text[max(0, i - 40):i + 60]}…")
    bad += [f"formula {m}" for m in result["math"]]
    bad += [f"overflow {o}" for o in result["overflow"]]
    if width == "desktop":
        bad += [f"table needs sideways scrolling: {t}" for t in result.get("scrolled", [])]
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
    wide = {**result, "scrolled": ["1100 px in a 820 px column: mass m (kg)"]}
    assert len(_problems(wide, "p.html", "desktop")) == 6       # a table to scroll, at 1400 px
    assert len(_problems(wide, "p.html", "phone")) == 5         # a phone scrolls tables
    clean = {"text": ["finance, Infinite, nano: 3.5 rad/s", "inflow"], "math": [], "overflow": [],
             "pageWidth": [390, 390]}
    assert _problems(clean, "p.html", "phone") == []


# --- one fact, one value ------------------------------------------------------
FACTS = {
    "fixed-hip ω_s,min at the benchmark robot": [
        ("index", "glance_fixed_hip"), ("02_models", "bench_fixed_hip"),
        ("13_design", "design_fixed_hip_omega_min"), ("16_linear_theory", "lt_bench_nl_fixed_hip")],
    "fixed-ankle ω_s,min at the benchmark robot": [
        ("index", "glance_fixed_ankle"), ("02_models", "bench_fixed_ankle"),
        ("16_linear_theory", "lt_bench_nl_fixed_ankle")],
    "eq. 5 at the benchmark robot": [("index", "glance_pred"), ("02_models", "bench_pred")],
    "eq. 5's largest miss on the fresh fixed-hip models": [
        ("index", "ans_maxdev_fixed_hip"), ("08_prediction", "c8_fixed_hip_maxdev")],
    "eq. 5's largest miss on the fresh fixed-ankle models": [
        ("index", "ans_maxdev_fixed_ankle"), ("08_prediction", "c8_fixed_ankle_maxdev")],
    "refitted coefficient of ω_n (fixed hip)": [("index", "ans_a_fixed_hip"), ("08_prediction", "c8_own_a")],
    "refitted coefficient of ω_p (fixed hip)": [("index", "ans_c_fixed_hip"), ("08_prediction", "c8_own_c")],
    "smallest ω_b/ω_n over the cohort": [("index", "ans_bounce_ratio_lo"), ("16_linear_theory", "lt_ratio_lo")],
    "largest ω_b/ω_n over the cohort": [("index", "ans_bounce_ratio_hi"), ("16_linear_theory", "lt_ratio_hi")],
}
"""Named facts that more than one page shows: ``{fact: [(page, glue key), ...]}``."""

_ROLE = re.compile(r"\{glue(?::text)?\}`([A-Za-z0-9_]+)(?::([^`]*))?`")


def _glued(html: Path) -> dict:
    """``{page: {key: value}}`` from the build's executed notebooks (numbers as floats)."""
    out = {}
    for f in (html.parent / "jupyter_execute" / "book").glob("*.glue.json"):
        page = f.name[: -len(".glue.json")]
        vals = {}
        for k, o in json.loads(f.read_text()).items():
            try:
                vals[k] = float(o.get("data", {}).get("text/plain", ""))
            except ValueError:
                pass
        out[page] = vals
    return out


def _shown(page: str) -> dict:
    """``{key: [format spec, ...]}``: how the page's prose shows each glued number."""
    nb = ROOT / "book" / f"{page}.ipynb"
    text = "\n".join("".join(c["source"]) for c in json.loads(nb.read_text())["cells"]
                     if c["cell_type"] == "markdown")
    shown = {}
    for key, spec in _ROLE.findall(text):
        shown.setdefault(key, []).append(spec or "")
    return shown


def _step(spec: str, value: float) -> float:
    """Half the last shown digit's unit for a format spec (".2f" -> 0.005)."""
    m = re.search(r"\.(\d+)([fe%])", spec)
    if not m:
        return 0.0
    d, kind = int(m.group(1)), m.group(2)
    if kind == "e":
        return 0.5 * 10 ** (math.floor(math.log10(abs(value))) - d) if value else 0.0
    return 0.5 * 10 ** -d / (100 if kind == "%" else 1)  # "%" shows 100 x the value


def test_one_fact_one_value(book_html):
    """A fact that several pages show is glued from one source: the pages' values agree
    to within the digits each shows (15.456 and 15.46 agree; 15.449 and 15.46 do not), and
    a glue key shown in two pages has one value."""
    glued = _glued(book_html)
    assert glued, f"no glued values under {book_html.parent / 'jupyter_execute'}"
    bad = []
    for fact, where in FACTS.items():
        shown = []
        for page, key in where:
            assert key in glued.get(page, {}), f"{fact}: {page} glues no {key}"
            v = glued[page][key]
            for spec in _shown(page).get(key, ["full"]):
                shown.append((page, key, v, _step(spec, v) if spec != "full" else 0.0))
        for i, (p1, k1, v1, s1) in enumerate(shown):
            for p2, k2, v2, s2 in shown[i + 1:]:
                if abs(v1 - v2) > max(s1, s2) + 1e-9 * max(1.0, abs(v1)):
                    bad.append(f"{fact}: {p1} {k1} = {v1} but {p2} {k2} = {v2}")
    by_key = {}
    for page, vals in glued.items():
        for k, v in vals.items():
            by_key.setdefault(k, {})[page] = v
    for k, pages in by_key.items():
        if len(set(pages.values())) > 1:
            bad.append(f"glue key {k} has different values in {pages}")
    assert not bad, "\n".join(bad)


def test_two_displays_of_one_value_agree_only_within_their_digits():
    assert _step(".2f", 15.456) == 0.005 and _step("", 1.0) == 0.0
    assert abs(15.456 - 15.46) <= _step(".2f", 15.46)       # one value, two precisions
    assert abs(15.449 - 15.46) > _step(".2f", 15.46)         # two values


# --- a dash has one meaning -----------------------------------------------------


def _unexplained_dashes(page_html: str) -> list:
    """Captions (or first cells) of the tables of a page that show a "—" cell without the
    note that says what it means (:data:`frontal.book.tables.MISSING`)."""
    from bs4 import BeautifulSoup

    from frontal.book.tables import DASH

    bad = []
    for t in BeautifulSoup(page_html, "html.parser").select("article table"):
        if not any(td.get_text(strip=True) == DASH for td in t.find_all("td")):
            continue
        cap = t.find("caption")
        if cap is None or cap.find(class_="table-note") is None:
            bad.append((cap.get_text(" ", strip=True) if cap else t.get_text(" ", strip=True))[:80])
    return bad


def test_every_dash_in_a_table_says_what_it_means(book_html):
    bad = []
    for page in _pages():
        f = book_html / page
        if f.exists():
            bad += [f"{page}: {t}" for t in _unexplained_dashes(f.read_text(errors="replace"))]
    assert not bad, "tables with a dash and no note on what it means:\n" + "\n".join(bad)


def test_the_dash_check_flags_a_bare_dash():
    page = ('<article><table><caption>x</caption><tr><td>—</td></tr></table>'
            '<table><caption>y<br><span class="table-note">—: not computed</span></caption>'
            '<tr><td>—</td></tr></table><table><tr><td>1</td></tr></table></article>')
    assert _unexplained_dashes(page) == ["x"]
