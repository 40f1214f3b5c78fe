"""numpydoc sections on every public function of the public API, checked by numpydoc.

The public API is ``rpfc.__all__`` and the ``__all__`` of its subpackages: each function,
class and public method there is validated by :func:`numpydoc.validate.validate` for the
checks in :data:`CHECKS` (a docstring, a summary, every parameter documented and no
unknown one, a Returns section for what returns a value). A class may document its
constructor's parameters as Attributes (the declarations' dataclasses do). Objects that
still miss a section are listed in :data:`NOT_YET` with the codes they miss; the list may
only shrink: a new public function without its sections fails, and so does an entry that
has been fixed (remove it).
"""

from __future__ import annotations

import enum
import importlib
import inspect
from typing import Any

import pytest
from numpydoc import docscrape
from numpydoc import validate as numpydoc_validate

#: The subpackages whose ``__all__`` is public (with ``rpfc`` itself).
PACKAGES = (
    "rpfc",
    "rpfc.analysis",
    "rpfc.baselines",
    "rpfc.campaign",
    "rpfc.codegen",
    "rpfc.control",
    "rpfc.quadrotor",
    "rpfc.report",
    "rpfc.schema",
    "rpfc.sim",
    "rpfc.tuning",
)
#: numpydoc's checks: no docstring, no summary, a parameter not documented, an unknown
#: parameter documented, no Returns section.
CHECKS = ("GL08", "SS01", "PR01", "PR02", "RT01")

#: Public objects that still miss sections (owned by other parts of the package): the
#: codes they miss. Fix one and remove it here.
NOT_YET: dict[str, set[str]] = {}


def public_objects() -> dict[str, Any]:
    """Full dotted name -> object of every public function, class and public method."""
    out: dict[str, Any] = {}
    for package in PACKAGES:
        module = importlib.import_module(package)
        for name in getattr(module, "__all__", ()):
            obj = getattr(module, name)
            if not (inspect.isfunction(obj) or inspect.isclass(obj)):
                continue
            full = f"{obj.__module__}.{obj.__qualname__}"
            out[full] = obj
            if inspect.isclass(obj) and not issubclass(obj, (enum.Enum, BaseException)):
                for attr, value in vars(obj).items():
                    if attr.startswith("_"):
                        continue
                    if inspect.isfunction(value) or isinstance(value, (classmethod, staticmethod)):
                        out[f"{full}.{attr}"] = value
    return out


def _documented_attributes(cls: type) -> set[str]:
    doc = docscrape.NumpyDocString(inspect.getdoc(cls) or "")
    return {n.strip() for p in doc["Attributes"] for n in p.name.split(",")}


def missing(full: str, obj: Any) -> set[str]:
    """The codes of :data:`CHECKS` that ``full`` fails."""
    if inspect.isclass(obj) and getattr(obj, "_is_protocol", False):
        return set()  # a protocol is documented by its methods (its __init__ is generic)
    enum_class = inspect.isclass(obj) and issubclass(obj, enum.Enum)
    found = numpydoc_validate.validate(full)["errors"]
    codes = set()
    for code, message in found:
        if code not in CHECKS:
            continue
        if code == "PR01" and enum_class:
            continue  # an enum is made from its value, not from documented parameters
        if code == "PR01" and inspect.isclass(obj):
            names = message.split("{", 1)[1].rsplit("}", 1)[0].replace("'", "").split(", ")
            public = {n.strip("* ") for n in names if not n.strip().startswith("_")}
            if public <= _documented_attributes(obj):
                continue  # documented as Attributes
        codes.add(code)
    return codes


OBJECTS = public_objects()


def test_the_public_api_is_found() -> None:
    assert "rpfc.sim.runner.simulate" in OBJECTS
    assert "rpfc.control.pfc.design_pfc" in OBJECTS
    assert len(OBJECTS) > 150


@pytest.mark.parametrize("full", sorted(OBJECTS))
def test_numpydoc_sections(full: str) -> None:
    codes = missing(full, OBJECTS[full])
    expected = NOT_YET.get(full, set())
    assert codes == expected, f"{full}: numpydoc {sorted(codes)}" + (
        f" (listed as missing {sorted(expected)}: update NOT_YET)" if expected else ""
    )


def test_not_yet_names_public_objects() -> None:
    assert set(NOT_YET) <= set(OBJECTS)
