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

import hashlib
import itertools
import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rpfc.budget import check_campaign
from rpfc.campaign.parameters import apply_parameters
from rpfc.campaign.seeds import child_generator, child_words
from rpfc.errors import CampaignError, ScenarioError
from rpfc.io import read_toml
from rpfc.schema.campaign import DISTRIBUTIONS, SPECIAL_KEYS, validate_campaign
from rpfc.sim.kinds import COMPILED_CONTROLLER_KINDS
from rpfc.sim.scenario import Scenario, load_scenario, paper_scenario  # noqa: F401 (examples)
from rpfc.sim.scenario_file import is_preset_name

__all__ = [
    "DISTRIBUTIONS",
    "SPECIAL_KEYS",
    "CampaignSpec",
    "RunSpec",
    "apply_parameters",
    "check_flyable",
    "draw_value",
    "load_campaign",
]

_SEED_MASK = (1 << 63) - 1  # fits a signed 64-bit column (Parquet, CSV readers)


@dataclass(frozen=True)
class RunSpec:
    """One run: its index, the parameter values and its seed.

    Attributes
    ----------
    index : int
        The run's number, from 0 (grid order, then draws).
    parameters : dict
        Dotted key -> the value of this run.
    seed : int
        The low 63 bits of the first word of the run's SeedSequence child.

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


_FOLDER_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,99}")


def safe_folder_name(name: Any) -> str:
    """Return ``name`` if it can be the campaign's folder (``campaigns-out/NAME``), else raise.

    A name is refused rather than rewritten: two names sanitized to one folder would mix
    their results, and results written under another name are not found where expected.

    Raises
    ------
    CampaignError
        Naming the key ``name``: only letters, digits, ``.``, ``_`` and ``-``, starting with
        a letter or digit, at most 100 characters (so never a path, ``..`` or hidden).

    Examples
    --------
    >>> safe_folder_name("sweep-1.b")
    'sweep-1.b'
    >>> safe_folder_name("../../x")
    Traceback (most recent call last):
    ...
    rpfc.errors.CampaignError: campaign name must be a folder name (letters, digits, ...
    """
    if not isinstance(name, str) or not _FOLDER_NAME.fullmatch(name):
        raise CampaignError(
            "campaign name must be a folder name (letters, digits, '.', '_', '-', starting "
            f"with a letter or digit, at most 100 characters), got {name!r}; set name = "
            '"..." in the campaign file'
        )
    return name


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

    def __post_init__(self) -> None:
        safe_folder_name(self.name)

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
        """A hash of the campaign definition (guards ``--resume`` against edits).

        Returns
        -------
        str
            16 hexadecimal digits of the sha256 of the parsed file.
        """
        blob = json.dumps(self.source, sort_keys=True, default=str).encode()
        return hashlib.sha256(blob).hexdigest()[:16]

    def runs(self) -> list[RunSpec]:
        """Expand into runs (grid order, then draws), each with its own seed.

        Returns
        -------
        list of RunSpec
            :attr:`size` runs.
        """
        cached = self.__dict__.get("_runs")
        if cached is None:
            cached = self._expand()
            self.__dict__["_runs"] = cached  # frozen: the expansion is remembered aside
        return list(cached)

    def __getstate__(self) -> dict[str, Any]:
        """The fields without the remembered expansion (a worker's task stays small)."""
        return {k: v for k, v in self.__dict__.items() if k != "_runs"}

    def _expand(self) -> list[RunSpec]:
        # the children of SeedSequence(seed).spawn(n): their state words, all at once
        words = child_words(self.seed, self.draws if self.paired else self.size)
        seeds = (words[:, 0] & np.uint64(_SEED_MASK)).tolist()  # generate_state(1, uint64)
        keys = list(self.grid)
        points = list(itertools.product(*(self.grid[k] for k in keys))) or [()]
        out: list[RunSpec] = []
        paired: list[tuple[dict[str, Any], int]] = []  # draw j's values and seed (paired)
        i = 0
        for point in points:
            for j in range(self.draws):
                if self.paired and j < len(paired):  # the same child: the same draws
                    drawn, seed = paired[j]
                else:
                    c = j if self.paired else i
                    drawn = {}
                    if self.random:  # default_rng(child): the child's own stream
                        rng = child_generator(words[c])
                        drawn = {key: draw_value(rng, dist) for key, dist in self.random.items()}
                    seed = seeds[c]
                    if self.paired:
                        paired.append((drawn, seed))
                params: dict[str, Any] = dict(zip(keys, point, strict=True))
                params.update(drawn)
                out.append(RunSpec(index=i, parameters=params, seed=seed))
                i += 1
        return out

    def scenario(self, run: RunSpec) -> Scenario:
        """The validated scenario of one run.

        Parameters
        ----------
        run : RunSpec
            One of :meth:`runs`.

        Returns
        -------
        Scenario
            :attr:`base` with the run's parameters applied (:func:`apply_parameters`).
        """
        return apply_parameters(self.base, run.parameters)


def draw_value(rng: np.random.Generator, dist: dict[str, Any]) -> Any:
    """One draw of a declared distribution ``{kind = args}`` (``uniform = [lo, hi]``,
    ``loguniform = [lo, hi]``, ``normal = [mean, sd]`` or ``choice = [values...]``), the
    one sampler of campaign and tune files.

    Parameters
    ----------
    rng : numpy.random.Generator
        The run's generator.
    dist : dict
        One entry: the distribution's name and its arguments.

    Returns
    -------
    float or object
        A float for the continuous kinds; one of the values for ``choice``.

    Examples
    --------
    >>> draw_value(np.random.default_rng(0), {"choice": [3.0]})
    3.0
    """
    ((kind, args),) = dist.items()
    if kind == "uniform":
        return float(rng.uniform(args[0], args[1]))
    if kind == "loguniform":
        return float(np.exp(rng.uniform(np.log(args[0]), np.log(args[1]))))
    if kind == "normal":
        return float(rng.normal(args[0], args[1]))
    return args[int(rng.integers(len(args)))]


def check_flyable(scenario: Scenario, where: str) -> None:
    """Refuse a run the campaign kernels cannot fly, naming the controller or the part.

    The campaign kernels fly PFC and RPFC loops and the built-in command and disturbance
    kinds; the baselines (``mpc``, ``pid``, ``ismc``, ``ismc-bl``) and user objects fly
    one flight at a time on the Python engine (``rpfc compare``, :func:`rpfc.simulate`).

    Raises
    ------
    CampaignError
        Naming ``where``, the loop and the controller kind.

    Examples
    --------
    >>> check_flyable(paper_scenario("mpc", 1), "base")
    Traceback (most recent call last):
    ...
    rpfc.errors.CampaignError: base: controller kind 'mpc' (translational loop): campaigns ...
    """
    c = scenario.controller
    for loop in ("translational", "rotational"):
        kind = getattr(c, loop).kind or c.kind
        if kind not in COMPILED_CONTROLLER_KINDS:
            raise CampaignError(
                f"{where}: controller kind {kind!r} ({loop} loop): campaigns fly "
                f"{' and '.join(COMPILED_CONTROLLER_KINDS)} loops; fly {kind!r} with "
                "`rpfc compare` or rpfc.simulate (the Python engine)"
            )
    for part in ("command", "disturbance"):
        if getattr(scenario, part).kind == "custom":
            raise CampaignError(
                f"{where}: a user's {part} object: campaigns fly the built-in {part} kinds"
            )


def _base_scenario(value: str, folder: Path) -> Scenario:
    if is_preset_name(value):
        try:
            return load_scenario(value)
        except ScenarioError as exc:
            raise CampaignError(f"base: {exc}") from None
    path = Path(value)
    if not path.is_absolute():
        path = folder / path
    return load_scenario(path)


def load_campaign(source: str | Path | dict[str, Any], folder: Path | None = None) -> CampaignSpec:
    """Read and validate a campaign file (or dict).

    Parameters
    ----------
    source : path or dict
        A campaign TOML file, or its parsed table.
    folder : Path, optional
        Where a dict's relative ``base`` file is found (default the working folder; a
        file's own folder for a path).

    Returns
    -------
    CampaignSpec
        The validated campaign.

    Raises
    ------
    CampaignError
        Naming the key at fault; every run's scenario is also validated, and a
        controller the campaign kernels do not fly is refused (:func:`check_flyable`).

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
        data = read_toml(path, CampaignError, "campaign")
        here = path.parent
    declared = validate_campaign(data)
    base = _base_scenario(declared.base, here)
    random = {
        name: dict([dist.pick()])
        for name, dist in (declared.random.__pydantic_extra__ or {}).items()
    }
    name = declared.name
    if name is None:
        name = "campaign" if isinstance(source, dict) else Path(source).stem
    spec = CampaignSpec(
        name=name,
        description=declared.description,
        base=base,
        seed=declared.seed,
        grid=dict(declared.grid),
        random=random,
        draws=declared.random.draws,
        paired=declared.random.paired,
        source=data,
    )
    check_campaign(spec.size)
    for name, dist in random.items():  # every listed choice, not only the first draw's
        for i, value in enumerate(dist.get("choice", ())):
            try:
                check_flyable(apply_parameters(base, {name: value}), "run")
            except ScenarioError as exc:
                raise CampaignError(f"campaign random.{name}.choice[{i}]: {exc}") from exc
    grid = spec.grid
    # validate every grid point with a first draw (catches bad keys before flying)
    runs = spec.runs()[:: spec.draws]  # the first draw of each grid point
    seen: set[str] = set()
    for run in runs:
        sig = json.dumps({k: v for k, v in run.parameters.items() if k in grid}, default=str)
        if sig in seen:
            continue
        seen.add(sig)
        try:
            check_flyable(spec.scenario(run), "run")
        except ScenarioError as exc:
            raise CampaignError(f"campaign run {run.index} ({run.parameters}): {exc}") from exc
    return spec
