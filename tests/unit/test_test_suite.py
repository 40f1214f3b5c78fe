"""The quick run skips tests/integration/ at collection (tests/conftest.py): that is only
sound while every module there is marked integration as a whole."""

from __future__ import annotations

import ast
from pathlib import Path

INTEGRATION = Path(__file__).resolve().parents[1] / "integration"


def _module_marks(path: Path) -> set[str]:
    """The ``pytest.mark.NAME`` names of a module's ``pytestmark`` assignment."""
    for node in ast.parse(path.read_text(encoding="utf-8")).body:
        if isinstance(node, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == "pytestmark" for t in node.targets
        ):
            return {
                n.attr
                for n in ast.walk(node.value)
                if isinstance(n, ast.Attribute)
                and isinstance(n.value, ast.Attribute)
                and n.value.attr == "mark"
            }
    return set()


def test_every_integration_module_is_marked_integration_as_a_whole():
    modules = sorted(INTEGRATION.glob("test_*.py"))
    assert len(modules) > 10
    unmarked = [p.name for p in modules if "integration" not in _module_marks(p)]
    assert unmarked == [], f"{unmarked}: add pytestmark = pytest.mark.integration"


def test_the_mark_reader_sees_a_missing_mark(tmp_path):
    (tmp_path / "test_a.py").write_text("import pytest\npytestmark = [pytest.mark.slow]\n")
    (tmp_path / "test_b.py").write_text("import pytest\npytestmark = pytest.mark.integration\n")
    assert _module_marks(tmp_path / "test_a.py") == {"slow"}
    assert _module_marks(tmp_path / "test_b.py") == {"integration"}
    (tmp_path / "test_c.py").write_text("def test_x():\n    pass\n")
    assert _module_marks(tmp_path / "test_c.py") == set()
