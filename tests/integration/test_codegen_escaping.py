"""Hostile scenario names and descriptions reach the generated C only as sanitized comments
or escaped string literals: the preprocessed output holds no injected token, the code
compiles with the strict flags, and the literals hold the user's exact bytes."""

from __future__ import annotations

import subprocess

import pytest

import rpfc
from codegen_support import limits_scenario
from rpfc.codegen import export_flight_controller
from rpfc.codegen.check import STRICT_FLAGS, build_shared, find_compiler

pytestmark = [
    pytest.mark.integration,
    pytest.mark.skipif(find_compiler() is None, reason="no C compiler (cc/gcc/clang) found"),
]

HOSTILE = {
    "comment_close": "x */ int injected_by_description = 42; /* y",
    "directive": "*/\n#error injected_boom\n/*",
    "continuation": "end \\\nint injected_continuation = 1;",
    "trigraph": "??/\nint injected_trigraph = 2;",
    "nul_and_controls": "a\x00b\x07\x1b[31m\r\nint injected_cr = 3;",
    "unicode_lines": "x\u2028int injected_ls = 4;\u0085é",
    "very_long": "*/ int injected_long = 5; /* " * 2000,
}


def _export(tmp_path, key: str):
    text = HOSTILE[key]
    sc = limits_scenario().replace(name=text[:200], description=text)
    return export_flight_controller(sc, tmp_path / key), sc


def _preprocess(res, source: str) -> str:
    cc = find_compiler()
    assert cc is not None
    proc = subprocess.run(
        [cc, "-E", "-P", *STRICT_FLAGS, "-I", str(res.out_dir), str(res.out_dir / source)],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


@pytest.mark.parametrize("key", sorted(HOSTILE))
def test_hostile_text_leaves_no_token_after_preprocessing(tmp_path, key):
    res, _ = _export(tmp_path, key)
    for source in ("rpfc_flight.c", "example_main.c"):
        pre = _preprocess(res, source)
        assert "injected" not in pre  # the text only lived in comments (removed by -E)
        assert "#error" not in pre
    build_shared(res)  # compiles and links with -Werror -pedantic: no warning either


@pytest.mark.parametrize("key", sorted(HOSTILE))
def test_scenario_literals_hold_the_exact_bytes(tmp_path, key):
    res, sc = _export(tmp_path, key)
    prog = res.out_dir / "show.c"
    prog.write_text(
        '#include <stdio.h>\n#include "rpfc_flight.h"\n'
        "int main(void) {\n"
        "    fwrite(RPFC_FLIGHT_SCENARIO, 1, sizeof(RPFC_FLIGHT_SCENARIO) - 1, stdout);\n"
        "    fputc(0xff, stdout);\n"
        "    fwrite(RPFC_FLIGHT_DESCRIPTION, 1, sizeof(RPFC_FLIGHT_DESCRIPTION) - 1, stdout);\n"
        "    return 0;\n}\n"
    )
    cc = find_compiler()
    assert cc is not None
    exe = res.out_dir / "show"
    build = subprocess.run(
        [cc, *STRICT_FLAGS, "-o", str(exe), str(prog)], capture_output=True, text=True
    )
    assert build.returncode == 0, build.stderr
    assert build.stderr == ""
    out = subprocess.run([str(exe)], capture_output=True, check=True).stdout
    name, description = out.split(b"\xff")  # 0xff never occurs in UTF-8
    assert name == sc.name.encode("utf-8")
    full = sc.description.encode("utf-8")
    if len(full) <= 4095:
        assert description == full
    else:  # cut to the longest literal C99 requires (the text is ASCII: no partial char)
        assert description == full[:4095]


def test_header_comment_keeps_readable_text(tmp_path):
    res, _ = _export(tmp_path, "comment_close")
    header = (res.out_dir / "rpfc_flight.h").read_text()
    assert " * Scenario: x __ int injected_by_description = 42; __ y (x __ int" in header
    assert header.count("*/") == header.count("/*")  # every comment closed by its own */


#: Names near the export's own symbols, C names and each other (case).
NAMES = ["loop", "split", "put", "law", "state", "gave", "G", "real", "ab", "AB", "Ab",
         "rpfc_semihost", "limit", "X", "A", "C", "main", "int", "semihost", "MASS", "gain",
         "loops", "priority", "attitude", "fault", "vectors", "paint", "plant", "FINITE",
         "x", "s", "p", "n", "i", "st", "w", "u"]  # fmt: skip


@pytest.mark.parametrize(("kind", "runtime"), [("flight", False), ("flight", True), ("loop", True)])
def test_every_name_is_refused_or_compiles(tmp_path, kind, runtime):
    """Each name is refused with a DesignError before anything is written, or its export
    (NAME.c and the hosted example) compiles with the strict flags and -Wshadow."""
    from rpfc.codegen import export_c

    design = limits_scenario().flight_controller()
    refused, built = [], []
    for name in NAMES:
        out = tmp_path / name
        try:
            if kind == "flight":
                export_flight_controller(design, out, name=name, runtime_gains=runtime)
            else:
                export_c(design.translational, out, name=name, runtime_gains=runtime)
        except rpfc.DesignError:
            assert not out.exists()
            refused.append(name)
            continue
        proc = subprocess.run(
            [find_compiler(), *STRICT_FLAGS, "-Wshadow", "-O0", "-I", str(out), "-o",
             str(out / "ex"), str(out / f"{name}.c"), str(out / "example_main.c"), "-lm"],
            capture_output=True, text=True,
        )  # fmt: skip
        assert proc.returncode == 0, (name, proc.stderr[:2000])
        assert not proc.stderr, (name, proc.stderr[:2000])
        built.append(name)
    assert {"loop", "split", "put", "main", "int"} <= set(refused)
    assert {"ab", "AB", "Ab", "law", "state", "G", "real"} <= set(built)
