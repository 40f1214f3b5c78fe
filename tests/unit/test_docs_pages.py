"""The docs cover the package: every public module has an API entry, every page is in the nav."""

from __future__ import annotations

import pkgutil
import re
from pathlib import Path

import rpfc

ROOT = Path(__file__).resolve().parents[2]


def _public_modules() -> list[str]:
    return [
        m.name
        for m in pkgutil.walk_packages(rpfc.__path__, "rpfc.")
        if not any(part.startswith("_") for part in m.name.split("."))
    ]


def test_every_public_module_has_an_api_entry() -> None:
    text = "".join(p.read_text() for p in (ROOT / "docs" / "api").glob("*.md"))
    documented = set(re.findall(r"^::: (\S+)", text, re.MULTILINE))
    missing = [m for m in _public_modules() if m not in documented]
    assert missing == [], f"add '::: module' lines to docs/api/*.md for {missing}"


def test_every_page_is_in_the_nav() -> None:
    nav = (ROOT / "mkdocs.yml").read_text()
    pages = [p.relative_to(ROOT / "docs").as_posix() for p in (ROOT / "docs").rglob("*.md")]
    assert pages, "no docs pages found"
    assert [p for p in pages if f": {p}" not in nav] == []


def test_every_top_level_name_is_in_the_api_overview() -> None:
    text = (ROOT / "docs" / "api" / "index.md").read_text()
    missing = [n for n in rpfc.__all__ if n != "__version__" and f"`{n}`" not in text]
    assert missing == [], f"add {missing} to docs/api/index.md"
