"""The book: built by ``python -m fricsym book`` and opened in a real headless Chromium.

The browser is Debian's ``chromium`` with its ``chromedriver`` (``.ci/run`` installs them
when missing), driven by selenium over file:// URLs, as a reader opens the site offline.
"""

import inspect
import json
import re
import shutil
import subprocess
import sys
import time
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlparse

import pytest

from fricsym import formulas
from fricsym.book import _checks_of, notebook_checks

ROOT = Path(__file__).resolve().parent.parent
CHROMIUM, CHROMEDRIVER = shutil.which("chromium"), shutil.which("chromedriver")
BROWSER_FLAGS = [
    "--headless=new",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--window-size=1200,900",
]


MARK = "output of the main job, not the committed notebook"


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """The book built from the committed notebooks plus a main-job output holding one of them."""
    base = tmp_path_factory.mktemp("book")
    run = base / "reproduce"
    (run / "notebooks").mkdir(parents=True)
    nb = json.loads((ROOT / "notebooks" / "02_3_piecewise_map.ipynb").read_text(encoding="utf-8"))
    nb["cells"][0]["source"] = "".join(nb["cells"][0]["source"]) + f"\n\n{MARK}\n"
    (run / "notebooks" / "02_3_piecewise_map.ipynb").write_text(json.dumps(nb), encoding="utf-8")
    out = base / "site"
    start = time.perf_counter()
    res = subprocess.run(
        [sys.executable, "-m", "fricsym", "book", "--out", str(out), "--from", str(run)],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert res.returncode == 0, res.stdout + res.stderr
    print(f"book built in {time.perf_counter() - start:.1f} s")
    return out


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    assert CHROMIUM and CHROMEDRIVER, (
        "the browser test needs Debian's chromium and chromium-driver (apt-get install -y chromium chromium-driver)"
    )
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in BROWSER_FLAGS + [f"--user-data-dir={tmp_path_factory.mktemp('chromium-profile')}"]:
        options.add_argument(flag)
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    driver.set_script_timeout(60)
    yield driver
    driver.quit()


# after MathJax has finished (its startup promise), what the reader sees on the page
_INSPECT = """
const done = arguments[arguments.length - 1];
const ready = (window.MathJax && MathJax.startup && MathJax.startup.promise) || Promise.resolve();
ready.then(() => done({
  mathjax: !!(window.MathJax && MathJax.startup),
  math_sources: document.querySelectorAll('.math, span.math, div.math').length,
  typeset: document.querySelectorAll('mjx-container').length,
  errors: Array.from(document.querySelectorAll('mjx-merror, [data-mjx-error]')).map(e => e.textContent).slice(0, 5),
  images: Array.from(document.images).map(i => ({src: i.getAttribute('src'), ok: i.complete && i.naturalWidth > 0})),
  links: Array.from(document.querySelectorAll('a[href]')).map(a => a.href),
  resources: Array.from(document.querySelectorAll('script[src], link[href], img[src]'))
                  .map(e => e.src || e.href),
}));
"""


class _Ids(HTMLParser):
    def __init__(self):
        super().__init__()
        self.ids = set()

    def handle_starttag(self, tag, attrs):
        self.ids.update(v for k, v in attrs if k in {"id", "name"} and v)


_IDS: dict[Path, set[str]] = {}


def _ids(path: Path) -> set[str]:
    """The ids and anchor names of a page (parsed once)."""
    if path not in _IDS:
        parser = _Ids()
        parser.feed(path.read_text(encoding="utf-8"))
        _IDS[path] = parser.ids
    return _IDS[path]


def _pages(site):
    return sorted(p for p in site.rglob("*.html") if "_static" not in p.parts)


def test_book_has_every_notebook_and_the_references(site):
    pages = {p.relative_to(site).as_posix() for p in _pages(site)}
    expected = {f"notebooks/{p.stem}.html" for p in (ROOT / "notebooks").glob("*.ipynb")}
    assert expected and expected <= pages
    assert {"index.html", "docs/model.html", "formulas.html", "api.html"} <= pages
    # the main job's copy replaced the committed one; the others come from the repository
    assert MARK in (site / "notebooks" / "02_3_piecewise_map.html").read_text(encoding="utf-8")
    assert MARK not in (site / "notebooks" / "02_2_simplest_model.html").read_text(encoding="utf-8")
    # offline: no resource of the site is fetched from the network
    for page in _pages(site):
        text = page.read_text(encoding="utf-8")
        assert not re.search(r"""<(script|link|img)[^>]+(src|href)=["'](https?:)?//""", text), page


def test_pages_typeset_load_and_link_in_chromium(site, browser):
    start = time.perf_counter()
    typeset_pages = 0
    for page in _pages(site):
        rel = page.relative_to(site).as_posix()
        browser.get(page.as_uri())
        seen = browser.execute_async_script(_INSPECT)
        # Sphinx loads MathJax only on pages with math
        assert seen["mathjax"] or not seen["math_sources"], f"{rel}: MathJax did not start"
        assert not seen["errors"], f"{rel}: MathJax errors {seen['errors']}"
        # every math source became typeset output (MathJax replaces the TeX by mjx-container)
        assert seen["typeset"] >= seen["math_sources"], f"{rel}: {seen['typeset']} of {seen['math_sources']} typeset"
        typeset_pages += seen["typeset"] > 0
        broken = [i["src"] for i in seen["images"] if not i["ok"]]
        assert not broken, f"{rel}: images that did not load: {broken}"
        for url in seen["resources"]:
            assert urlparse(url).scheme == "file", f"{rel}: loads {url} from the network"
        for url in seen["links"]:
            parsed = urlparse(url)
            if parsed.scheme != "file":
                continue
            target = Path(unquote(parsed.path))
            assert target.exists(), f"{rel}: link to missing {target.relative_to(site)}"
            if parsed.fragment and target.suffix == ".html":
                assert unquote(parsed.fragment) in _ids(target), f"{rel}: no anchor #{parsed.fragment} in {target.name}"
    print(f"{len(_pages(site))} pages checked in the browser in {time.perf_counter() - start:.1f} s")
    # the model, the formula reference and the derivation notebooks carry equations
    assert typeset_pages >= 5


def test_notebook_figures_are_images_in_the_book(site, browser):
    nb = json.loads((ROOT / "notebooks" / "02_3_piecewise_map.ipynb").read_text(encoding="utf-8"))
    pngs = sum("image/png" in out.get("data", {}) for c in nb["cells"] for out in c.get("outputs", []))
    browser.get((site / "notebooks" / "02_3_piecewise_map.html").as_uri())
    seen = browser.execute_async_script(_INSPECT)
    assert pngs > 0 and sum(i["ok"] for i in seen["images"]) == pngs


def test_formula_reference_lists_every_spec_with_its_symbols(site):
    page = (site / "formulas.html").read_text(encoding="utf-8")
    # one <h4> per formula, its name the first literal of the heading
    heading = re.compile(r'<code[^>]*><span class="pre">([^<]+)</span></code>')
    sections = {m[1]: part.split("</section>", 1)[0] for part in page.split("<h4>")[1:] if (m := heading.match(part))}
    assert set(formulas.specs()) | set(formulas.names()) <= set(sections)
    for name, spec in formulas.specs().items():
        assert 'class="math' in sections[name], f"{name}: no equation"
        for arg in spec.args:
            assert f'<span class="pre">{arg}</span>' in sections[name], f"{name}: symbol {arg} missing"
    # the check citing W's equation appears under W, with the error it measured
    assert "map (2.34) equals adaptive integration of (2.28) over one period" in sections["W"]
    assert "max relative error" in sections["W"]


def test_every_formula_in_the_reference_shows_its_accuracy(site):
    page = (site / "formulas.html").read_text(encoding="utf-8")
    heading = re.compile(r'<code[^>]*><span class="pre">([^<]+)</span></code>')
    sections = {m[1]: part.split("</section>", 1)[0] for part in page.split("<h4>")[1:] if (m := heading.match(part))}
    assert set(formulas.specs()) | set(formulas.names()) <= set(sections)
    for name, body in sections.items():
        text = re.sub(r"<[^>]+>", "", body)
        assert "Accuracy:" in text and "not stated" not in text, f"{name}: no accuracy shown"
        dispatcher = getattr(getattr(formulas, name, None), "methods", None)
        for method in dispatcher or ():
            assert f'method="{method}"' in text.replace("&quot;", '"'), f"{name}: no accuracy of method {method}"
    assert "exact (symbolic identity)" in re.sub(r"<[^>]+>", "", sections["W"])
    assert "relative error against the true critical initial position" in re.sub(
        r"<[^>]+>", "", sections["critical_initial_position_passivity"]
    )


def test_attributes_sharing_a_line_render_one_entry_each(site):
    """``m, m_std : float`` in an Attributes section: one field per name, not a type "m," of m_std."""
    from sphinx.ext.napoleon import Config
    from sphinx.ext.napoleon.docstring import NumpyDocstring

    from fricsym.book import split_shared_attributes
    from fricsym.identification.results import DecayFit

    lines = inspect.getdoc(DecayFit).splitlines()
    split_shared_attributes(lines)
    fields = re.findall(r"^:ivar ([^:]+):", str(NumpyDocstring(lines, Config(napoleon_use_ivar=True))), re.M)
    assert {"m", "m_std", "b", "b_std"} <= set(fields) and not [f for f in fields if "," in f], fields
    api = re.sub(r"<[^>]+>", "", (site / "api.html").read_text(encoding="utf-8"))
    assert "m_std (m,)" not in api and "b_std (b,)" not in api
    assert re.search(r"b_std \(float\)", api), "DecayFit.b_std is not its own entry"


def test_checks_are_matched_by_name_or_thesis_equation():
    checks = [
        {"notebook": "n", "name": "neimark_sacker_gain = closed form", "reference": "derived here", "passed": True},
        {"notebook": "n", "name": "something", "reference": "Eqs. (2.33)-(2.35)", "passed": True},
        {"notebook": "n", "name": "W_damped holds", "reference": "Eq. (5.1)", "passed": True},
    ]
    assert [c["name"] for c in _checks_of("W", "Thesis Eq. (2.35)", checks)] == ["something"]
    assert [c["name"] for c in _checks_of("neimark_sacker_gain", "derived here for §5.1", checks)] == [
        checks[0]["name"]
    ]
    assert _checks_of("W", "derived here for §2.3", checks) == []


def test_checks_come_from_the_main_jobs_summary_when_given(tmp_path):
    run = tmp_path / "reproduce"
    (run / "notebooks").mkdir(parents=True)
    (run / "summary.json").write_text(
        json.dumps(
            [
                {
                    "notebook": "02_3_piecewise_map",
                    "error": None,
                    "figures": [],
                    "checks": [{"name": "a", "reference": "Eq. (2.35)", "passed": True, "detail": "err 1e-16"}],
                }
            ]
        )
    )
    assert notebook_checks(run / "notebooks") == [
        {
            "notebook": "02_3_piecewise_map",
            "name": "a",
            "reference": "Eq. (2.35)",
            "passed": True,
            "detail": "err 1e-16",
        }
    ]


def test_missing_notebooks_are_a_clear_error(tmp_path):
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "fricsym",
            "book",
            "--notebooks",
            str(tmp_path / "nope"),
            "--out",
            str(tmp_path / "site"),
        ],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert res.returncode == 2 and "--notebooks" in res.stderr and "Traceback" not in res.stderr
    assert not (tmp_path / "site").exists()


def test_formula_reference_follows_the_thesis_order():
    from fricsym.book import formula_reference, thesis_place

    page = formula_reference([])
    chapters = [line[3:] for line in page.splitlines() if line.startswith("## ")]
    assert chapters[0].startswith("Chapter 2") and chapters[-1] == "Beyond the thesis"
    assert [int(c.split()[1]) for c in chapters[:-1]] == sorted(int(c.split()[1]) for c in chapters[:-1])
    order = [line[6:-1] for line in page.splitlines() if line.startswith("#### `")]
    # the thesis' own order: the motor (§2.1), the sliding oscillator (2.24)-(2.26), the map (2.35), Ch. 3 ...
    assert (
        order.index("electrical_time_constant")
        < order.index("sliding_oscillator_position")
        < order.index("sliding_oscillator_envelope")
        < order.index("W")
        < order.index("critical_initial_position")
        < order.index("W_damped")
        < order.index("n_step_map")
    )
    assert thesis_place("Thesis Eq. (2.35)", "fricsym.derive.ch2_piecewise_map") == (2, (2, 3), 35)
    assert thesis_place("derived here for §3.2.1", "fricsym.derive.ch3_sampled_oscillator") == (3, (3, 2, 1), 0)
    assert thesis_place("derived here (beyond the thesis: latency)", "fricsym.derive.ch6_latency")[0] == 99


_SEARCH = """
const done = arguments[arguments.length - 1];
const started = Date.now();
(function poll() {
  const links = Array.from(document.querySelectorAll('#search-results a')).map(a => a.href);
  const status = (document.querySelector('#search-results p, .search-summary') || {}).textContent || '';
  if (links.length || Date.now() - started > 30000 || /did not match|no results/i.test(status)) done({links, status});
  else setTimeout(poll, 200);
})();
"""

# what a reader sees as text: not code, not typeset math, not the notebooks' code cells
_TEXT = """
const skip = 'pre, code, script, style, mjx-container, .cell_input, .highlight, .MathJax';
const walker = document.createTreeWalker(document.querySelector('main') || document.body, NodeFilter.SHOW_TEXT);
const texts = [];
for (let node = walker.nextNode(); node; node = walker.nextNode()) {
  if (!node.parentElement.closest(skip)) texts.push(node.textContent);
}
const outputs = Array.from(document.querySelectorAll('.cell_output pre, .output pre')).map(e => e.textContent);
return {text: texts.join(' '), outputs: outputs};
"""


def test_side_navigation_lists_every_chapter_and_reference(site, browser):
    browser.get((site / "notebooks" / "03_sampled_sliding_oscillator.html").as_uri())
    nav = browser.execute_script(
        "const n = document.querySelector('nav.bd-docs-nav, #bd-docs-nav');"
        "return n && {links: Array.from(n.querySelectorAll('a')).map(a => a.href),"
        " captions: Array.from(n.querySelectorAll('.caption, p.caption')).map(c => c.textContent.trim())};"
    )
    assert nav, "no side navigation"
    targets = {unquote(urlparse(u).path).split("/site/", 1)[-1] for u in nav["links"]}
    expected = {f"notebooks/{p.stem}.html" for p in (ROOT / "notebooks").glob("*.ipynb")}
    assert expected | {"docs/model.html", "formulas.html", "api.html"} <= targets
    assert {"The model", "Chapters", "Reference"} <= set(nav["captions"])
    assert browser.execute_script(
        "return !!document.querySelector('form[action*=search] input, .search-button, input[name=q]')"
    )


def test_search_finds_a_formulas_page(site, browser):
    browser.get((site / "search.html").as_uri() + "?q=neimark_sacker_gain")
    found = browser.execute_async_script(_SEARCH)
    pages = {unquote(urlparse(u).path).rsplit("/", 1)[-1] for u in found["links"]}
    assert "formulas.html" in pages, found


def test_no_unrendered_dollar_and_no_raw_pipe_tables(site, browser):
    pipe_row = re.compile(r"\|\s*:?-{3,}:?\s*\|")
    problems = []
    for page in _pages(site):
        rel = page.relative_to(site).as_posix()
        if rel in {"genindex.html", "search.html", "py-modindex.html"}:
            continue
        browser.get(page.as_uri())
        browser.execute_async_script(_INSPECT)  # after MathJax typeset the page
        seen = browser.execute_script(_TEXT)
        if "$" in seen["text"]:
            at = seen["text"].index("$")
            problems.append(f"{rel}: unrendered $ in ...{seen['text'][max(0, at - 60) : at + 40]!r}")
        for text in [seen["text"], *seen["outputs"]]:
            if pipe_row.search(text):
                problems.append(f"{rel}: a Markdown table shown as text: {pipe_row.search(text)[0]!r}")
                break
    assert not problems, "\n".join(problems)


def test_every_formula_reference_equation_has_a_right_hand_side(site):
    page = (site / "formulas.html").read_text(encoding="utf-8")
    heading = re.compile(r'<code[^>]*><span class="pre">([^<]+)</span></code>')
    missing = []
    for part in page.split("<h4>")[1:]:
        m = heading.match(part)
        body = part.split("</section>", 1)[0]
        for tex in re.findall(r'<div class="math[^"]*"[^>]*>(.*?)</div>', body, re.S):
            if "=" not in tex.replace("&lt;", "<").replace("&gt;", ">"):
                missing.append(m[1] if m else "?")
    assert not missing, f"equations without a right-hand side: {missing}"
