"""Export rpfc's Crazyflie cascade (:mod:`rpfc.crazyflie.library`) as an out-of-tree
controller app of the Crazyflie firmware (``rpfc export-c --target crazyflie``).

The folder written has the layout of the firmware's ``examples/app_out_of_tree_controller``:
``Makefile`` (includes the firmware's ``tools/make/oot.mk``), ``Kbuild``, ``app-config``
(app layer and ``CONFIG_CONTROLLER_OOT`` on), ``src/Kbuild``, ``src/NAME.c`` and
``src/NAME.h`` (the controller: ``controllerOutOfTreeInit/Test`` and ``controllerOutOfTree``
on the firmware's ``state_t``, ``sensorData_t``, ``setpoint_t`` -> ``control_t`` in
force/torque mode) and ``src/NAME_main.c`` (the app layer's ``appMain``). The laws are the
same generated loops as the portable export (``_law.c.j2``), in single precision; the
status codes and the fail-safe (refused updates hold the last valid command, then hover
thrust; a re-initialised resume) are those of the flight-controller export.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from rpfc.codegen.escape import include_guard
from rpfc.codegen.export import _check_name, _common, _env
from rpfc.codegen.flight import HOLD_TIME, PITCH_MARGIN_DEG
from rpfc.codegen.gains import c_literal, design_hash, loop_data
from rpfc.crazyflie.library import ATTITUDE_RATE, POSITION_RATE, loop_designs
from rpfc.crazyflie.vehicles import CrazyflieVehicle, vehicle
from rpfc.errors import DesignError
from rpfc.io import atomic_write_text, ensure_dir

__all__ = ["CrazyflieApp", "export_crazyflie_app"]

PRECISION = "float"


class CrazyflieApp:
    """What :func:`export_crazyflie_app` wrote.

    Attributes
    ----------
    name : str
    out_dir : Path
    files : dict
        Relative path -> written path.
    sources : list of Path
        The controller's C sources (``src/NAME.c``; ``NAME_main.c`` needs FreeRTOS).
    design_hash : str
    """

    def __init__(self, name: str, out_dir: Path, files: dict[str, Path], design_hash: str) -> None:
        self.name, self.out_dir, self.files, self.design_hash = name, out_dir, files, design_hash
        self.sources = [files[f"src/{name}.c"]]


def export_crazyflie_app(
    source: str | CrazyflieVehicle,
    out_dir: str | Path,
    name: str = "rpfc_cf",
    kind: str = "rpfc",
) -> CrazyflieApp:
    """Write the out-of-tree controller app of ``kind`` for the preset ``source``.

    Parameters
    ----------
    source : str or CrazyflieVehicle
        A preset name (:data:`rpfc.crazyflie.vehicles.VEHICLES`) or a vehicle.
    out_dir : str or Path
        The app's folder (put it beside the firmware, or set ``CRAZYFLIE_BASE``).
    name : str
        C identifier prefixing the app's own symbols.
    kind : str
        ``"rpfc"`` or ``"pfc"``.

    Raises
    ------
    ScenarioError
        Unknown vehicle or kind.
    DesignError
        ``name`` is not a C identifier.

    Examples
    --------
    >>> import tempfile
    >>> app = export_crazyflie_app("cf21B_500", tempfile.mkdtemp())
    >>> sorted(app.files)  # doctest: +NORMALIZE_WHITESPACE
    ['Kbuild', 'Makefile', 'app-config', 'src/Kbuild', 'src/rpfc_cf.c', 'src/rpfc_cf.h',
     'src/rpfc_cf_main.c']
    """
    veh = vehicle(source) if isinstance(source, str) else source
    if not isinstance(veh, CrazyflieVehicle):
        raise DesignError(f"expected a Crazyflie preset name or vehicle, got {source!r}")
    name = _check_name(name)
    t_design, r_design = loop_designs(veh, kind)
    lst = f"{name}_loop_state"

    def law(tag: str, d: Any) -> dict[str, Any]:
        return loop_data(d, pre=f"{tag[0].upper()}_", fn=f"law_{tag}", lst=lst,
                         title=f"the {tag} law", precision=PRECISION,
                         eliminate_zeros=False, downstream=False)  # fmt: skip

    t_law, r_law = law("translational", t_design), law("rotational", r_design)
    matrices = t_law["matrices"] + r_law["matrices"]
    dhash = design_hash("crazyflie", veh.name, kind, *(m["values"] for m in matrices))
    lit = lambda v, k="value": c_literal(v, PRECISION, k)  # noqa: E731
    NAME = name.upper()
    ctx = {
        **_common(PRECISION, False, False),
        "name": name,
        "NAME": NAME,
        "guard": include_guard(name),
        "kind_upper": kind.upper(),
        "vehicle": veh.name,
        "t_kind": kind.upper(),
        "r_kind": kind.upper(),
        "t_law": t_law,
        "r_law": r_law,
        "matrices": matrices,
        "design_hash": dhash,
        "mass": lit(veh.mass, "vehicle.mass"),
        "gravity": lit(veh.gravity, "vehicle.gravity"),
        "deg_to_rad": lit(math.pi / 180.0, "pi / 180"),
        "pi": lit(math.pi, "pi"),
        "two_pi": lit(2.0 * math.pi, "2 pi"),
        "position_rate": POSITION_RATE,
        "attitude_rate": ATTITUDE_RATE,
        "hold_updates": max(1, round(HOLD_TIME * ATTITUDE_RATE)),
        "min_cos_pitch": lit(math.cos(math.radians(90.0 - PITCH_MARGIN_DEG))),
        "pitch_margin_deg": f"{PITCH_MARGIN_DEG:g}",
        "flight": True,
        "fallback_doc": (
            f"the last valid control_t for up to {NAME}_HOLD_UPDATES refused attitude "
            "updates in a row, then the hover thrust M g with no torque"
        ),
    }
    env = _env()
    files = {
        "Makefile": _MAKEFILE.format(vehicle=veh.name, defconfig=veh.firmware_defconfig),
        "Kbuild": "obj-y += src/\n",
        "app-config": _APP_CONFIG + "".join(f"{o}\n" for o in veh.firmware_options),
        "src/Kbuild": f"obj-y += {name}.o\nobj-y += {name}_main.o\n",
        f"src/{name}.h": env.get_template("crazyflie_app.h.j2").render(ctx),
        f"src/{name}.c": env.get_template("crazyflie_app.c.j2").render(ctx),
        f"src/{name}_main.c": env.get_template("crazyflie_main.c.j2").render(ctx),
    }
    out = Path(out_dir)
    ensure_dir(out / "src")
    written = {rel: atomic_write_text(out / rel, text) for rel, text in files.items()}
    return CrazyflieApp(name, out, written, dhash)


_MAKEFILE = """\
# Generated by rpfc: an out-of-tree controller app of the Crazyflie firmware, for {vehicle}.
# Build: make -C THIS_FOLDER CRAZYFLIE_BASE=/path/to/crazyflie-firmware (the firmware's own
# build; a relative CRAZYFLIE_BASE is relative to this folder).
CRAZYFLIE_BASE ?= ../crazyflie-firmware
# This folder, also under make -C (the firmware's example uses $(PWD), the caller's folder).
OOT := $(CURDIR)
OOT_CONFIG := $(CURDIR)/app-config
# The vehicle's platform: build/.config is made from configs/{defconfig} (then app-config is
# merged into it). A build/.config made for another vehicle is kept: remove build/ first.
export KCONFIG_ALLCONFIG := configs/{defconfig}

include $(CRAZYFLIE_BASE)/tools/make/oot.mk
"""

_APP_CONFIG = """\
CONFIG_APP_ENABLE=y
CONFIG_APP_PRIORITY=1
CONFIG_APP_STACKSIZE=350
CONFIG_CONTROLLER_OOT=y
"""
