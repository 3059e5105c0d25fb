"""The documentation site, opened page by page in a real browser (Debian's Chromium, driven by Playwright).

The site is built with ``mkdocs build`` into a temporary folder and served on 127.0.0.1 by a server the test
starts and stops. Every page must load with no console error, no broken image, every formula typeset by
MathJax, no internal link to a missing page or anchor, and no raw reStructuredText left in its text.

The machine has no internet, so the one page asset that lives on a CDN (MathJax, from unpkg.com) is served to
the browser from the npm package ``mathjax@3`` instead: ``HEXA_GYM_MATHJAX_DIR`` names its unpacked folder,
or the test fetches it with ``npm pack``. Any other request off 127.0.0.1 fails the page.

``HEXA_GYM_SITE_DIR`` names a site already built (CI builds it once, with ``--strict``), instead of a fresh build.
Screenshots of the home page and of one API page are written to ``HEXA_GYM_SCREENSHOTS`` (default: a temporary
folder; CI sets it and prints it). Skips with the reason when Chromium, Playwright, mkdocs or npm is missing.
"""

from __future__ import annotations

import functools
import os
import re
import shutil
import subprocess
import sys
import tarfile
import threading
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from urllib.parse import urldefrag, urlparse

import pytest

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
MATHJAX_CDN = "https://unpkg.com/mathjax@3/"
CHROMIUM_FLAGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
# text a reader should never see: reST table borders, double backticks, Sphinx roles, empty bold markers, and a
# paragraph ending in the '::' that introduces a reST literal block
RAW_MARKERS = {
    "a reST table border": re.compile(r"^\s*={2,}(\s+={2,})+\s*$", re.M),
    "reST double backticks": re.compile(r"``"),
    "a Sphinx role": re.compile(r":(?:class|func|meth|mod|attr|data|exc):`"),
    "literal bold markers": re.compile(r"\*\*\*\*"),
    "a reST literal-block marker": re.compile(r"[\w)`'\"]::[ \t]*$", re.M),
}

pytestmark = pytest.mark.slow


def _need(condition: bool, why: str) -> None:
    if not condition:
        pytest.skip(why)


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    given = os.environ.get("HEXA_GYM_SITE_DIR")  # CI's strict build, so the site is built once
    if given:
        assert (Path(given) / "index.html").is_file(), f"HEXA_GYM_SITE_DIR={given} holds no built site"
        return Path(given)
    _need(shutil.which("mkdocs") is not None or _module("mkdocs"), "mkdocs is not installed (pip install -e '.[docs]')")
    out = tmp_path_factory.mktemp("site")
    env = dict(os.environ, NO_MKDOCS_2_WARNING="1", DISABLE_MKDOCS_2_WARNING="true")
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--site-dir", str(out)], cwd=ROOT, env=env, capture_output=True
    )
    assert done.returncode == 0, done.stderr.decode()[-2000:]
    return out


def _module(name: str) -> bool:
    try:
        __import__(name)
    except ImportError:
        return False
    return True


@pytest.fixture(scope="module")
def mathjax_dir(tmp_path_factory) -> Path:
    given = os.environ.get("HEXA_GYM_MATHJAX_DIR")
    if given:
        assert (Path(given) / "es5" / "tex-mml-chtml.js").is_file(), f"HEXA_GYM_MATHJAX_DIR={given} holds no es5/"
        return Path(given)
    _need(shutil.which("npm") is not None, "npm is not installed: set HEXA_GYM_MATHJAX_DIR to an unpacked mathjax@3")
    work = tmp_path_factory.mktemp("mathjax")
    packed = subprocess.run(["npm", "pack", "mathjax@3", "--silent"], cwd=work, capture_output=True, text=True)
    _need(packed.returncode == 0, f"npm pack mathjax@3 failed: {packed.stderr.strip()[-300:]}")
    with tarfile.open(work / packed.stdout.strip().splitlines()[-1]) as tar:
        tar.extractall(work, filter="data")
    return work / "package"


@pytest.fixture(scope="module")
def server(site):
    handler = functools.partial(_QuietHandler, directory=str(site))
    httpd = ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}/"
    httpd.shutdown()
    httpd.server_close()
    thread.join(5)


class _QuietHandler(SimpleHTTPRequestHandler):
    def log_message(self, *args) -> None:  # no request log in the test output
        pass


@pytest.fixture(scope="module")
def browser():
    _need(CHROMIUM is not None, "no Chromium on this machine (CI installs Debian's chromium package)")
    _need(_module("playwright"), "playwright is not installed (pip install -e '.[dev]')")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        chromium = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_FLAGS)
        yield chromium
        chromium.close()


def _pages(site: Path) -> list[str]:
    """Every page of the site, as its path relative to the root ('' for the home page)."""
    pages = []
    for html in sorted(site.rglob("index.html")):
        rel = html.parent.relative_to(site).as_posix()
        pages.append("" if rel == "." else rel + "/")
    return pages


def _target(site: Path, path: str) -> Path | None:
    """The file the server gives for the URL path, or None."""
    local = site / path.lstrip("/")
    if local.is_dir():
        local = local / "index.html"
    return local if local.is_file() else None


def test_every_page_renders_in_a_real_browser(site, server, browser, mathjax_dir):
    shots = Path(os.environ.get("HEXA_GYM_SCREENSHOTS") or site.parent / "screenshots")
    shots.mkdir(parents=True, exist_ok=True)
    pages = _pages(site)
    api_page = next(p for p in pages if p.startswith("reference/") and "observation" in p)
    assert len(pages) > 20, f"the site has only {len(pages)} pages"

    context = browser.new_context(viewport={"width": 1280, "height": 900})
    offsite: list[str] = []

    def route(r):
        url = r.request.url
        if url.startswith(server):
            return r.continue_()
        if url.startswith(MATHJAX_CDN):
            local = mathjax_dir / url[len(MATHJAX_CDN) :].split("?")[0]
            return r.fulfill(path=str(local)) if local.is_file() else r.fulfill(status=404)
        offsite.append(url)
        return r.abort()

    context.route("**/*", route)
    problems: list[str] = []
    anchors: dict[str, set[str]] = {}
    links: list[tuple[str, str]] = []
    for rel in pages:
        page = context.new_page()
        errors: list[str] = []
        page.on("console", lambda m, errors=errors: errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e, errors=errors: errors.append(str(e)))
        page.goto(server + rel, wait_until="load")
        page.wait_for_function("() => !window.MathJax || (MathJax.startup && MathJax.startup.promise)")
        page.evaluate("() => window.MathJax ? MathJax.startup.promise.then(() => MathJax.typesetPromise()) : null")
        where = rel or "home"
        problems += [f"{where}: console error: {e}" for e in errors]
        broken = page.evaluate(
            "() => [...document.images].filter(i => !i.complete || i.naturalWidth === 0).map(i => i.src)"
        )
        problems += [f"{where}: broken image {src}" for src in broken]
        untyped = page.evaluate(
            "() => [...document.querySelectorAll('.arithmatex')]"
            ".filter(e => !e.querySelector('mjx-container')).map(e => e.textContent.slice(0, 60))"
        )
        problems += [f"{where}: formula not typeset: {t!r}" for t in untyped]
        text = page.evaluate(
            "() => { const c = document.querySelector('article') || document.body;"
            " const k = c.cloneNode(true); k.querySelectorAll('pre, code').forEach(e => e.remove());"
            " return k.innerText; }"
        )
        for what, pattern in RAW_MARKERS.items():
            hit = pattern.search(text)
            if hit:
                context_text = text[max(0, hit.start() - 40) : hit.end() + 40].replace("\n", " ")
                problems.append(f"{where}: {what} in the text: ...{context_text}...")
        anchors[rel] = set(page.evaluate("() => [...document.querySelectorAll('[id]')].map(e => e.id)"))
        links += [(where, h) for h in page.evaluate("() => [...document.querySelectorAll('a[href]')].map(a => a.href)")]
        if rel == "":
            page.screenshot(path=str(shots / "home.png"), full_page=False)
        if rel == api_page:
            page.screenshot(path=str(shots / "api_observation.png"), full_page=False)
        page.close()
    context.close()

    for where, href in links:
        if not href.startswith(server):
            continue
        url, fragment = urldefrag(href)
        path = urlparse(url).path
        target = _target(site, path)
        if target is None:
            problems.append(f"{where}: link to a missing page {path}")
        elif fragment and target.name == "index.html":
            rel = target.parent.relative_to(site).as_posix()
            rel = "" if rel == "." else rel + "/"
            if rel in anchors and fragment not in anchors[rel]:
                problems.append(f"{where}: link to a missing anchor {path}#{fragment}")
    problems += [f"a request off 127.0.0.1: {u}" for u in sorted(set(offsite))]
    print(f"checked {len(pages)} pages and {len(links)} links; screenshots in {shots}")
    assert problems == [], f"{len(problems)} problems:\n" + "\n".join(problems[:60])
    assert (shots / "home.png").stat().st_size > 10_000
    assert (shots / "api_observation.png").stat().st_size > 10_000
