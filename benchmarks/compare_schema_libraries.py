"""The measurement behind the choice of pydantic over msgspec (see :mod:`rpfc.schema`).

The same small declaration (a table with a positive number, an enum, a 3-vector and an
integer, inside a top-level table) in both libraries: the messages for bad inputs, whether
a Python constructor validates, and the microseconds to convert a small nested dict.

    python benchmarks/compare_schema_libraries.py      # needs: pip install msgspec
"""

from __future__ import annotations

import dataclasses
import math
import timeit
from typing import Annotated, Literal

import msgspec
import pydantic
from pydantic import Field, Strict

BAD = [
    {"sim": {"dt": True}},
    {"sim": {"dt": "1"}},
    {"sim": {"amp": [1, 2]}},
    {"sim": {"integrator": "x"}},
    {"sim": {"step": 1}},
    {"sim": {"n": 1.0}},
    {"sim": {"duration": -1}},
]
GOOD = {"sim": {"dt": 1, "amp": [1, 2, 3]}}
Num = Annotated[float, Strict()]


@pydantic.dataclasses.dataclass(frozen=True, config=pydantic.ConfigDict(extra="forbid"))
class PSim:
    duration: Annotated[Num, Field(gt=0)] = 100.0
    dt: Num = 0.01
    integrator: Literal["rk4", "euler"] = "rk4"
    amp: Annotated[tuple[Num, ...], Field(min_length=3, max_length=3)] = (1.0, 2.0, 3.0)
    n: Annotated[int, Strict()] = 3


@pydantic.dataclasses.dataclass(frozen=True, config=pydantic.ConfigDict(extra="forbid"))
class PTop:
    sim: PSim = dataclasses.field(default_factory=PSim)


class MSim(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    duration: Annotated[float, msgspec.Meta(gt=0)] = 100.0
    dt: float = 0.01
    integrator: Literal["rk4", "euler"] = "rk4"
    amp: Annotated[tuple[float, ...], msgspec.Meta(min_length=3, max_length=3)] = (1.0, 2.0, 3.0)
    n: int = 3


class MTop(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    sim: MSim = msgspec.field(default_factory=MSim)


def main() -> None:
    adapter = pydantic.TypeAdapter(PTop)
    for bad in BAD:
        try:
            adapter.validate_python(bad)
            p = "accepted"
        except pydantic.ValidationError as exc:
            e = exc.errors(include_url=False)[0]
            p = f"{e['loc']} {e['type']}: {e['msg']} (input {e['input']!r})"
        try:
            msgspec.convert(bad, MTop)
            m = "accepted"
        except msgspec.ValidationError as exc:
            m = str(exc)
        print(f"{bad!s:32s}\n  pydantic: {p}\n  msgspec:  {m}")
    try:
        PSim(dt=True)  # type: ignore[arg-type]
        print("pydantic constructor: accepts dt=True")
    except pydantic.ValidationError:
        print("pydantic constructor: refuses dt=True")
    print("msgspec constructor:", "accepts dt=True" if MSim(dt=True) else "")
    n = 20000
    tp = timeit.timeit(lambda: adapter.validate_python(GOOD), number=n) / n * 1e6
    tm = timeit.timeit(lambda: msgspec.convert(GOOD, MTop), number=n) / n * 1e6
    print(f"convert a small nested dict: pydantic {tp:.2f} us, msgspec {tm:.2f} us")
    assert math.isfinite(tp + tm)


if __name__ == "__main__":
    main()
