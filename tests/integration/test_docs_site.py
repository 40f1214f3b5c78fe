"""The built documentation site browses straight from disk: headless Chromium opens the
built ``index.html`` as a ``file:`` URL and follows every internal link of every page it
reaches; each lands on a page file (``page.html``, never a folder, which a browser shows
as a file listing or not at all), and each ``#anchor`` exists on its page.

Needs mkdocs (``pip install 'rpfc[docs]'``), Chromium (Debian ``chromium``) and Playwright.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path
from urllib.parse import unquote, urldefrag, urlparse

import pytest

pytestmark = pytest.mark.integration

ROOT = Path(__file__).resolve().parents[2]


def _missing(what: str) -> None:
    if os.environ.get("CI") == "true":
        pytest.fail(f"CI=true but {what}")
    pytest.skip(what)


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    try:
        import mkdocs  # noqa: F401
    except ImportError:
        _missing("needs mkdocs: pip install 'rpfc[test]' (it brings the docs extra)")
    out = tmp_path_factory.mktemp("site")
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src"), "NO_MKDOCS_2_WARNING": "1"}
    subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(out)],
        cwd=ROOT,
        env=env,
        check=True,
        capture_output=True,
        timeout=900,
    )
    return out


def test_every_internal_link_of_the_built_site_opens_from_disk(site):
    chromium = shutil.which("chromium") or "/usr/bin/chromium"
    if not Path(chromium).exists():
        _missing("needs headless Chromium: install the Debian package `chromium`")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _missing("needs Playwright: pip install 'rpfc[test]'")
    links_js = "() => Array.from(document.querySelectorAll('a[href]'), a => a.href)"
    ids_js = "() => Array.from(document.querySelectorAll('[id]'), e => e.id)"
    seen: dict[Path, set[str]] = {}
    queue = [site / "index.html"]
    wanted: list[tuple[Path, Path, str]] = []  # (from page, to file, anchor)
    with sync_playwright() as p:
        browser = p.chromium.launch(
            executable_path=chromium, args=["--headless", "--no-sandbox", "--disable-gpu"]
        )
        page = browser.new_context(offline=True).new_page()
        page.set_default_timeout(120_000)
        while queue:
            here = queue.pop()
            if here in seen:
                continue
            page.goto(here.as_uri(), timeout=120_000)
            seen[here] = set(page.evaluate(ids_js))
            for href in page.evaluate(links_js):
                url, anchor = urldefrag(href)
                parsed = urlparse(url)
                if parsed.scheme != "file":
                    continue  # an outside link (the project's sources, ...)
                target = Path(unquote(parsed.path))
                if site not in target.parents and target != site:
                    continue
                wanted.append((here, target, anchor))
                assert target.is_file(), f"{here.relative_to(site)} links to {href}: not a file"
                if target.suffix == ".html" and target not in seen:
                    queue.append(target)
        browser.close()
    assert len(seen) >= 20  # every page of the nav was reached
    missing = [
        f"{a.relative_to(site)} -> {b.relative_to(site)}#{frag}"
        for a, b, frag in wanted
        if frag and b in seen and frag not in seen[b]
    ]
    assert missing == []
    print(f"\n{len(seen)} pages, {len(wanted)} internal links, all open from disk")
