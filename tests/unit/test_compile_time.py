"""A first flight that compiles says so: the compile time is reported apart from the
flight time (``FlightResult.compile_s``, a note, the CLI line), never inside it.

No kernel is compiled here: a fake first call raises numba's own compile event around a
pause, as the real first call of a kernel does, and then flies the (cached) kernel.
"""

from __future__ import annotations

import dataclasses
import re
import time
from pathlib import Path

import pytest

import rpfc
from rpfc.cli import main
from rpfc.sim import compiled
from rpfc.sim.scenario import SimulationSettings, scenario_to_toml

numba_event = pytest.importorskip("numba.core.event")

ROOT = Path(__file__).resolve().parents[2]
PAUSE = 0.12  # s of "compiling"


def _compiling_first_call(monkeypatch: pytest.MonkeyPatch) -> None:
    real = compiled.fly_compiled
    calls = {"n": 0}

    def fly(scenario, limits, record=True):
        calls["n"] += 1
        t0 = time.perf_counter()
        if calls["n"] == 1:
            with numba_event.trigger_event("numba:compile"):
                time.sleep(PAUSE)
        spent = time.perf_counter() - t0
        out = real(scenario, limits, record)
        # the kernel's timed call includes its compilation, as a real first call does
        return dataclasses.replace(out, elapsed=out.elapsed + spent)

    monkeypatch.setattr(compiled, "fly_compiled", fly)


def _short():
    return rpfc.paper_scenario("rpfc", 2).replace(simulation=SimulationSettings(duration=0.5))


def test_a_compiling_first_flight_reports_the_compile_time_apart(monkeypatch):
    s = _short()
    rpfc.simulate(s, engine="compiled")  # compiles (or loads) the kernel if not yet done
    warm = rpfc.simulate(s, engine="compiled")  # nothing compiles now
    assert warm.compile_s == 0.0
    assert not warm.notes
    _compiling_first_call(monkeypatch)
    first = rpfc.simulate(s, engine="compiled")
    assert first.compile_s >= PAUSE
    assert first.elapsed < PAUSE / 2  # the 51-sample flight alone, not the pause
    assert first.notes == [
        f"compiled the kernels in {first.compile_s:.1f} s (first run; cached after)"
    ]
    assert rpfc.simulate(s, engine="compiled").compile_s == 0.0  # the second call
    assert first.ise == warm.ise  # the same flight


def test_the_cli_prints_the_compile_time_beside_the_flight_time(monkeypatch, tmp_path, capsys):
    path = tmp_path / "short.toml"
    path.write_text(scenario_to_toml(_short()))
    rpfc.simulate(path, engine="compiled")
    _compiling_first_call(monkeypatch)
    assert main(["simulate", str(path), "--engine", "compiled"]) == 0
    out = capsys.readouterr().out
    # the kernel flown above is in numba's cache: the note ahead of the flight stays quiet
    assert "compiling the flight kernels" not in out
    line = next(ln for ln in out.splitlines() if ln.strip().startswith("engine compiled"))
    m = re.fullmatch(
        r"\s*engine compiled, ([\d.]+) ms; compiled the kernels in ([\d.]+) s "
        r"\(first run; cached after\)",
        line,
    )
    assert m, line
    assert float(m[1]) < 1e3 * PAUSE / 2
    assert float(m[2]) >= round(PAUSE, 1)
