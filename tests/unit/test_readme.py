"""The README's ten-line example runs as printed, and its files exist."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_readme_python_example_runs(capsys):
    text = (ROOT / "README.md").read_text()
    block = re.search(r"```python\n(.*?)```", text, re.S)
    assert block is not None
    code = block.group(1)
    assert len([ln for ln in code.splitlines() if ln.strip() and not ln.startswith("#")]) <= 12
    exec(compile(code, "README.md", "exec"), {})
    out = capsys.readouterr().out
    # the verdict line of closed_loop (a substring test would also accept "UNSTABLE")
    assert re.search(
        r"^RPFC closed loop: STABLE \(spectral radius 0\.\d+, dt = 0\.01 s\)$", out, re.M
    ), out
    assert "'x':" in out
    assert out.rstrip().endswith(" ok"), out  # the flight's status


def test_readme_mentions_shipped_files():
    text = (ROOT / "README.md").read_text()
    for rel in re.findall(r"(?:scenarios|campaigns|examples)/[\w.-]+\.toml", text):
        if "*" in rel:
            continue
        assert (ROOT / rel).exists(), rel
