"""rpfc.crazyflie.firmware without compiling: the checkout's resolution and its errors, a
missing tool, and the build digest (what changes it, what does not)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from rpfc.crazyflie import firmware as cf
from rpfc.errors import EnvironmentFailureError, RpfcError, ScenarioError


def fake_checkout(root: Path) -> Path:
    """The files the build reads, empty (enough for resolve_firmware and the digest)."""
    for rel in (*cf.SOURCES, *cf.KBUILD_INPUTS, "src/modules/interface/stabilizer_types.h"):
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(f"/* {rel} */\n")
    for rel in cf.INCLUDE_DIRS:
        (root / rel).mkdir(parents=True, exist_ok=True)
    (root / "src" / "Kconfig").write_text("menu x\n")
    return root


def test_no_checkout_named(monkeypatch):
    monkeypatch.delenv(cf.FIRMWARE_ENV, raising=False)
    with pytest.raises(cf.FirmwareCheckoutError, match=f"firmware=DIR.*{cf.FIRMWARE_ENV}"):
        cf.resolve_firmware()


def test_checkout_from_environment(monkeypatch, tmp_path):
    root = fake_checkout(tmp_path / "fw")
    monkeypatch.setenv(cf.FIRMWARE_ENV, str(root))
    assert cf.resolve_firmware() == root.resolve()


def test_missing_folder_and_missing_file(tmp_path):
    with pytest.raises(cf.FirmwareCheckoutError, match="absent does not exist"):
        cf.resolve_firmware(tmp_path / "absent")
    (tmp_path / "a_file").write_text("")
    with pytest.raises(cf.FirmwareCheckoutError, match="a_file is not a folder"):
        cf.resolve_firmware(tmp_path / "a_file")
    root = fake_checkout(tmp_path / "fw")
    (root / "src/modules/src/controller/controller_lee.c").unlink()
    with pytest.raises(
        cf.FirmwareCheckoutError, match=r"lacks src/modules/src/controller/controller_lee\.c"
    ):
        cf.resolve_firmware(root)
    err = cf.FirmwareCheckoutError("x")
    assert isinstance(err, RpfcError)
    assert isinstance(err, ValueError)


def test_missing_tools_name_the_debian_packages(monkeypatch, tmp_path):
    root = fake_checkout(tmp_path / "fw")
    monkeypatch.setenv("PATH", str(tmp_path / "empty-bin"))
    assert {"swig", "gcc", "make", "flex", "bison"} <= set(cf.missing_tools())
    fix = "apt-get install swig gcc make flex bison python3-dev"
    with pytest.raises(cf.FirmwareToolError, match=f"needs swig, gcc.*{fix}"):
        cf.build_extension(root, tmp_path / "cache")
    assert issubclass(cf.FirmwareToolError, EnvironmentFailureError)
    assert not (tmp_path / "cache").exists()  # nothing written before the tools are checked


def test_digest_follows_what_the_build_reads(tmp_path):
    root = fake_checkout(tmp_path / "fw")
    d0 = cf.source_digest(root)
    assert cf.source_digest(root) == d0
    assert len(d0) == 64
    (root / "README.md").write_text("not read by the build\n")
    (root / "src/modules/src/other.c").write_text("int x;\n")
    assert cf.source_digest(root) == d0
    for rel in ("src/utils/src/num.c", "src/modules/interface/stabilizer_types.h",
                "src/Kconfig", "configs/cf2_defconfig"):  # fmt: skip
        before = cf.source_digest(root)
        (root / rel).write_text((root / rel).read_text() + "/* changed */\n")
        assert cf.source_digest(root) != before, rel
    (root / "src/config/new_header.h").write_text("#define X 1\n")  # a new header in a folder
    before = cf.source_digest(root)
    (root / "src/config/new_header.h").write_text("#define X 2\n")
    assert cf.source_digest(root) != before


def test_configuration_is_checked_before_building(tmp_path):
    root = fake_checkout(tmp_path / "fw")
    with pytest.raises(
        ScenarioError, match=r"defconfig 'cf9_defconfig' is not a configuration.*cf2_defconfig"
    ):
        cf.build_extension(root, tmp_path / "cache", defconfig="cf9_defconfig")
    with pytest.raises(ScenarioError, match="firmware option 'CONFIG_X' is not a kbuild line"):
        cf.build_extension(root, tmp_path / "cache", options=["CONFIG_X"])
    assert not (tmp_path / "cache").exists()
    base = cf.source_digest(root)
    assert cf.source_digest(root, options=["CONFIG_CRAZYFLIE_LEGACY_PROPELLERS=y"]) != base
    assert cf.source_digest(root, defconfig="cf21bl_defconfig") != base


def test_a_second_build_is_refused_before_it_is_built(tmp_path, monkeypatch):
    """With a ``cffirmware`` of another build imported, load_extension refuses before it
    builds (a build takes about 10 s and could never be imported in this process)."""
    import types

    root = fake_checkout(tmp_path / "fw")
    other = types.ModuleType(cf.MODULE)
    other.__file__ = str(tmp_path / "elsewhere" / "cffirmware.py")
    monkeypatch.setitem(sys.modules, cf.MODULE, other)

    def no_build(*args, **kwargs):
        raise AssertionError("built before refusing")

    monkeypatch.setattr(cf, "build_extension", no_build)
    monkeypatch.setattr(cf, "require_tools", no_build)
    with pytest.raises(cf.FirmwareToolError, match="one firmware build per process"):
        cf.load_extension(root, tmp_path / "cache")
    digest = cf.source_digest(root)
    # the same build's folder is the loaded module: returned as it is, nothing built
    other.__file__ = str(tmp_path / "cache" / digest[:16] / "cffirmware.py")
    assert cf.load_extension(root, tmp_path / "cache") is other
