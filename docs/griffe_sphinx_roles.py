"""Griffe extension for the documentation build: Sphinx cross-reference roles in docstrings.

The docstrings are numpydoc and use Sphinx roles (``:func:`pfc_step```,
``:class:`~rpfc.UnstableDesignWarning```). mkdocstrings renders Markdown, where a role would
show as literal text. This extension rewrites each role into an optional autorefs link to the
rpfc object it names (resolved absolutely, then relative to the documented object's class,
module and parent packages), or into plain inline code when the target is outside rpfc.
It also puts index expressions of constants (``PAPER_ISE[controller][condition]``) in code.
"""

from __future__ import annotations

import re
from typing import Any

import griffe

#: An index expression of a constant, e.g. PAPER_ISE[controller][condition], which Markdown
#: would otherwise read as a reference link.
INDEXED_CONSTANT = re.compile(r"(?<![`\w])([A-Z][A-Z0-9_]*(?:\[\w+\])+)")
ROLE = re.compile(
    r":(?:py:)?(?:func|class|mod|attr|meth|data|exc|obj|const):`(~?)([\w.]+)(?:\(\))?`"
)


def _resolve(collection: Any, path: str) -> str | None:
    try:
        obj = collection[path]
    except (KeyError, ValueError, griffe.AliasResolutionError, griffe.CyclicAliasError):
        return None
    try:
        return obj.target_path if obj.is_alias else obj.path
    except (griffe.AliasResolutionError, griffe.CyclicAliasError):
        return None


def _candidates(obj: griffe.Object | griffe.Alias, target: str) -> list[str]:
    out = [target]
    scope: Any = obj if obj.is_class or obj.is_module else obj.parent
    while scope is not None:
        out.append(f"{scope.path}.{target}")
        scope = scope.parent
    return out


class SphinxRoles(griffe.Extension):
    """Rewrite Sphinx roles in every docstring of the loaded package."""

    def on_package(self, *, pkg: griffe.Module, loader: griffe.GriffeLoader, **_: Any) -> None:
        self._walk(pkg, loader.modules_collection)

    def _walk(self, obj: griffe.Object, collection: Any) -> None:
        if obj.docstring is not None:
            text = ROLE.sub(lambda m: self._link(obj, collection, m), obj.docstring.value)
            obj.docstring.value = INDEXED_CONSTANT.sub(r"`\1`", text)
        for member in obj.members.values():
            if not member.is_alias:
                self._walk(member, collection)  # type: ignore[arg-type]

    @staticmethod
    def _link(obj: griffe.Object, collection: Any, match: re.Match[str]) -> str:
        short, target = match.group(1), match.group(2)
        title = target.rsplit(".", 1)[-1] if short else target
        for path in _candidates(obj, target):
            found = _resolve(collection, path)
            if found is not None:
                return f'<autoref identifier="{found}" optional><code>{title}</code></autoref>'
        return f"`{title}`"
