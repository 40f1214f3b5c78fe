"""Build the Crazyflie firmware's controllers into a Python extension, from a checkout the
user names.

The firmware (GPL-3.0) is never part of rpfc: this module compiles it from where the user
keeps it (``firmware=`` or the ``RPFC_CRAZYFLIE_FIRMWARE`` environment variable) into a cache
folder outside both trees (``cache_dir=``, ``RPFC_CRAZYFLIE_CACHE`` or
``~/.cache/rpfc/crazyflie``). The checkout is only read: the kbuild configuration header
(``autoconf.h``), which ``make cf2_defconfig && make silentoldconfig`` writes inside the tree,
is generated in a temporary copy.

What is built (the controllers alone need neither the Kalman filter nor its CMSIS-DSP
submodule): the PID cascade, Mellinger, Brescianini and Lee controllers and the quadrotor
power distribution, wrapped by rpfc's own SWIG interface (``cffirmware.i`` beside this
file) as the module ``cffirmware``, the name the firmware's own ``test_python`` tests import.
A build is cached under the SHA-256 digest of everything it reads (the sources, every header
of the include folders, the kbuild inputs, the interface, the flags, the Python ABI and the
tools' versions): a changed checkout is rebuilt, an unchanged one is loaded at once.

Needs ``swig``, ``gcc``, ``make``, ``flex``, ``bison`` and the Python headers
(:data:`DEBIAN_PACKAGES`).
"""

from __future__ import annotations

import hashlib
import importlib
import json
import os
import shutil
import sys
import sysconfig
import tempfile
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

from rpfc.crazyflie.toolchain import (
    DEBIAN_PACKAGES,
    FirmwareToolError,
    check_config,
    generate_autoconf,
    missing_tools,
    python_include,
    require_tools,
    run,
    tool_version,
)
from rpfc.errors import EnvironmentFailureError, RpfcError
from rpfc.io import write_json

__all__ = [
    "CACHE_ENV",
    "DEBIAN_PACKAGES",
    "DEFCONFIG",
    "FIRMWARE_ENV",
    "FirmwareBuild",
    "FirmwareCheckoutError",
    "FirmwareToolError",
    "build_extension",
    "load_extension",
    "missing_tools",
    "resolve_firmware",
    "source_digest",
]

#: Environment variable naming the firmware checkout.
FIRMWARE_ENV = "RPFC_CRAZYFLIE_FIRMWARE"
#: Environment variable naming the cache folder of the builds.
CACHE_ENV = "RPFC_CRAZYFLIE_CACHE"
#: The SWIG module's name (the firmware's ``test_python`` imports it by this name).
MODULE = "cffirmware"

#: Include folders, relative to the checkout (``build/include/generated`` is the cache's).
INCLUDE_DIRS = (
    "src/modules/interface",
    "src/modules/interface/controller",
    "src/hal/interface",
    "src/utils/interface",
    "src/utils/interface/lighthouse",
    "src/config",
    "src/drivers/interface",
    "src/platform/interface",
)
#: C sources compiled into the extension, relative to the checkout.
SOURCES = (
    "src/modules/src/controller/controller_pid.c",
    "src/modules/src/controller/position_controller_pid.c",
    "src/modules/src/controller/attitude_pid_controller.c",
    "src/modules/src/controller/controller_mellinger.c",
    "src/modules/src/controller/controller_brescianini.c",
    "src/modules/src/controller/controller_lee.c",
    "src/utils/src/pid.c",
    "src/utils/src/filter.c",
    "src/utils/src/num.c",
    "src/modules/src/power_distribution_quadrotor.c",
)
#: The firmware configuration built by default (the Crazyflie 2.x, 2.1+ propellers).
DEFCONFIG = "cf2_defconfig"
#: Files the kbuild configuration step reads besides the ``Kconfig*`` files of the tree.
KBUILD_INPUTS = ("Makefile", "configs/cf2_defconfig", "configs/all.config")
#: Compiler flags of the firmware's own Python bindings, plus position-independent code.
CFLAGS = ("-O2", "-fPIC", "-fno-strict-aliasing", "-Wno-address-of-packed-member",
          "-DUNIT_TEST_MODE")  # fmt: skip
INTERFACE = Path(__file__).with_name("cffirmware.i")
#: Added to the SWIG interface when an out-of-tree controller app is built in (the
#: declarations of the firmware's controller.h that such an app defines).
APP_INTERFACE = """
%{
#include "controller.h"
%}
void controllerOutOfTreeInit(void);
bool controllerOutOfTreeTest(void);
void controllerOutOfTree(control_t *control, const setpoint_t *setpoint,
                         const sensorData_t *sensors, const state_t *state,
                         const stabilizerStep_t stabilizerStep);
"""
#: The file of a build folder that records what it was built from (written last).
MANIFEST = "build.json"


class FirmwareCheckoutError(RpfcError, ValueError):
    """The firmware checkout is not named, does not exist or lacks a file the build needs.

    Examples
    --------
    >>> resolve_firmware("/nonexistent/crazyflie-firmware")
    Traceback (most recent call last):
    ...
    rpfc.crazyflie.firmware.FirmwareCheckoutError: firmware checkout /nonexistent/...
    """


@dataclass(frozen=True)
class FirmwareBuild:
    """A built (or cached) extension.

    Attributes
    ----------
    directory : Path
        Folder holding ``cffirmware.py`` and ``_cffirmware*.so`` (put it on ``sys.path``).
    digest : str
        SHA-256 of everything the build read (:func:`source_digest`).
    firmware : Path
        The checkout it was built from.
    cached : bool
        True if the build was found in the cache (nothing was compiled).
    """

    directory: Path
    digest: str
    firmware: Path
    cached: bool


def resolve_firmware(firmware: str | os.PathLike[str] | None = None) -> Path:
    """The firmware checkout: ``firmware``, else ``$RPFC_CRAZYFLIE_FIRMWARE``; checked to
    hold every file the build reads.

    Raises
    ------
    FirmwareCheckoutError
        If neither names a folder, or a source, an include folder or a kbuild input is
        missing (the message names it).
    """
    if firmware is None:
        firmware = os.environ.get(FIRMWARE_ENV) or None
        if firmware is None:
            raise FirmwareCheckoutError(
                f"no Crazyflie firmware checkout named: pass --firmware DIR (firmware=DIR "
                f"in Python) or set {FIRMWARE_ENV} to a clone of bitcraze/crazyflie-firmware"
            )
    root = Path(firmware).expanduser().resolve()
    if not root.is_dir():
        what = "is not a folder" if root.exists() else "does not exist"
        raise FirmwareCheckoutError(
            f"firmware checkout {root} {what} (from --firmware / firmware= or {FIRMWARE_ENV})"
        )
    wanted = [*SOURCES, *KBUILD_INPUTS[:2], "src/modules/interface/stabilizer_types.h"]
    for rel in wanted:
        if not (root / rel).is_file():
            raise FirmwareCheckoutError(
                f"firmware checkout {root} lacks {rel}: not a crazyflie-firmware clone, "
                f"or of an unsupported version"
            )
    for rel in INCLUDE_DIRS:
        if not (root / rel).is_dir():
            raise FirmwareCheckoutError(f"firmware checkout {root} lacks the folder {rel}")
    return root


def _digest_files(root: Path) -> Iterator[Path]:
    """Every file of the checkout a build reads, in a fixed order."""
    files: set[Path] = {root / rel for rel in (*SOURCES, *KBUILD_INPUTS)}
    for rel in INCLUDE_DIRS:
        files.update(p for p in (root / rel).glob("*.h"))
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = sorted(d for d in dirnames if d not in (".git", "build"))
        files.update(Path(dirpath) / f for f in filenames if f.startswith("Kconfig"))
    files.update(p for p in (root / "configs").glob("*"))
    files.update(p for p in (root / "tools" / "kbuild").rglob("*") if p.is_file())
    files.update(p for p in (root / "scripts").rglob("*") if p.is_file())
    yield from sorted(f for f in files if f.is_file())


def source_digest(
    firmware: str | os.PathLike[str],
    defconfig: str = DEFCONFIG,
    options: Sequence[str] = (),
    app: Sequence[Path] = (),
) -> str:
    """SHA-256 (hex) of everything a build of ``firmware`` reads and of how it is built.

    It covers the C sources, every header of the include folders, the kbuild inputs
    (``Kconfig*`` files, ``configs/``, ``scripts/``, ``tools/kbuild``), the configuration
    asked for (``defconfig`` and ``options``), rpfc's SWIG interface, the compiler flags, the
    Python ABI and the versions of swig and gcc; and the out-of-tree controller ``app``'s
    sources if any (:func:`build_extension`).
    """
    root = Path(firmware).resolve()
    h = hashlib.sha256()
    for part in (
        defconfig,
        *options,
        *(f"{Path(a).name}\0{Path(a).read_text(encoding='utf-8')}" for a in app),
        INTERFACE.read_text(encoding="utf-8") + (APP_INTERFACE if app else ""),
        " ".join(CFLAGS),
        sysconfig.get_config_var("EXT_SUFFIX") or "",
        str(python_include()),
        tool_version(["swig", "-version"]),
        tool_version(["gcc", "--version"]),
    ):
        h.update(part.encode() + b"\0")
    for f in _digest_files(root):
        h.update(str(f.relative_to(root)).encode() + b"\0")
        h.update(hashlib.sha256(f.read_bytes()).digest())
    return h.hexdigest()


def _cache_root(cache_dir: str | os.PathLike[str] | None) -> Path:
    if cache_dir is not None:
        return Path(cache_dir).expanduser().resolve()
    env = os.environ.get(CACHE_ENV)
    if env:
        return Path(env).expanduser().resolve()
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "rpfc" / "crazyflie"


def _compile(root: Path, stage: Path, app: Sequence[Path] = ()) -> None:
    generated = stage / "include" / "generated"
    includes = [f"-I{root / d}" for d in INCLUDE_DIRS] + [f"-I{generated}"]
    includes += sorted({f"-I{Path(a).parent}" for a in app})
    interface = stage / INTERFACE.name
    interface.write_text(
        INTERFACE.read_text(encoding="utf-8") + (APP_INTERFACE if app else ""), encoding="utf-8"
    )
    wrap = stage / f"{MODULE}_wrap.c"
    run(["swig", "-python", *includes, "-outdir", str(stage), "-o", str(wrap), str(interface)],
         stage, "swig")  # fmt: skip
    objects = []
    for src in [*(root / s for s in SOURCES), *(Path(a) for a in app), wrap]:
        obj = stage / "obj" / (src.stem + ".o")
        obj.parent.mkdir(exist_ok=True)
        run(["gcc", *CFLAGS, *includes, f"-I{python_include()}", "-c", str(src), "-o", str(obj)],
             stage, f"gcc ({src.name})")  # fmt: skip
        objects.append(str(obj))
    suffix = sysconfig.get_config_var("EXT_SUFFIX") or ".so"
    run(["gcc", "-shared", *objects, "-lm", "-o", str(stage / f"_{MODULE}{suffix}")],
         stage, "gcc (link)")  # fmt: skip
    shutil.rmtree(stage / "obj")


def _is_build(folder: Path, digest: str) -> bool:
    """True if ``folder`` holds a finished build of ``digest`` (its manifest says so)."""
    try:
        return json.loads((folder / MANIFEST).read_text()).get("digest") == digest
    except (OSError, ValueError, AttributeError):
        return False


def _plan(
    firmware: str | os.PathLike[str] | None,
    cache_dir: str | os.PathLike[str] | None,
    defconfig: str,
    options: Sequence[str],
    app: Sequence[str | os.PathLike[str]],
) -> tuple[Path, tuple[str, ...], tuple[Path, ...], str, Path]:
    """What :func:`build_extension` would build, checked, before any build: the checkout,
    the options, the app sources, the digest and the build's folder in the cache."""
    root = resolve_firmware(firmware)
    options = tuple(options)
    sources = tuple(Path(a).expanduser().resolve() for a in app)
    for a in sources:
        if not a.is_file():
            raise FirmwareCheckoutError(f"app source {a} is not a file")
    check_config(root, defconfig, options)
    digest = source_digest(root, defconfig, options, sources)
    cache = _cache_root(cache_dir)
    final = cache / digest[:16]
    return root, options, sources, digest, final


def build_extension(
    firmware: str | os.PathLike[str] | None = None,
    cache_dir: str | os.PathLike[str] | None = None,
    *,
    defconfig: str = DEFCONFIG,
    options: Sequence[str] = (),
    app: Sequence[str | os.PathLike[str]] = (),
    force: bool = False,
) -> FirmwareBuild:
    """Build the extension from ``firmware`` (or load it from the cache).

    Parameters
    ----------
    firmware : path, optional
        The firmware checkout (default ``$RPFC_CRAZYFLIE_FIRMWARE``). Only read.
    cache_dir : path, optional
        Where builds are kept, one folder per digest (default ``$RPFC_CRAZYFLIE_CACHE``,
        else ``$XDG_CACHE_HOME/rpfc/crazyflie`` or ``~/.cache/rpfc/crazyflie``).
    defconfig : str
        The firmware's configuration (a file of its ``configs/``): ``"cf2_defconfig"`` for
        the Crazyflie 2.x, ``"cf21bl_defconfig"`` for the 2.1 Brushless
        (:attr:`CrazyflieVehicle.firmware_defconfig <rpfc.crazyflie.vehicles.CrazyflieVehicle>`).
    options : sequence of str
        kbuild lines written into the configuration (``"CONFIG_CRAZYFLIE_LEGACY_PROPELLERS=y"``;
        the preset's ``firmware_options``); each ``=y`` line is checked to reach ``autoconf.h``.
    app : sequence of path
        C sources of an out-of-tree controller (``controllerOutOfTree*``;
        :func:`rpfc.codegen.crazyflie.export_crazyflie_app`) compiled in, their folders on
        the include path, the three functions exposed (software in the loop).
    force : bool
        Rebuild even if the cache holds this digest.

    Returns
    -------
    FirmwareBuild

    Raises
    ------
    FirmwareCheckoutError
        The checkout is not named, missing or incomplete.
    FirmwareToolError
        A tool is missing (the message names the Debian packages) or a step failed.
    ScenarioError
        ``defconfig`` or an option is not valid, or the firmware's Kconfig refused an option.
    """
    root, options, sources, digest, final = _plan(firmware, cache_dir, defconfig, options, app)
    require_tools()
    cache = final.parent
    if not force and _is_build(final, digest):
        return FirmwareBuild(final, digest, root, cached=True)
    try:
        cache.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(prefix=".build-", dir=cache) as tmp:
            scratch = Path(tmp)
            stage = scratch / "stage"
            stage.mkdir()
            generate_autoconf(root, scratch, stage / "include" / "generated", defconfig, options)
            _compile(root, stage, sources)
            record = {"digest": digest, "firmware": str(root), "defconfig": defconfig,
                      "options": list(options), "sources": list(SOURCES),
                      "app": [str(a) for a in sources],
                      "cflags": list(CFLAGS)}  # fmt: skip
            write_json(stage / MANIFEST, record)
            if final.exists():
                shutil.rmtree(final)
            try:
                os.replace(stage, final)  # a reader sees no build or the whole build
            except OSError:
                if not _is_build(final, digest):  # else another process just made it
                    raise
    except FirmwareToolError:
        raise
    except OSError as exc:
        raise EnvironmentFailureError(
            f"cannot build the Crazyflie extension in {cache}: {exc.strerror or exc}"
        ) from exc
    return FirmwareBuild(final, digest, root, cached=False)


def load_extension(
    firmware: str | os.PathLike[str] | None = None,
    cache_dir: str | os.PathLike[str] | None = None,
    *,
    defconfig: str = DEFCONFIG,
    options: Sequence[str] = (),
    app: Sequence[str | os.PathLike[str]] = (),
) -> ModuleType:
    """Build (or find in the cache) and import the extension; returns the ``cffirmware``
    module.

    One build per process: the module's C state (the PID controller's integrators, the
    power distribution's idle thrust) is global, and the name ``cffirmware`` is taken by the
    first build imported.

    Raises
    ------
    FirmwareCheckoutError, FirmwareToolError
        As :func:`build_extension`; also if another ``cffirmware`` is already imported.
    """
    loaded = sys.modules.get(MODULE)
    if loaded is not None:  # refused before building what could not be imported
        where = Path(getattr(loaded, "__file__", "") or "").parent
        final = _plan(firmware, cache_dir, defconfig, options, app)[4]
        if where != final:
            raise FirmwareToolError(
                f"another {MODULE} module is already imported (from {where}); one firmware "
                f"build per process, start a new one to load {final}"
            )
        return loaded
    build = build_extension(firmware, cache_dir, defconfig=defconfig, options=options, app=app)
    sys.path.insert(0, str(build.directory))
    try:
        module = importlib.import_module(MODULE)
    finally:
        sys.path.remove(str(build.directory))
    return module
