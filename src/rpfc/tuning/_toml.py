"""A design file's dictionary as TOML a person reads (the tuned file of ``rpfc tune``)."""

from __future__ import annotations

from typing import Any

__all__ = ["compact_toml"]


def _inline(value: Any) -> str:
    """``value`` as an inline TOML value; scalars are written by tomli-w."""
    import tomli_w

    if isinstance(value, dict):
        return "{" + ", ".join(f"{_key(k)} = {_inline(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_inline(v) for v in value) + "]"
    return tomli_w.dumps({"v": value}).removeprefix("v = ").rstrip("\n")


def _key(name: str) -> str:
    import tomli_w

    return tomli_w.dumps({name: 0}).rsplit(" = ", 1)[0]


def compact_toml(data: dict[str, Any], header: str = "") -> str:
    """A design file's dictionary as TOML text a person reads: one ``[table]`` per
    section, a vector on one line, a matrix one row per line; ``header`` (lines without
    the ``#``) as comments on top. Falls back to tomli-w's layout for anything that would
    not read back equal.

    Examples
    --------
    >>> print(compact_toml({"plant": {"A": [[0.0, 1.0], [0.0, 0.0]], "dt": 0.01}}, "hi"))
    # hi
    <BLANKLINE>
    [plant]
    A = [
        [0.0, 1.0],
        [0.0, 0.0],
    ]
    dt = 0.01
    <BLANKLINE>
    """
    import tomllib

    import tomli_w

    def entry(k: str, v: Any) -> str:
        rows = isinstance(v, list) and len(v) > 1 and all(isinstance(r, list) for r in v)
        if rows:
            return f"{_key(k)} = [\n" + "".join(f"    {_inline(r)},\n" for r in v) + "]"
        return f"{_key(k)} = {_inline(v)}"

    out = [f"# {line}".rstrip() for line in header.splitlines()]
    if out:
        out.append("")
    top = {k: v for k, v in data.items() if not isinstance(v, dict)}
    out += [entry(k, v) for k, v in top.items()]
    for name, table in data.items():
        if isinstance(table, dict):
            if out and out[-1] != "":
                out.append("")
            out.append(f"[{_key(name)}]")
            out += [entry(k, v) for k, v in table.items()]
    text = "\n".join(out) + "\n"
    if tomllib.loads(text) != tomllib.loads(tomli_w.dumps(data)):  # never expected
        return (
            "\n".join(f"# {line}".rstrip() for line in header.splitlines())
            + ("\n\n" if header else "")
            + tomli_w.dumps(data)
        )
    return text
