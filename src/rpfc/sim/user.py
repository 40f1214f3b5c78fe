"""A user's command or disturbance object in a scenario (the Python API).

``Scenario(command=obj)`` holds any object with the :class:`~rpfc.sim.commands.Command`
interface as a :class:`UserCommand` (and a :class:`~rpfc.sim.disturbances.Disturbance` as a
:class:`UserDisturbance`); files name a built-in ``kind`` instead. The loops' counterpart is
:class:`~rpfc.sim.loops.UserLoop`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

from pydantic import ValidatorFunctionWrapHandler, WrapValidator
from pydantic_core import PydanticCustomError

from rpfc.errors import ScenarioError
from rpfc.sim.commands import Command
from rpfc.sim.disturbances import Disturbance

__all__ = ["UserCommand", "UserDisturbance", "table_or_object"]


@dataclass(frozen=True)
class UserCommand:
    """A user's command object in a scenario (the Python API; files name a ``kind``).

    Any object with the :class:`~rpfc.sim.commands.Command` interface given as
    ``Scenario(command=...)`` is held here. Every engine evaluates it once for all
    samples before the flight; a campaign refuses it (its kernels generate the built-in
    kinds from their keys).

    Attributes
    ----------
    component : Command
        The object: times (s, shape (K,)) -> positions (m, NED, shape (K, 3)).
    """

    component: Command
    kind: ClassVar[str] = "custom"
    keys: ClassVar[tuple[str, ...]] = ()

    def build(self) -> Command:
        """The user's object."""
        return self.component


@dataclass(frozen=True)
class UserDisturbance:
    """A user's disturbance object in a scenario (the Python API; files name a ``kind``).

    Attributes
    ----------
    component : Disturbance
        The object: times (s) -> (force N, moment N m), each (K, 3); the force in the
        body frame unless the object has ``frame = "inertial"``.
    """

    component: Disturbance
    kind: ClassVar[str] = "custom"
    keys: ClassVar[tuple[str, ...]] = ()

    def build(self) -> Disturbance:
        """The user's object."""
        return self.component

    def scaled(self, force: float = 1.0, moment: float = 1.0) -> UserDisturbance:
        """Refused: a user's object has no amplitudes to scale."""
        raise ScenarioError("disturbance: a user's disturbance object has no amplitude to scale")


def table_or_object(
    spec: type[Any],
    holder: type[Any],
    components: dict[str, Any],
    where: str,
    prepare: Callable[[dict[str, Any], ValidatorFunctionWrapHandler], Any] | None = None,
) -> WrapValidator:
    """The validator of a scenario section that takes, besides its table (``spec``), a
    user's object with the component interface (held in ``holder``); a built-in component
    (one of ``components``) becomes its table when it round-trips. ``prepare`` (if given)
    validates a table in place of ``handler`` (e.g. its kind filled in first)."""

    def validate(value: Any, handler: ValidatorFunctionWrapHandler) -> Any:
        if isinstance(value, (spec, holder)):
            return value
        if type(value) in components.values():
            table = spec(kind=value.kind, **{k: getattr(value, k) for k in value.keys})
            return table if table.build() == value else holder(value)
        if callable(value) and not isinstance(value, type):
            return holder(value)
        if not isinstance(value, dict):
            raise PydanticCustomError(
                "not_a_table",
                "[@] must be a table or an object with the {where} interface "
                "(a method __call__(t)), got {got}",
                {"where": where, "got": type(value).__name__},
            )
        return prepare(value, handler) if prepare is not None else handler(value)

    return WrapValidator(validate)
