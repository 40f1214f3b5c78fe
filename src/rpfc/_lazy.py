"""Public names of a package imported from their modules on first use.

Each package's ``__init__`` keeps a table ``name -> module`` (and the same names under
``TYPE_CHECKING`` for type checkers and the docs); this gives it the module-level
``__getattr__`` and ``__dir__`` (PEP 562) that import a name when it is first used, so that
importing the package (``rpfc --version``, the declarations) loads no engine.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping, Sequence

__all__ = ["lazy_names"]


def lazy_names(
    package: str, table: Mapping[str, str], public: Sequence[str]
) -> tuple[Callable[[str], object], Callable[[], list[str]]]:
    """The ``__getattr__`` and ``__dir__`` of ``package``.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    table : mapping of str to str
        Public name -> the absolute name of the module that defines it.
    public : sequence of str
        The package's ``__all__``.

    Returns
    -------
    tuple of callable
        ``(__getattr__, __dir__)``: the first imports ``table[name]``, caches the value in
        the package's namespace and returns it (``AttributeError`` for any other name).

    Examples
    --------
    >>> get, names = lazy_names("rpfc", {"sqrt": "math"}, ["sqrt"])
    >>> get("sqrt")(4.0)
    2.0
    """

    def __getattr__(name: str) -> object:  # noqa: N807 (the PEP 562 names)
        module = table.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module), name)
        vars(sys.modules[package])[name] = value
        return value

    def __dir__() -> list[str]:  # noqa: N807
        return sorted({*vars(sys.modules[package]), *public})

    return __getattr__, __dir__
