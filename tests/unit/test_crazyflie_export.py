"""The Crazyflie app export without a compiler: the firmware's out-of-tree layout, the
controller's entry points and rates, its gains equal to the library's design in single
precision, and the command line's typed errors."""

from __future__ import annotations

import re

import numpy as np
import pytest

from rpfc.cli import main
from rpfc.codegen.crazyflie import export_crazyflie_app
from rpfc.crazyflie.library import loop_designs
from rpfc.crazyflie.vehicles import vehicle
from rpfc.errors import DesignError, ScenarioError


def test_app_has_the_out_of_tree_layout(tmp_path):
    app = export_crazyflie_app("cf21B_500", tmp_path, name="cfapp")
    assert (tmp_path / "Kbuild").read_text() == "obj-y += src/\n"
    assert set((tmp_path / "src" / "Kbuild").read_text().split()) >= {"cfapp.o", "cfapp_main.o"}
    config = dict(line.split("=") for line in (tmp_path / "app-config").read_text().split())
    assert config["CONFIG_APP_ENABLE"] == "y"
    assert config["CONFIG_CONTROLLER_OOT"] == "y"
    assert "tools/make/oot.mk" in (tmp_path / "Makefile").read_text()
    c = app.files["src/cfapp.c"].read_text()
    for sig in (
        "void controllerOutOfTreeInit(void)",
        "bool controllerOutOfTreeTest(void)",
        "void controllerOutOfTree(control_t *control, const setpoint_t *setpoint,",
    ):
        assert sig in c
    assert "RATE_DO_EXECUTE(500, stabilizerStep)" in c
    assert "RATE_DO_EXECUTE(100, stabilizerStep)" in c
    assert "controlModeForceTorque" in c
    assert "double" not in c


def test_app_gains_are_the_library_design_in_float(tmp_path):
    v = vehicle("cf2x_P250")
    app = export_crazyflie_app(v, tmp_path, kind="rpfc")
    c = app.files["src/rpfc_cf.c"].read_text()
    t, r = loop_designs(v, "rpfc")
    for tag, d in (("T", t), ("R", r)):
        body = re.search(rf"rpfc_cf_{tag}_Kx\[3\]\[6\] = \{{(.*?)\n\}};", c, re.S).group(1)
        got = np.array([float(x.rstrip("f")) for x in re.findall(r"[-0-9.e+]+f", body)])
        assert np.array_equal(got.astype(np.float32), d.Kx.astype(np.float32).ravel())


def test_export_errors_are_typed(tmp_path):
    with pytest.raises(ScenarioError, match="unknown Crazyflie vehicle"):
        export_crazyflie_app("cf3", tmp_path)
    with pytest.raises(ScenarioError, match="kind must be"):
        export_crazyflie_app("cf21B_500", tmp_path, kind="mpc")
    with pytest.raises(DesignError):
        export_crazyflie_app("cf21B_500", tmp_path, name="not an identifier")


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--target", "crazyflie"], "give --vehicle NAME"),
        (
            ["--target", "crazyflie", "--vehicle", "cf21B_500", "--precision", "double"],
            "--precision double does not apply",
        ),
        (
            ["--target", "crazyflie", "--vehicle", "cf21B_500", "--loop", "rotational"],
            "--loop does not apply",
        ),
    ],
)
def test_cli_refuses_what_the_crazyflie_target_cannot_do(tmp_path, capsys, args, message):
    # in-process: a fresh ``python -m rpfc.cli`` is run by tests/unit/test_version.py
    try:
        code = main(["export-c", *args, "--out", str(tmp_path / "o")])
    except SystemExit as exc:  # a usage error: argparse exits 2
        code = int(exc.code or 0)
    err = capsys.readouterr().err
    assert code == 2
    assert message in err
    assert "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_vehicle_without_target_points_to_the_crazyflie_target(tmp_path, capsys):
    assert main(["export-c", "--vehicle", "cf21B_500", "--out", str(tmp_path / "a")]) == 2
    assert "for a Crazyflie preset, --target crazyflie" in capsys.readouterr().err
    assert not (tmp_path / "a").exists()
