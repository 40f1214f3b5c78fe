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


#: The fenced blocks a reader pastes into a shell.
SHELL_BLOCKS = ("bash", "sh", "shell", "console")


def _shell_lines(text: str) -> list[tuple[int, str]]:
    """(line number, line) of every line inside a shell block of a Markdown page."""
    lines, fence = [], None
    for n, line in enumerate(text.splitlines(), 1):
        stripped = line.strip()
        if stripped.startswith("```"):
            fence = None if fence is not None else stripped[3:].strip()
            continue
        if fence in SHELL_BLOCKS:
            lines.append((n, line))
    return lines


def test_shell_lines_are_found_in_shell_blocks_only() -> None:
    page = "```bash\nrpfc a \\\\\n  --b\n```\n\n```text\nx \\\\\n```\n"
    assert _shell_lines(page) == [(2, "rpfc a \\\\"), (3, "  --b")]


def test_every_continued_shell_line_ends_in_one_backslash() -> None:
    """A command split over lines ends each line but its last in exactly one backslash
    (``\\\\`` at the end passes a backslash and ends the command: pasted, it breaks)."""
    pages = [*(ROOT / "docs").rglob("*.md"), ROOT / "README.md"]
    bad = [
        f"{page.relative_to(ROOT)}:{n}"
        for page in pages
        for n, line in _shell_lines(page.read_text())
        if line.rstrip().endswith("\\\\")
    ]
    assert bad == []
