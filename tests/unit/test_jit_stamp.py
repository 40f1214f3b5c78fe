"""The on-disk cache of a kernel depends on every file its machine code was built from."""

from __future__ import annotations

from pathlib import Path

import rpfc.sim.layout
import rpfc.sim.sample
from rpfc._jit import helper_files


def test_kernel_cache_depends_on_the_layout_whose_constants_it_freezes():
    # The parts index the work row by offsets computed from rpfc.sim.layout at import;
    # numba freezes them into the machine code, so a layout change must recompile even
    # though no helper is defined in layout.py.
    files = {Path(f).resolve() for f in helper_files(rpfc.sim.sample._plant_py)}
    assert Path(rpfc.sim.layout.__file__).resolve() in files
    assert Path(rpfc.sim.sample.__file__).resolve() in files
    # the helpers inlined into the plant (the derivative, the integrator stages)
    assert {"dynamics.py", "integrators.py", "harness.py"} <= {f.name for f in files}


def test_stamp_is_the_same_set_in_every_call():
    a = helper_files(rpfc.sim.sample._controls_py)
    assert a == helper_files(rpfc.sim.sample._controls_py)
    assert all(Path(f).is_file() for f in a)
