"""The baselines' ``[controller.<loop>]`` declarations: MPC, PID, ISMC and ISMC with a
boundary layer (:mod:`rpfc.baselines`), one class per kind as
:mod:`rpfc.sim._loop_kinds` declares PFC and RPFC."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from rpfc.control.keys import SamplePoints, TimeConstant
from rpfc.control.law import LoopDesign
from rpfc.control.pfc import design_pfc
from rpfc.errors import ScenarioError
from rpfc.fields import Integer, Matrix3x6, Number, declared, key
from rpfc.linear import DiscreteModel
from rpfc.sim._loop_kinds import (
    LoopKind,
    LoopSettings,
    _cp,
    _fraction,
    _gain,
    _input_bound,
    _kind,
    _rate,
    _s,
    _sigma_t,
    _t,
)

__all__ = ["ISMCBLLoop", "ISMCLoop", "MPCLoop", "PIDLoop"]


class _Baseline(LoopSettings):
    """The baselines: designed like the PFC of the same points and time constant."""

    #: No PFC/RPFC input limits (the baselines have their own bound).
    input_limits: ClassVar[None] = None

    def _like(self, model: DiscreteModel) -> Any:
        return design_pfc(model, self.coincidence_points, self.time_constant)

    def bound(self, weight: float | None) -> float:
        """The input bound of the MPC and PID baselines.

        Parameters
        ----------
        weight : float or None
            The vehicle's weight M g, N (for ``input_bound = None``).

        Returns
        -------
        float
            ``input_bound``, or (None) ``input_weight_fraction * weight``; N or N m.

        Examples
        --------
        >>> import rpfc.sim.loops  # the registry of the kinds
        >>> LoopSettings.paper_translational("pid").bound(0.5 * 9.80665) == 0.5 * 0.5 * 9.80665
        True
        """
        bound: float | None = getattr(self, "input_bound")  # noqa: B009 - MPC and PID
        if bound is None:
            if weight is None:
                raise ScenarioError(
                    "input_bound is omitted (a fraction of the weight M g): "
                    "design the loop with the vehicle's weight"
                )
            return float(getattr(self, "input_weight_fraction")) * weight  # noqa: B009
        return bound


@declared("loop", ScenarioError)
class MPCLoop(_Baseline):
    """``kind = "mpc"``: the MPC baseline (:mod:`rpfc.baselines.mpc`)."""

    KIND: ClassVar[str] = "mpc"
    coincidence_points: SamplePoints = _cp()
    time_constant: TimeConstant = _t()
    horizon: Integer = key("MPC horizon N", "steps", default=20, ge=1)
    input_weight: Number = key(
        "MPC R = input_weight I (0: tuned to the PFC speed)", default=0.0, ge=0, allow_inf_nan=False
    )
    input_bound: Number | None = _input_bound()
    input_weight_fraction: Number = _fraction()
    kind: LoopKind = _kind("mpc")

    def _design(self, model: DiscreteModel, weight: float | None, limited: bool) -> LoopDesign:
        from rpfc import baselines

        pfc = self._like(model)
        bound = self.bound(weight)
        return baselines.design_mpc(
            model,
            self.horizon,
            R=self.input_weight if self.input_weight > 0 else None,
            u_min=-bound,
            u_max=bound,
            like=pfc,
        )


@declared("loop", ScenarioError)
class PIDLoop(_Baseline):
    """``kind = "pid"``: the PID baseline (:mod:`rpfc.baselines.pid`)."""

    KIND: ClassVar[str] = "pid"
    coincidence_points: SamplePoints = _cp()
    time_constant: TimeConstant = _t()
    input_bound: Number | None = _input_bound()
    input_weight_fraction: Number = _fraction()
    kind: LoopKind = _kind("pid")

    def _design(self, model: DiscreteModel, weight: float | None, limited: bool) -> LoopDesign:
        from rpfc import baselines

        pfc = self._like(model)
        bound = self.bound(weight)
        return baselines.design_pid(model, like=pfc, u_min=-bound, u_max=bound)


class _Sliding(_Baseline):
    """The two ISMC baselines: the sliding surface S x of the PFC of the same points."""

    if TYPE_CHECKING:
        switching_matrix: tuple[tuple[float, ...], ...]
        sigma_time_constant: float
        reaching_rate: float
        switching_gain: float

    def _design(self, model: DiscreteModel, weight: float | None, limited: bool) -> LoopDesign:
        from rpfc import baselines

        rate = self.reaching_rate if self.reaching_rate > 0 else 1 / self.sigma_time_constant
        layer: float | None = getattr(self, "boundary_layer", None)  # ismc-bl only
        return baselines.design_ismc(
            self._like(model),
            np.asarray(self.switching_matrix, dtype=float),
            rate,
            self.switching_gain,
            layer,
        )


@declared("loop", ScenarioError)
class ISMCLoop(_Sliding):
    """``kind = "ismc"``: the integral sliding-mode baseline (:mod:`rpfc.baselines.ismc`)."""

    KIND: ClassVar[str] = "ismc"
    coincidence_points: SamplePoints = _cp()
    time_constant: TimeConstant = _t()
    switching_matrix: Matrix3x6 = _s()
    sigma_time_constant: TimeConstant = _sigma_t()
    reaching_rate: Number = _rate()
    switching_gain: Number = _gain()
    kind: LoopKind = _kind("ismc")


@declared("loop", ScenarioError)
class ISMCBLLoop(_Sliding):
    """``kind = "ismc-bl"``: the ISMC baseline with a boundary layer."""

    KIND: ClassVar[str] = "ismc-bl"
    coincidence_points: SamplePoints = _cp()
    time_constant: TimeConstant = _t()
    switching_matrix: Matrix3x6 = _s()
    sigma_time_constant: TimeConstant = _sigma_t()
    reaching_rate: Number = _rate()
    switching_gain: Number = _gain()
    boundary_layer: Number = key(
        "ISMC boundary layer phi (ismc-bl)", "sigma units", default=0.05, ge=0
    )
    kind: LoopKind = _kind("ismc-bl")
