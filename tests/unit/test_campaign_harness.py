"""The campaign harness's shortcuts give what the full path gives: a run's scenario built
without validating its unchanged sections again, the kernel inputs packed with shared
rows and designs, the draws of paired runs, designs handed to a worker."""

from __future__ import annotations

import pickle
import tomllib

import numpy as np
import pytest

from rpfc import paper_scenario
from rpfc.campaign import load_campaign, parameters
from rpfc.campaign.parameters import apply_parameters
from rpfc.errors import CampaignError
from rpfc.sim import designs
from rpfc.sim.packing import pack_runs
from rpfc.sim.scenario import SimulationSettings, load_scenario, scenario_to_toml


def _reference(base, params):
    """apply_parameters with every section and the scenario validated, nothing shared."""
    parameters._FAST[0] = False
    try:
        return apply_parameters(base, params)
    finally:
        parameters._FAST[0] = True


def _outcome(fn):
    try:
        return fn()
    except CampaignError as exc:
        return f"error: {exc}"


def _random_params(rng, i):
    params = {
        "controller.kind": ["pfc", "rpfc"][i % 2],
        "mismatch.mass": float(rng.normal(1.0, 0.6)),  # some draws negative: an error
        "disturbance.scale": float(rng.uniform(0.0, 2.0)),
    }
    if i % 3 == 0:
        params["controller.rotational.time_constant"] = float(rng.uniform(0.03, 0.08))
    if i % 4 == 0:
        params["disturbance.frame"] = ["body", "inertial", "earth"][i % 3]
    if i % 5 == 0:
        params["condition"] = [1, 2, 3][i % 3]
    if i % 7 == 0:
        params["actuators.omega_max"] = float(rng.uniform(700, 900))  # the scenario's check
    return params


def test_run_scenarios_equal_the_fully_validated_ones():
    base = paper_scenario("rpfc", 2)
    rng = np.random.default_rng(3)
    errors = 0
    for i in range(60):
        params = _random_params(rng, i)
        fast = _outcome(lambda p=params: apply_parameters(base, p))
        ref = _outcome(lambda p=params: _reference(base, p))
        assert fast == ref, params
        if isinstance(fast, str):
            errors += 1
            continue
        assert repr(fast) == repr(ref)  # the same values, bit for bit (-0.0 too)
        assert fast.to_dict() == ref.to_dict()
    assert 0 < errors < 60  # both kinds of outcome were compared


def test_bad_drawn_mass_names_its_key_and_the_next_run_is_fine():
    base = paper_scenario("pfc", 1)
    with pytest.raises(CampaignError, match=r"mismatch\.mass"):
        apply_parameters(base, {"mismatch.mass": -0.5})
    assert apply_parameters(base, {"mismatch.mass": 1.1}).mismatch.mass == 1.1


def test_run_scenarios_equal_a_scenario_file_with_the_same_keys():
    # sections only (the fast path), against the file path: the keys written into the
    # base's TOML table and loaded
    base = paper_scenario("rpfc", 3)
    rng = np.random.default_rng(11)
    for _ in range(10):
        params = {
            "controller.kind": ["pfc", "rpfc"][rng.integers(2)],
            "mismatch.mass": float(rng.uniform(0.8, 1.2)),
            "vehicle.arm_length": float(rng.uniform(0.15, 0.25)),
            "disturbance.angular_frequency": float(rng.uniform(0.1, 2.0)),
        }
        table = tomllib.loads(scenario_to_toml(base))
        for dotted, value in params.items():
            section, key = dotted.split(".")
            table.setdefault(section, {})[key] = value
        assert apply_parameters(base, params) == load_scenario(table)


def _short(kind="rpfc", condition=2):
    return paper_scenario(kind, condition).replace(simulation=SimulationSettings(duration=0.5))


def test_packed_inputs_equal_each_run_packed_alone():
    base = _short()
    rng = np.random.default_rng(5)
    scenarios = []
    for i in range(12):
        params = _random_params(rng, i)
        params.pop("condition", None)
        try:
            scenarios.append(apply_parameters(base, params))
        except CampaignError as exc:
            scenarios.append(exc)
    scenarios.insert(4, _short("pfc", 1))  # other sections, other designs
    together, errors = pack_runs(scenarios)
    for r, sc in enumerate(scenarios):
        alone, err = pack_runs([sc])
        assert errors[r] == err[0]
        for name, a, b in zip(together._fields, together, alone, strict=True):
            assert a[r].tobytes() == b[0].tobytes(), name  # bit for bit


def test_paired_runs_draw_as_the_documented_seed_sequence():
    spec = load_campaign(
        {
            "name": "t",
            "base": "paper-pfc-condition1",
            "seed": 9,
            "grid": {"controller.kind": ["pfc", "rpfc"], "disturbance.scale": [0.5, 1.0]},
            "random": {
                "draws": 3,
                "paired": True,
                "mismatch.mass": {"uniform": [0.9, 1.1]},
                "controller.rotational.time_constant": {"choice": [0.04, 0.05]},
            },
        }
    )
    children = np.random.SeedSequence(9).spawn(3)
    runs = spec.runs()
    assert len(runs) == 12
    for run in runs:
        child = children[run.index % 3]
        rng = np.random.default_rng(child)
        assert run.parameters["mismatch.mass"] == rng.uniform(0.9, 1.1)
        assert (
            run.parameters["controller.rotational.time_constant"]
            == [0.04, 0.05][int(rng.integers(2))]
        )
        assert run.seed == int(child.generate_state(1, np.uint64)[0]) & ((1 << 63) - 1)
    assert list(runs[5].parameters) == [
        "controller.kind",
        "disturbance.scale",
        "mismatch.mass",
        "controller.rotational.time_constant",
    ]
    assert spec.runs() == runs  # remembered,
    assert spec.runs() is not spec.runs()  # and handed out as a new list
    assert "_runs" not in pickle.loads(pickle.dumps(spec)).__dict__  # not sent to workers


def test_adopted_designs_are_used_and_equal_the_designed_ones():
    s = _short()
    made = designs.designed_packs([s, _short("pfc"), ValueError("a run that failed")])
    assert len(made) == 4  # two kinds, two loops
    before = pack_runs([s])[0]
    designs.clear_design_cache()
    copied = pickle.loads(pickle.dumps(made))  # as a worker receives them
    designs.adopt_packs(copied)
    try:
        kt, _ = designs.pack_keys(s)
        assert designs.flight_packs(s)[0] is copied[kt][0]
        assert designs.loop_packs.cache_info().currsize == 0  # nothing designed here
        after = pack_runs([s])[0]
        for a, b in zip(before, after, strict=True):
            assert a.tobytes() == b.tobytes()
    finally:
        designs.clear_design_cache()


def test_compute_chunk_rows_do_not_depend_on_handed_designs():
    from rpfc.campaign import compute_chunk

    spec = load_campaign(
        {
            "name": "t",
            "base": "paper-rpfc-condition2",
            "grid": {"controller.kind": ["pfc", "rpfc"]},
            "random": {"draws": 2, "mismatch.mass": {"uniform": [0.9, 1.1]}},
        }
    )
    spec = type(spec)(
        name="t",
        base=_short(),
        grid=spec.grid,
        random=spec.random,
        draws=spec.draws,
        source=spec.source,
    )
    runs = spec.runs()
    plain = compute_chunk(spec, runs, threads=1, maths="ieee")
    packs = designs.designed_packs([spec.scenario(r) for r in runs])
    designs.clear_design_cache()
    try:
        handed = compute_chunk(spec, runs, threads=1, maths="ieee", packs=packs)
    finally:
        designs.clear_design_cache()
    assert [r["status"] for r in plain] == ["ok"] * 4
    assert repr(handed) == repr(plain)


def _gc_cycle_made():
    """A reference cycle, made and dropped: only the collector frees it."""
    import weakref

    class Node:
        pass

    a, b = Node(), Node()
    a.other, b.other = b, a
    return weakref.ref(a)


@pytest.mark.parametrize("frozen_by_caller", [False, True])
def test_a_chunk_leaves_the_collector_as_it_found_it(monkeypatch, frozen_by_caller):
    # the objects alive when a chunk starts are left out of the collector's scans while
    # it runs (gc.freeze), and given back at its end; a caller's own freeze is theirs
    import gc

    from rpfc.campaign import batch, chunk

    spec = load_campaign(
        {"name": "t", "base": "paper-pfc-condition1", "grid": {"controller.kind": ["pfc"]}}
    )
    spec = type(spec)(name="t", base=_short(), grid=spec.grid, source=spec.source)
    seen = {}

    def fly(*args, **kwargs):
        seen["frozen"] = gc.get_freeze_count()
        seen["cycle"] = _gc_cycle_made()
        gc.collect()  # the cycle made inside the chunk is collected there
        seen["freed"] = seen["cycle"]() is None
        return fly_batch(*args, **kwargs)

    fly_batch = batch.fly_batch
    monkeypatch.setattr(chunk, "fly_batch", fly)
    if frozen_by_caller:
        gc.freeze()
    try:
        before = gc.get_freeze_count()
        rows = chunk.compute_chunk(spec, spec.runs(), threads=1, maths="ieee")
        after = gc.get_freeze_count()
    finally:
        gc.unfreeze()
    assert rows[0]["status"] == "ok"
    assert seen["freed"]
    if frozen_by_caller:  # not frozen again, not unfrozen (frozen objects may die)
        assert before >= seen["frozen"] >= after > 1000
    else:  # the process's objects frozen for the chunk, and given back
        assert before == after == 0
        assert seen["frozen"] > 1000


def test_a_batch_without_numba_fails_every_run_saying_why(monkeypatch):
    from rpfc.campaign.batch import fly_batch
    from rpfc.sim.engines import NO_NUMBA, unsupported_reason

    monkeypatch.setenv("RPFC_DISABLE_NUMBA", "1")
    s = _short()
    assert unsupported_reason(s, "batch") == NO_NUMBA
    out = fly_batch([s, ValueError("bad run"), s], threads=1)
    assert out.status == ["error", "error", "error"]
    assert out.messages == [NO_NUMBA, "bad run", NO_NUMBA]
    assert np.isnan(out.metrics).all()
