"""Export options without a compiler: structural-zero elimination (the multiplication
count against a hand count), runtime gains, the design hash and version macros, the
option checks and the CLI flags."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import rpfc
from codegen_support import paper_file_with_limits, paper_with_limits
from rpfc.codegen import export_c, export_flight_controller
from rpfc.codegen.gains import design_hash

PAR = rpfc.QuadrotorParams()
ROOT = Path(__file__).resolve().parents[2]


def _rpfc_t():
    mt = rpfc.quadrotor.translational_model(PAR, 0.01)
    return rpfc.RPFC(mt, (80, 90, 150), 0.2, rpfc.paper_switching_matrix(), (100, 110, 200),
                     0.5, "zero")  # fmt: skip


def _products(c_text: str) -> int:
    """Multiplications by a gain in the generated C: every G(...)[i][j] * ... term."""
    return len(re.findall(r"G\(\w+\)\[\d+\]\[\d+\] \*", c_text))


def test_zero_elimination_multiplies_only_the_non_zero_gains(tmp_path):
    # the paper's translational RPFC, axes decoupled: Kx has 2 non-zeros a row (position,
    # velocity), Kc, Ksigma and S B are diagonal, S = [I 10 I] has 2 a row and
    # S (A - I) = [0 dt I] one: 6 + 3 + 6 + 3 + 3 + 3 = 24 of 18 + 9 + 18 + 9 + 18 + 9 = 81
    dense = export_c(_rpfc_t(), tmp_path / "d", name="t")
    sparse = export_c(_rpfc_t(), tmp_path / "s", name="t", eliminate_zeros=True)
    assert (dense.multiplications, sparse.multiplications) == (81, 24)

    def step(r):
        text = (r.out_dir / "t.c").read_text()
        return text.split("static int law", 1)[1].split("int t_reset", 1)[0]

    assert _products(step(dense)) == 81
    assert _products(step(sparse)) == 24
    d = _rpfc_t().design
    for i, j in zip(*np.nonzero(d.Kx == 0.0), strict=True):
        assert f"G(Kx)[{i}][{j}] *" not in step(sparse)
    assert "#define T_MULTIPLICATIONS 24" in (sparse.out_dir / "t.h").read_text()


def test_pfc_multiplies_only_its_feedforward_and_state_gains(tmp_path):
    # PFC: u = Kx x + Kc yc, 18 + 9 dense; decoupled axes: Kx 2 a row, Kc diagonal: 6 + 3
    d = rpfc.paper_scenario("pfc", 2).flight_controller().translational
    dense = export_c(d, tmp_path / "d", name="t")
    sparse = export_c(d, tmp_path / "s", name="t", eliminate_zeros=True)
    assert (dense.multiplications, sparse.multiplications) == (27, 9)


def test_flight_controller_op_count(tmp_path):
    scen = paper_with_limits("rpfc", 2)
    dense = export_flight_controller(scen, tmp_path / "d", name="f")
    sparse = export_flight_controller(scen, tmp_path / "s", name="f", eliminate_zeros=True)
    assert (dense.multiplications, sparse.multiplications) == (162, 48)  # two loops as above


def test_limited_flight_controller_counts_every_product_of_its_step(tmp_path):
    # realistic limits: both loops RPFC with input limits and "backcalc" anti-windup, told
    # the force/moment applied downstream every step. Per loop, dense: the 81 of the law,
    # S B (u_c - u) in the limit step and S B (applied - u) in the downstream report (9
    # each), the tracking gain g on each of the 3 channels of both (3 each): 105; zeros
    # eliminated: 24 + 3 + 3 + 3 + 3 = 36 (S B diagonal).
    scen = rpfc.load_scenario(ROOT / "scenarios" / "realistic-limits.toml")
    assert scen.controller.translational.anti_windup == "backcalc"
    for sparse, per_loop in ((False, 105), (True, 36)):
        res = export_flight_controller(scen, tmp_path / str(sparse), name="f",
                                       eliminate_zeros=sparse)  # fmt: skip
        text = (res.out_dir / "f.c").read_text()
        step = text.split("static int law_translational", 1)[1].split("int f_reset", 1)[0]
        step = step.split("static void loops_init", 1)[0]  # the reset's S x0 is not a step's
        g = len(re.findall(r"q\[\d\] \+= 3\.0f? \* a;", step))
        assert _products(step) + g == 2 * per_loop
        assert res.multiplications == 2 * per_loop


def test_runtime_gains_put_the_gains_in_a_parameter_struct(tmp_path):
    export_c(_rpfc_t(), tmp_path, name="rg", runtime_gains=True)
    h = (tmp_path / "rg.h").read_text()
    c = (tmp_path / "rg.c").read_text()
    assert "} rg_params;" in h
    assert "extern const rg_params rg_default_params;" in h
    assert "int rg_step(const rg_params *p, rg_state *s," in h
    assert "const rg_params rg_default_params = {" in c
    assert "static const real" not in c  # no baked-in table


def test_design_hash_and_version_macros(tmp_path):
    a = export_c(_rpfc_t(), tmp_path / "a", name="hh", precision="double")
    b = export_c(_rpfc_t(), tmp_path / "b", name="hh", precision="float", eliminate_zeros=True)
    assert a.design_hash == b.design_hash  # the design's, whatever the precision or options
    assert re.fullmatch(r"[0-9a-f]{16}", a.design_hash)
    other = export_c(rpfc.PFC(rpfc.quadrotor.translational_model(PAR, 0.01), (80, 90, 150),
                              0.2), tmp_path / "c", name="hh")  # fmt: skip
    assert other.design_hash != a.design_hash
    h = (tmp_path / "a" / "hh.h").read_text()
    assert f'#define HH_DESIGN_HASH "{a.design_hash}"' in h
    assert f'#define HH_RPFC_VERSION "{rpfc.__version__}"' in h
    assert design_hash("x", np.ones(2)) != design_hash("x", np.ones(3))


def test_flight_header_documents_hover_command_and_limits(tmp_path):
    scen = rpfc.load_scenario(ROOT / "scenarios" / "realistic-limits.toml")
    export_flight_controller(scen, tmp_path, name="lim")
    h = (tmp_path / "lim.h").read_text()
    hover = float(re.search(r"#define LIM_HOVER_OMEGA (\S+)", h).group(1))
    assert hover == PAR.hover_speed  # 495.1 rad/s lies within 100..700
    assert "tilt at most 45 deg" in h
    assert "100..700 rad/s" in h
    assert "#define LIM_STATUS_PITCH_REJECTED 5" in h
    assert "#define LIM_OMEGA_MIN 100.0" in h
    assert "#define LIM_OMEGA_MAX 700.0" in h
    assert "#define LIM_HOLD_STEPS 50" in h  # 0.5 s at dt = 0.01 s


@pytest.mark.parametrize("opt", ["runtime_gains", "eliminate_zeros"])
def test_options_must_be_booleans(tmp_path, opt):
    with pytest.raises(rpfc.DesignError, match=f"{opt} must be True or False"):
        export_c(_rpfc_t(), tmp_path, **{opt: "yes"})


def test_cli_flags(tmp_path):
    from rpfc.cli import main

    scen = str(paper_file_with_limits(tmp_path))
    args = ["export-c", scen, "--flight-controller",
            "--out", str(tmp_path), "--name", "cf", "--runtime-gains",
            "--eliminate-zeros"]  # fmt: skip
    assert main(args) == 0
    h = (tmp_path / "cf.h").read_text()
    assert "} cf_params;" in h
    assert "#define CF_MULTIPLICATIONS 48" in h
    for f in ("Makefile", "CMakeLists.txt", "arm-none-eabi.cmake", "baremetal/startup.c",
              "baremetal/main.c", "baremetal/mps2_an386.ld", "baremetal/semihost.h"):  # fmt: skip
        assert (tmp_path / f).is_file(), f
    cmake = (tmp_path / "CMakeLists.txt").read_text()
    assert "add_library(cf STATIC" in cmake
    assert "add_executable(cf_example" in cmake


def test_flight_export_without_rotor_limits_is_refused_naming_the_keys(tmp_path):
    """The paper cascade (no [limits]) would command 0 rad/s and unbounded speeds."""
    with pytest.raises(rpfc.DesignError, match=r"\[limits\] max_tilt.*omega_min > 0"):
        export_flight_controller(rpfc.paper_scenario("rpfc", 2), tmp_path / "a")
    import dataclasses

    base = paper_with_limits()
    for key, value in (("omega_min", 0.0), ("omega_max", float("inf"))):
        bad = dataclasses.replace(base, limits=dataclasses.replace(base.limits, **{key: value}))
        with pytest.raises(rpfc.DesignError, match=f"actuators.{key}"):
            export_flight_controller(bad, tmp_path / key)
    assert not any(tmp_path.iterdir())  # nothing written


def test_float_overflow_or_flush_to_zero_of_a_constant_is_refused_naming_it(tmp_path):
    """A gain beyond float's range (3.4e38) would print inf.0f; one below half its least
    subnormal (1.4e-45) would become 0.0f: both refused, naming the table entry."""
    import dataclasses

    pfc = rpfc.PFC(rpfc.quadrotor.translational_model(PAR, 0.01), (80, 90, 150), 0.2).design
    huge = dataclasses.replace(pfc, Kx=pfc.Kx * 1e40)
    with pytest.raises(rpfc.DesignError, match=r"Kx\[0\]\[0\] = .* overflows float"):
        export_c(huge, tmp_path / "h", precision="float")
    export_c(huge, tmp_path / "hd", precision="double")  # fits double
    tiny = dataclasses.replace(pfc, Kc=pfc.Kc * 1e-50)
    with pytest.raises(rpfc.DesignError, match=r"Kc\[0\]\[0\] = .* rounds to 0 in float"):
        export_c(tiny, tmp_path / "t", precision="float")
    assert not (tmp_path / "h").exists()
    assert not (tmp_path / "t").exists()


@pytest.mark.parametrize("name", ["loop", "split", "put"])
def test_names_whose_symbols_clash_with_the_exports_own_are_refused(tmp_path, name):
    """loop_reset, split_state and put_real are the export's own helpers."""
    with pytest.raises(rpfc.DesignError, match=f"name {name!r} makes the generated symbol"):
        export_flight_controller(paper_with_limits(), tmp_path, name=name)
    assert not any(tmp_path.iterdir())


def test_include_guards_differ_between_names_that_differ_only_in_case(tmp_path):
    guards = set()
    for name in ("ab", "AB", "Ab", "aB"):
        export_c(_rpfc_t(), tmp_path / name, name=name)
        h = (tmp_path / name / f"{name}.h").read_text()
        guards.add(re.search(r"#ifndef (\w+)", h).group(1))
    assert len(guards) == 4


def test_internal_symbols_list_every_symbol_the_export_declares_for_itself(tmp_path):
    """Every file-scope identifier of the generated files and of the firmware harnesses
    that does not carry the export's name is in INTERNAL_SYMBOLS, so that a name whose
    public symbols would hit one is refused (test above)."""
    from rpfc.codegen import firmware as fw
    from rpfc.codegen import firmware_loop as fl
    from rpfc.codegen.escape import INTERNAL_SYMBOLS, declared_symbols

    lim = paper_with_limits()
    limited_loop = rpfc.design_rpfc(
        rpfc.quadrotor.translational_model(PAR, 0.01), (80, 90, 150), 0.2,
        rpfc.paper_switching_matrix(), (100, 110, 200), 0.5, "zero",
        input_limits=(-1.0, 1.0), anti_windup="backcalc",
    )  # fmt: skip
    makers = {
        "flight": lambda o, **k: export_flight_controller(lim, o, **k),
        "loop": lambda o, **k: export_c(limited_loop, o, **k),
        "pfc": lambda o, **k: export_c(lim.translational.pfc, o, **k),
    }
    found: set[str] = set()
    for key, make in makers.items():
        for runtime in (False, True):
            res = make(tmp_path / f"{key}{runtime}", name="probe", runtime_gains=runtime)
            for path in res.files.values():
                found |= declared_symbols(path.read_text())
            nx = 16 if key == "flight" else 6
            found |= declared_symbols(fw._replay_main(res, np.zeros((2, nx)), np.zeros((2, 3))))
            if key == "flight":
                found |= declared_symbols(fl._PLANT + fl._main(res, 10, 1, 0.01))
    own = {s for s in found if not s.startswith(("probe_", "PROBE_", "__"))}
    assert "split_state" in own  # the scan sees the helpers
    assert "loop_reset" in own
    assert own <= INTERNAL_SYMBOLS, sorted(own - INTERNAL_SYMBOLS)


def test_cli_refuses_what_it_would_otherwise_ignore(tmp_path, capsys):
    """--flight-controller with --loop, an empty --name and a design file whose [plant] is
    misspelt each get a one-line error naming the cause (exit 2), and nothing is written."""
    from rpfc.cli import main

    scen = str(paper_file_with_limits(tmp_path))
    out = tmp_path / "out"
    both = ["export-c", scen, "--flight-controller", "--loop", "rotational", "--out", str(out)]
    assert main(both) == 2
    assert "--flight-controller (the whole cascade) and --loop" in capsys.readouterr().err
    assert main(["export-c", scen, "--flight-controller", "--out", str(out), "--name", ""]) == 2
    err = capsys.readouterr().err
    assert "name must be a C identifier" in err
    assert "got ''" in err
    design = (ROOT / "examples" / "paper_translational.toml").read_text()
    assert "[plant]" in design
    bad = tmp_path / "plnat.toml"
    bad.write_text(design.replace("[plant]", "[plnat]"))
    assert main(["export-c", str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "unknown key plnat" in err
    assert "did you mean 'plant'" in err
    assert not out.exists()
