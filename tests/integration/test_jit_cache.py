"""The on-disk kernel cache follows the helpers inlined into a kernel from other modules.

numba keys a cached kernel on its own source file only; rpfc's kernels inline helpers from
other modules (``rpfc._jit``), so a change to a helper alone must recompile the kernel
instead of returning the old machine code. Checked in fresh processes, as a user who
updates a source checkout would run them.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import pytest

from rpfc.sim import compiled

pytestmark = [
    pytest.mark.integration,
    pytest.mark.skipif(not compiled.available(), reason="numba not available"),
]

KERNEL = textwrap.dedent(
    """
    from rpfc._jit import njit
    from helper_mod import scale

    def _kernel(x):
        return scale(x) + 1.0

    kernel = njit(_kernel)
    """
)

HELPER = textwrap.dedent(
    """
    from rpfc._jit import jitable

    @jitable
    def scale(x):
        return {factor} * x
    """
)

RUN = (
    "import json, kernel_mod; v = kernel_mod.kernel(2.0); s = kernel_mod.kernel.stats; "
    "print(json.dumps([v, sum(s.cache_hits.values()), sum(s.cache_misses.values())]))"
)


def _run(tmp_path) -> tuple[float, int, int]:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    env["PYTHONPATH"] = os.pathsep.join([str(tmp_path), env.get("PYTHONPATH", "")])
    out = subprocess.run(
        [sys.executable, "-c", RUN], env=env, cwd=tmp_path, capture_output=True, text=True,
        check=True, timeout=300,
    )  # fmt: skip
    value, hits, misses = json.loads(out.stdout.strip().splitlines()[-1])
    return value, hits, misses


def test_a_changed_helper_recompiles_the_kernel_that_inlines_it(tmp_path):
    (tmp_path / "kernel_mod.py").write_text(KERNEL)
    (tmp_path / "helper_mod.py").write_text(HELPER.format(factor="3.0"))
    assert _run(tmp_path)[0] == 7.0  # 3 * 2 + 1, compiled and cached
    value, hits, misses = _run(tmp_path)
    assert (value, hits, misses) == (7.0, 1, 0)  # the cache serves an unchanged kernel
    (tmp_path / "helper_mod.py").write_text(HELPER.format(factor="10.0"))
    value, hits, misses = _run(tmp_path)
    assert value == 21.0  # 10 * 2 + 1: recompiled, not the cached 7.0
    assert (hits, misses) == (0, 1)


TRIG = textwrap.dedent(
    """
    import math

    def f(x):
        return math.sin(x)
    """
)
# math.sin(X) = 0.7323522997164839; rpfc._vecmath.sin(X) = 0.7323522997164837 (1 ulp apart)
X = 0.8217701239287258
RUN_MATHS = (
    "import json, sys, trig_mod; from rpfc._jit import jitted; "
    f"print(json.dumps(jitted(trig_mod.f, sys.argv[1])({X!r})))"
)


def _run_maths(tmp_path, maths: str) -> float:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    env["PYTHONPATH"] = os.pathsep.join([str(tmp_path), env.get("PYTHONPATH", "")])
    out = subprocess.run(
        [sys.executable, "-c", RUN_MATHS, maths], env=env, cwd=tmp_path, capture_output=True,
        text=True, check=True, timeout=300,
    )  # fmt: skip
    return float(json.loads(out.stdout.strip().splitlines()[-1]))


def test_the_ieee_and_vector_builds_of_a_helper_never_share_a_cache_entry(tmp_path):
    import math

    from rpfc import _vecmath

    assert math.sin(X) != _vecmath.sin(X)  # the two builds differ at X
    (tmp_path / "trig_mod.py").write_text(TRIG)
    assert _run_maths(tmp_path, "ieee") == math.sin(X)  # compiled and cached first
    assert _run_maths(tmp_path, "vector") == _vecmath.sin(X)  # not the cached IEEE code
    assert _run_maths(tmp_path, "ieee") == math.sin(X)
    assert _run_maths(tmp_path, "vector") == _vecmath.sin(X)
