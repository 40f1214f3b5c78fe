"""One declared schema per file kind: scenario, design, campaign.

The declarations are pydantic v2 dataclasses (:mod:`rpfc.sim.specs`,
:mod:`rpfc.sim.loops`, :mod:`rpfc.sim.conditions`, :mod:`rpfc.sim.wind`,
:mod:`rpfc.quadrotor.params`, :mod:`rpfc.schema.design`, :mod:`rpfc.schema.campaign`).
From them come the validation of files and of Python construction (unknown key, wrong
type, bool or string where a number is meant, wrong shape, out of range: a
:class:`~rpfc.ScenarioError` or :class:`~rpfc.DesignError` naming the dotted key), the
defaults, the JSON Schema of each kind (:func:`json_schema`, ``rpfc schema KIND``) and the
key reference ``docs/files.md`` (:func:`markdown_reference`).

Why pydantic and not msgspec (measured on the same small declaration, 2 cores shared):

* messages: pydantic reports each error as data (location tuple, type, allowed values,
  the offending input), so the message names the dotted key, the allowed values and the
  value given, e.g. ``simulation.integrator must be one of 'rk4', 'euler', got 'x'``;
  msgspec gives one string, ``Invalid enum value 'x' - at `$.sim.integrator```, without the
  allowed values, and only the first error;
* the Python API: a pydantic dataclass validates in its constructor (``dt=True`` is
  refused) and stays a real dataclass (``dataclasses.replace``, ``asdict``, hashable,
  frozen); a ``msgspec.Struct`` does not validate when constructed in Python
  (``Sim(dt=True)`` is accepted), so the API would need a second, hand-written path;
* speed: msgspec converts a small nested dict 3-4 times faster (0.3-0.9 us against
  1.2-3.0 us for pydantic, ``benchmarks/compare_schema_libraries.py``, depending on the
  load of the machine); both are far below the cost of a flight. On the
  campaign path (``benchmarks/bench_schema.py``, 10,000 runs) applying a run's parameters
  costs 22 us (disturbance sweep) and 10 us (vehicle Monte Carlo) per run with the
  pydantic declaration, against 437-622 us and 288 us for the hand-written paths it
  replaced.
"""

from __future__ import annotations

import json
from typing import Any

__all__ = ["KINDS", "json_schema", "json_schema_text", "markdown_reference"]

#: The file kinds that have a schema (the one list: the CLI's help and checks, the
#: reference's title). The declarations are imported when a schema is asked for, so
#: that reading this list (``rpfc --help``) costs no pydantic import.
KINDS: tuple[str, ...] = ("scenario", "design", "campaign", "tune")


def _root(kind: str) -> Any:
    if kind == "scenario":
        from rpfc.sim.specs import Scenario

        return Scenario
    if kind == "design":
        from rpfc.schema.design import DesignFile

        return DesignFile
    if kind == "campaign":
        from rpfc.schema.campaign import CampaignFile

        return CampaignFile
    if kind == "tune":
        from rpfc.schema.tune import TuneFile

        return TuneFile
    raise ValueError(f"schema kind must be one of {', '.join(map(repr, KINDS))}, got {kind!r}")


def json_schema(kind: str) -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of one file kind, generated from its declaration.

    Parameters
    ----------
    kind : {"scenario", "design", "campaign", "tune"}
        The file kind (:data:`KINDS`).

    Returns
    -------
    dict
        The schema, JSON-ready (non-finite defaults as ``x-default`` strings).

    Examples
    --------
    >>> s = json_schema("scenario")
    >>> s["additionalProperties"], sorted(s["properties"])[:3]
    (False, ['actuators', 'command', 'condition'])
    """
    from rpfc.schema.generate import schema_of

    return schema_of(_root(kind), kind)


def json_schema_text(kind: str) -> str:
    """:func:`json_schema` as indented JSON text (what ``rpfc schema KIND`` prints).

    Parameters
    ----------
    kind : {"scenario", "design", "campaign", "tune"}
        The file kind (:data:`KINDS`).

    Returns
    -------
    str
        Indented JSON, ending with a newline.
    """
    return json.dumps(json_schema(kind), indent=2, allow_nan=False) + "\n"


def markdown_reference(kind: str | None = None) -> str:
    """The key reference of every file kind (``docs/files.md``) as Markdown text, or with
    ``kind`` of that kind only (``rpfc schema KIND --markdown``).

    Parameters
    ----------
    kind : str or None, optional
        One file kind of :data:`KINDS`; None: every kind.

    Returns
    -------
    str
        The Markdown text.

    Examples
    --------
    >>> text = markdown_reference("tune")
    >>> text.splitlines()[0], "## Scenario files" in text, "## Tune files" in text
    ('# File keys: tune files', False, True)
    """
    from rpfc.schema.reference import markdown

    if kind is not None and kind not in KINDS:
        _root(kind)  # raises, naming the kinds
    kinds = KINDS if kind is None else (kind,)
    return markdown({k: json_schema(k) for k in kinds})
