"""Campaign files: a base scenario and what varies, expanded into seeded runs.

Format (TOML)::

    name = "paper-disturbance-sweep"
    description = "..."
    base = "paper-rpfc-condition2"      # a paper preset name or a scenario file (relative path)
    seed = 2025                          # root of numpy.random.SeedSequence

    [grid]                               # full factorial; values are lists
    "controller.kind" = ["pfc", "rpfc"]
    condition = [1, 2, 3]                # the paper's Table 4 disturbance for that condition
    "disturbance.scale" = [0.0, 1.0, 2.0, 4.0]   # multiplies force and moment

    [random]                             # draws per grid point, from each run's own Generator
    draws = 100
    paired = false                       # true: draw j is the same at every grid point
    "mismatch.mass" = {uniform = [0.8, 1.2]}
    "mismatch.inertia" = {uniform = [0.8, 1.2]}

Keys are dotted scenario keys (``vehicle.mass``, ``mismatch.rotor_time_constant``,
``disturbance.angular_frequency``, ``disturbance.frame``,
``controller.translational.time_constant``, ``controller.rotational.coincidence_points``,
...), plus the special keys ``condition``, ``disturbance.scale``,
``disturbance.force_scale`` and ``disturbance.moment_scale``. Distributions:
``uniform = [lo, hi]``, ``loguniform = [lo, hi]``, ``normal = [mean, std]``,
``choice = [v1, v2, ...]``.

Run ``i`` draws from ``numpy.random.default_rng(SeedSequence(seed).spawn(n)[i])``; its
``seed`` column records the low 63 bits of
``SeedSequence(seed).spawn(n)[i].generate_state(1, uint64)[0]`` (an identifier of the child;
the child itself is ``SeedSequence(seed).spawn(n)[i]``).
With ``paired = true`` the n children are spawned per draw instead (``spawn(draws)``),
so every grid point (e.g. PFC and RPFC) flies the same random vehicles — a paired
comparison.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rpfc.errors import ScenarioError
from rpfc.io import read_toml
from rpfc.sim.scenario import PAPER_VARIANTS, Scenario, load_scenario, paper_scenario

__all__ = ["CampaignSpec", "RunSpec", "apply_parameters", "load_campaign"]

_SEED_MASK = (1 << 63) - 1  # fits a signed 64-bit column (Parquet, CSV readers)
SPECIAL_KEYS = ("condition", "disturbance.scale", "disturbance.force_scale",
                "disturbance.moment_scale")
DISTRIBUTIONS = ("uniform", "loguniform", "normal", "choice")


@dataclass(frozen=True)
class RunSpec:
    """One run: its index, the parameter values and its seed.

    Examples
    --------
    Each run draws its random parameters from its own child of the campaign's
    SeedSequence; ``seed`` identifies that child (its first 63-bit word):

    >>> c = load_campaign({"name": "t", "base": "paper-pfc-condition1", "seed": 1,
    ...                    "random": {"draws": 2, "mismatch.mass": {"uniform": [0.9, 1.1]}}})
    >>> r = c.runs()[1]
    >>> r.index, list(r.parameters), 0.9 <= r.parameters["mismatch.mass"] <= 1.1
    (1, ['mismatch.mass'], True)
    >>> child = np.random.SeedSequence(1).spawn(2)[1]
    >>> r.seed == int(child.generate_state(1, np.uint64)[0]) & ((1 << 63) - 1)
    True
    >>> c.scenario(r).mismatch.mass == r.parameters["mismatch.mass"]
    True
    """

    index: int
    parameters: dict[str, Any]
    seed: int


@dataclass(frozen=True)
class CampaignSpec:
    """A validated campaign.

    Attributes
    ----------
    name, description : str
    base : Scenario
        The scenario every run starts from.
    seed : int
        Root entropy of the runs' SeedSequence.
    grid : dict
        Key -> list of values (full factorial).
    random : dict
        Key -> distribution table ({"uniform": [lo, hi]} ...).
    draws : int
        Random draws per grid point (1 if there is no [random] table).
    paired : bool
        Share draw j (and its seed) across grid points.
    source : dict
        The parsed file (for the manifest and its hash).

    Examples
    --------
    >>> c = load_campaign({"name": "t", "base": "paper-pfc-condition1",
    ...                    "grid": {"controller.kind": ["pfc", "rpfc"], "condition": [1, 2]}})
    >>> c.size, c.draws, c.parameter_names
    (4, 1, ['controller.kind', 'condition'])
    >>> [(r.parameters["controller.kind"], c.scenario(r).disturbance.kind) for r in c.runs()]
    [('pfc', 'none'), ('pfc', 'constant'), ('rpfc', 'none'), ('rpfc', 'constant')]
    >>> CampaignSpec(name="one", base=paper_scenario("pfc", 1)).size
    1
    """

    name: str
    base: Scenario
    seed: int = 0
    description: str = ""
    grid: dict[str, list[Any]] = field(default_factory=dict)
    random: dict[str, dict[str, Any]] = field(default_factory=dict)
    draws: int = 1
    paired: bool = False
    source: dict[str, Any] = field(default_factory=dict)

    @property
    def parameter_names(self) -> list[str]:
        """Columns of the varied parameters, grid first."""
        return list(self.grid) + [k for k in self.random if k not in self.grid]

    @property
    def size(self) -> int:
        """Number of runs."""
        n = 1
        for values in self.grid.values():
            n *= len(values)
        return n * self.draws

    def digest(self) -> str:
        """A hash of the campaign definition (guards ``--resume`` against edits)."""
        blob = json.dumps(self.source, sort_keys=True, default=str).encode()
        return hashlib.sha256(blob).hexdigest()[:16]

    def runs(self) -> list[RunSpec]:
        """Expand into runs (grid order, then draws), each with its own seed."""
        root = np.random.SeedSequence(self.seed)
        children = root.spawn(self.draws if self.paired else self.size)
        keys = list(self.grid)
        points = list(itertools.product(*(self.grid[k] for k in keys))) or [()]
        out: list[RunSpec] = []
        i = 0
        for point in points:
            for _ in range(self.draws):
                child = children[i % self.draws if self.paired else i]
                rng = np.random.default_rng(child)
                params: dict[str, Any] = dict(zip(keys, point, strict=True))
                for key, dist in self.random.items():
                    params[key] = _draw(rng, dist)
                seed = int(child.generate_state(1, np.uint64)[0]) & _SEED_MASK
                out.append(RunSpec(index=i, parameters=params, seed=seed))
                i += 1
        return out

    def scenario(self, run: RunSpec) -> Scenario:
        """The validated scenario of one run."""
        return apply_parameters(self.base, run.parameters)


def _draw(rng: np.random.Generator, dist: dict[str, Any]) -> Any:
    (kind, args), = dist.items()
    if kind == "uniform":
        return float(rng.uniform(args[0], args[1]))
    if kind == "loguniform":
        return float(np.exp(rng.uniform(np.log(args[0]), np.log(args[1]))))
    if kind == "normal":
        return float(rng.normal(args[0], args[1]))
    return args[int(rng.integers(len(args)))]


def _set(d: dict[str, Any], dotted: str, value: Any) -> None:
    parts = dotted.split(".")
    node = d
    for part in parts[:-1]:
        if part not in node or not isinstance(node[part], dict):
            node[part] = {}
        node = node[part]
    node[parts[-1]] = value


_FAST_SECTIONS = ("mismatch", "vehicle", "actuators", "sensors", "limits", "command",
                  "disturbance")


def _fast_apply(base: Scenario, params: dict[str, Any]) -> Scenario | None:
    """Apply scalar parameters with ``dataclasses.replace`` (each dataclass validates its
    own fields); None when a parameter needs the general path (the TOML round trip)."""
    import dataclasses

    changes: dict[str, Any] = {}
    loops: dict[str, Any] = {}
    kind = None
    for key, value in params.items():
        if key in SPECIAL_KEYS[1:]:
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float, str)):
            return None
        parts = key.split(".")
        if parts == ["controller", "kind"] and isinstance(value, str):
            kind = value
            continue
        if len(parts) == 3 and parts[0] == "controller" and parts[1] in ("translational",
                                                                          "rotational"):
            obj = loops.get(parts[1], getattr(base.controller, parts[1]))
            target = "loop"
        elif len(parts) == 2 and parts[0] in _FAST_SECTIONS:
            obj = changes.get(parts[0], getattr(base, parts[0]))
            target = "section"
        else:
            return None
        field_name = parts[-1]
        if field_name not in obj.__dataclass_fields__ or field_name == "inertia":
            return None
        current = getattr(obj, field_name)
        if isinstance(current, str) != isinstance(value, str) or isinstance(current, tuple):
            return None
        if isinstance(current, int) and not isinstance(current, bool):
            if not isinstance(value, int):
                return None
        else:
            value = value if isinstance(value, str) else float(value)
        new = dataclasses.replace(obj, **{field_name: value})
        if target == "loop":
            loops[parts[1]] = new
        else:
            changes[parts[0]] = new
    if kind is not None or loops:
        ctl_changes: dict[str, Any] = dict(loops)
        if kind is not None:
            ctl_changes["kind"] = kind
        changes["controller"] = dataclasses.replace(base.controller, **ctl_changes)
    return dataclasses.replace(base, **changes)


def apply_parameters(base: Scenario, params: dict[str, Any]) -> Scenario:
    """The scenario ``base`` with the campaign parameters applied and validated.

    Scalar parameters of the scenario's sections take a fast path (``dataclasses.replace``,
    the same values as the general path: a TOML round trip through
    :func:`~rpfc.load_scenario`, which lists, ``condition`` and other keys take).

    Examples
    --------
    >>> s = apply_parameters(paper_scenario("rpfc", 1), {"condition": 2, "disturbance.scale": 2.0})
    >>> s.disturbance.force, s.condition
    ((1.0, -1.0, 1.0), 2)
    """
    if "condition" not in params:
        fast = _fast_apply(base, params)
        if fast is not None:
            return _scale(fast, params)
    d = copy.deepcopy(base.to_dict())
    if "condition" in params:
        cond = int(params["condition"])
        ctrl = params.get("controller.kind", base.controller.kind)
        ref = paper_scenario(ctrl, cond).to_dict()
        d["disturbance"] = ref["disturbance"]
        d["condition"] = cond
    for key, value in params.items():
        if key in SPECIAL_KEYS:
            continue
        _set(d, key, value)
    return _scale(load_scenario(d), params)


def _scale(scenario: Scenario, params: dict[str, Any]) -> Scenario:
    fs = float(params.get("disturbance.scale", 1.0))
    f = fs * float(params.get("disturbance.force_scale", 1.0))
    m = fs * float(params.get("disturbance.moment_scale", 1.0))
    if f != 1.0 or m != 1.0:
        scenario = scenario.replace(disturbance=scenario.disturbance.scaled(f, m))
    return scenario


def _base_scenario(value: Any, folder: Path) -> Scenario:
    if not isinstance(value, str):
        raise ScenarioError(f"base must be a preset name or a scenario file, got {value!r}")
    if value.startswith("paper-") and not value.endswith(".toml"):
        parts = value.split("-")
        try:
            ctrl, cond = parts[1], int(parts[2].removeprefix("condition"))
        except (IndexError, ValueError) as exc:
            raise ScenarioError(
                f"base preset must look like 'paper-rpfc-condition2', got {value!r}") from exc
        variant = "-".join(parts[3:]) or "paper"
        if variant not in PAPER_VARIANTS:
            raise ScenarioError(f"base preset variant must be one of {PAPER_VARIANTS}")
        return paper_scenario(ctrl, cond, variant)
    path = Path(value)
    if not path.is_absolute():
        path = folder / path
    return load_scenario(path)


def load_campaign(source: str | Path | dict[str, Any], folder: Path | None = None) -> CampaignSpec:
    """Read and validate a campaign file (or dict).

    Raises
    ------
    ScenarioError
        Naming the key at fault; every run's scenario is also validated.

    Examples
    --------
    >>> c = load_campaign({"name": "t", "base": "paper-pfc-condition1",
    ...                    "grid": {"controller.kind": ["pfc", "rpfc"]},
    ...                    "random": {"draws": 2, "mismatch.mass": {"uniform": [0.9, 1.1]}}})
    >>> c.size, c.parameter_names
    (4, ['controller.kind', 'mismatch.mass'])
    """
    if isinstance(source, dict):
        data, here = source, folder or Path.cwd()
    else:
        path = Path(source)
        data = read_toml(path, ScenarioError, "campaign")
        here = path.parent
    allowed = ("name", "description", "base", "seed", "grid", "random")
    extra = sorted(set(data) - set(allowed))
    if extra:
        raise ScenarioError(f"unknown campaign key {extra[0]!r}; allowed: {', '.join(allowed)}")
    if "base" not in data:
        raise ScenarioError("campaign needs a 'base' scenario (preset name or file)")
    base = _base_scenario(data["base"], here)
    seed = data.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ScenarioError(f"seed must be a non-negative integer, got {seed!r}")
    grid_t = data.get("grid", {})
    if not isinstance(grid_t, dict):
        raise ScenarioError("[grid] must be a table of key = [values]")
    grid: dict[str, list[Any]] = {}
    for key, values in grid_t.items():
        if not isinstance(values, list) or not values:
            raise ScenarioError(f"grid.{key} must be a non-empty list of values")
        grid[key] = values
    rand_t = dict(data.get("random", {}))
    draws = rand_t.pop("draws", 1)
    paired = rand_t.pop("paired", False)
    if not isinstance(paired, bool):
        raise ScenarioError(f"random.paired must be true or false, got {paired!r}")
    if isinstance(draws, bool) or not isinstance(draws, int) or draws < 1:
        raise ScenarioError(f"random.draws must be a positive integer, got {draws!r}")
    random: dict[str, dict[str, Any]] = {}
    for key, dist in rand_t.items():
        if not isinstance(dist, dict) or len(dist) != 1 or next(iter(dist)) not in DISTRIBUTIONS:
            choices = ", ".join(d + " = [...]" for d in DISTRIBUTIONS)
            raise ScenarioError(f"random.{key} must be one of {{{choices}}}")
        (kind, args), = dist.items()
        if not isinstance(args, list) or (kind != "choice" and len(args) != 2) or not args:
            raise ScenarioError(f"random.{key}.{kind} needs a list of parameters, got {args!r}")
        random[key] = {kind: args}
    name = data.get("name", "campaign" if isinstance(source, dict) else Path(source).stem)
    spec = CampaignSpec(name=str(name), description=str(data.get("description", "")), base=base,
                        seed=seed, grid=grid, random=random, draws=draws, paired=paired,
                        source=data)
    # validate every grid point with a first draw (catches bad keys before flying)
    runs = spec.runs()
    seen: set[str] = set()
    for run in runs:
        sig = json.dumps({k: v for k, v in run.parameters.items() if k in grid}, default=str)
        if sig in seen:
            continue
        seen.add(sig)
        try:
            spec.scenario(run)
        except ScenarioError as exc:
            raise ScenarioError(f"campaign run {run.index} ({run.parameters}): {exc}") from exc
    return spec
