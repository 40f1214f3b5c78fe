"""Plant-and-controller TOML files for ``rpfc design`` (format documented in the README).

Example (``examples/double_integrator.toml``)::

    [plant]
    form = "continuous"        # "continuous" (ZOH at dt) or "discrete"
    A = [[0.0, 1.0], [0.0, 0.0]]
    B = [[0.0], [1.0]]
    C = [[1.0, 0.0]]
    dt = 0.01                  # s

    [controller]
    kind = "rpfc"              # "pfc" or "rpfc"
    coincidence_points = [80, 90, 150]
    time_constant = 0.2        # s
    switching_matrix = [[1.0, 10.0]]   # or {method = "place", poles = [...]} / {method = "lq"}
    sigma_coincidence_points = [100, 110, 200]
    sigma_time_constant = 0.5  # s
    sigma_reference = "decay"  # "decay" | "printed" | "zero"
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from rpfc.control.hypersurface import switching_matrix_lq, switching_matrix_place
from rpfc.control.pfc import PFC
from rpfc.control.rpfc import RPFC
from rpfc.errors import DesignError
from rpfc.io import read_toml
from rpfc.linear import DiscreteModel

__all__ = ["controller_from_dict", "load_design_file"]

_PLANT_KEYS = {"form", "A", "B", "C", "dt"}
_PFC_KEYS = {"kind", "coincidence_points", "time_constant"}
_RPFC_KEYS = _PFC_KEYS | {
    "switching_matrix",
    "sigma_coincidence_points",
    "sigma_time_constant",
    "sigma_reference",
}


def _require(table: dict[str, Any], key: str, where: str) -> Any:
    if key not in table:
        raise DesignError(f"[{where}] is missing the key {key!r}")
    return table[key]


def _unknown(table: dict[str, Any], allowed: set[str], where: str) -> None:
    extra = sorted(set(table) - allowed)
    if extra:
        raise DesignError(
            f"[{where}] has unknown key(s) {', '.join(map(repr, extra))}; "
            f"allowed: {', '.join(sorted(allowed))}"
        )


def _switching(spec: Any, model: DiscreteModel) -> Any:
    if isinstance(spec, dict):
        method = spec.get("method")
        if method == "place":
            _unknown(spec, {"method", "poles"}, "controller.switching_matrix")
            poles = _require(spec, "poles", "controller.switching_matrix")
            return switching_matrix_place(model, poles)
        if method == "lq":
            _unknown(spec, {"method", "Q", "R"}, "controller.switching_matrix")
            return switching_matrix_lq(model, spec.get("Q"), spec.get("R"))
        raise DesignError(
            f"controller.switching_matrix.method must be 'place' or 'lq', got {method!r}"
        )
    return spec


def controller_from_dict(data: dict[str, Any]) -> PFC | RPFC:
    """Build the controller a design dictionary (the parsed TOML) describes.

    Examples
    --------
    >>> c = controller_from_dict({
    ...     "plant": {"form": "discrete", "A": [[1.0]], "B": [[1.0]], "C": [[1.0]], "dt": 1.0},
    ...     "controller": {"kind": "pfc", "coincidence_points": [3], "time_constant": 2.0}})
    >>> type(c).__name__
    'PFC'
    """
    _unknown(data, {"plant", "controller"}, "top level")
    plant = _require(data, "plant", "top level")
    ctrl = _require(data, "controller", "top level")
    if not isinstance(plant, dict) or not isinstance(ctrl, dict):
        raise DesignError("[plant] and [controller] must be tables")
    _unknown(plant, _PLANT_KEYS, "plant")
    form = plant.get("form", "discrete")
    args = [_require(plant, k, "plant") for k in ("A", "B", "C", "dt")]
    if form == "continuous":
        model = DiscreteModel.from_continuous(*args)
    elif form == "discrete":
        model = DiscreteModel(*args)
    else:
        raise DesignError(f"plant.form must be 'continuous' or 'discrete', got {form!r}")
    kind = ctrl.get("kind", "pfc")
    if kind == "pfc":
        _unknown(ctrl, _PFC_KEYS, "controller")
        return PFC(
            model,
            _require(ctrl, "coincidence_points", "controller"),
            _require(ctrl, "time_constant", "controller"),
        )
    if kind == "rpfc":
        _unknown(ctrl, _RPFC_KEYS, "controller")
        return RPFC(
            model,
            _require(ctrl, "coincidence_points", "controller"),
            _require(ctrl, "time_constant", "controller"),
            _switching(_require(ctrl, "switching_matrix", "controller"), model),
            _require(ctrl, "sigma_coincidence_points", "controller"),
            _require(ctrl, "sigma_time_constant", "controller"),
            ctrl.get("sigma_reference", "decay"),
        )
    raise DesignError(f"controller.kind must be 'pfc' or 'rpfc', got {kind!r}")


def load_design_file(path: str | Path) -> PFC | RPFC:
    """Read a design TOML file and build its controller.

    Raises
    ------
    DesignError
        If the file cannot be read or parsed, or its content is invalid.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "di.toml"
    >>> _ = path.write_text('''
    ... [plant]
    ... form = "continuous"
    ... A = [[0.0, 1.0], [0.0, 0.0]]
    ... B = [[0.0], [1.0]]
    ... C = [[1.0, 0.0]]
    ... dt = 0.01
    ...
    ... [controller]
    ... kind = "rpfc"
    ... coincidence_points = [80, 90, 150]
    ... time_constant = 0.2
    ... switching_matrix = {method = "place", poles = [0.999]}
    ... sigma_coincidence_points = [100, 110, 200]
    ... sigma_time_constant = 0.5
    ... ''')
    >>> c = load_design_file(path)
    >>> type(c).__name__, c.design.sigma_reference, c.design.switching_matrix.shape
    ('RPFC', 'decay', (1, 2))
    >>> load_design_file(path.with_name("missing.toml"))
    Traceback (most recent call last):
    ...
    rpfc.errors.DesignError: design file not found: ...missing.toml
    """
    p = Path(path)
    data = read_toml(p, DesignError, "design")
    return controller_from_dict(data)


def design_summary(controller: PFC | RPFC) -> dict[str, Any]:
    """Gains, eigenvalues, spectral radius and stability as a JSON-ready dict."""
    from rpfc.control.stability import closed_loop

    rep = closed_loop(controller)
    out = rep.to_dict()
    d = controller.design
    model = d.model
    out["plant"] = {"n": model.n, "m": model.m, "dt": model.dt}
    if isinstance(controller, RPFC):
        rd = controller.design
        out["controller"] = {
            "kind": "rpfc",
            "coincidence_points": list(rd.pfc.coincidence_points),
            "time_constant": rd.pfc.time_constant,
            "switching_matrix": np.asarray(rd.switching_matrix).tolist(),
            "sigma_coincidence_points": list(rd.sigma_coincidence_points),
            "sigma_time_constant": rd.sigma_time_constant,
            "sigma_reference": rd.sigma_reference,
            "beta_condition": rd.pfc.beta_condition,
            "gamma_condition": rd.gamma_condition,
            "Ksigma": rd.Ksigma.tolist(),
        }
    else:
        pd = controller.design
        out["controller"] = {
            "kind": "pfc",
            "coincidence_points": list(pd.coincidence_points),
            "time_constant": pd.time_constant,
            "beta_condition": pd.beta_condition,
        }
    return out
